//! Tests of the design module against hand results, the model's own loop and python-control.

use super::*;
use crate::source::SourceFile;
use nalgebra::Complex;

pub(crate) fn example(name: &str) -> Model {
    let path = format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let c = crate::check_source(SourceFile::new(path, text));
    c.model.unwrap_or_else(|| panic!("{name}: {:?}", c.diagnostics))
}

#[test]
fn scratch() {
    let m = example("state-feedback.toml");
    let t = lqr_for_model(&m, &[1000.0, 10.0, 1e4, 10.0], 1.0, true).unwrap();
    println!("{t:#?}");
    let m = example("encoder-cascade.toml");
    println!("{:#?}", lqr_for_model(&m, &[1000.0, 10.0, 1e4, 10.0], 1.0, true));
    let m = example("paper-rip-tuned.toml");
    println!("{:#?}", lqr_for_model(&m, &[1000.0, 10.0, 1e4, 10.0], 1.0, true));
    let _ = Complex::new(0.0, 0.0);
}
