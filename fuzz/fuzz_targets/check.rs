//! Any bytes as a model file: `check_source` never panics, every diagnostic's span lies inside the
//! file, and a model that checks also summarises. The invariants are the ones the proptests in
//! `tests/robustness.rs` hold, from the same helper.
#![no_main]

#[path = "../../tests/common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use rip_model::{SourceFile, check_source};

fuzz_target!(|bytes: &[u8]| {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let checked = check_source(SourceFile::new("fuzz.toml", text));
    common::assert_well_formed(&checked);
    if let Some(model) = &checked.model {
        let _ = rip_model::summary::text(model);
    }
});
