//! Code generation time: the paper model, and a synthetic 10,000-block chain.

use criterion::{Criterion, criterion_group, criterion_main};
use std::fmt::Write;
use std::hint::black_box;

/// A model of `n` blocks: an ADC, then a chain of gains, sums, limits and filters, into a bridge.
pub fn synthetic(n: usize) -> String {
    let mut s = String::from("[model]\nname = \"big\"\nperiod = \"1 ms\"\n\n[target]\nname = \"c\"\n\n[blocks]\n");
    s.push_str("pot = { kind = \"adc\", channel = \"ADC0\" }\n");
    s.push_str("b1 = { kind = \"gain\", input = \"pot\", k = 0.0005, unit = \"1\" }\n");
    for i in 2..n - 1 {
        let p = i - 1;
        let _ = match i % 4 {
            0 => writeln!(s, "b{i} = {{ kind = \"gain\", input = \"b{p}\", k = 0.999 }}"),
            1 => writeln!(s, "b{i} = {{ kind = \"sum\", inputs = [\"b{p}\", \"-b1\"] }}"),
            2 => writeln!(s, "b{i} = {{ kind = \"saturation\", input = \"b{p}\", min = -2, max = 2 }}"),
            _ => writeln!(s, "b{i} = {{ kind = \"lowpass\", input = \"b{p}\", time_constant = \"5 ms\" }}"),
        };
    }
    let _ = writeln!(
        s,
        "motor = {{ kind = \"hbridge\", input = \"b{}\", pin_a = \"PWM1\", pin_b = \"PWM2\", pin_enable = \"PWM3\" }}",
        n - 2
    );
    s
}

fn bench(c: &mut Criterion) {
    let c_target = rip_model::target::find("c").expect("the c target");
    let f2812 = rip_model::target::find("f2812").expect("the f2812 target");
    let paper_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip.toml");
    let paper = rip_model::check_file(std::path::Path::new(paper_path)).expect("the paper model reads");
    let (paper_model, paper_text) = (paper.model.expect("valid"), paper.source.text.clone());
    c.bench_function("generate paper-rip f2812", |b| {
        b.iter(|| rip_codegen::generate(black_box(&paper_model), paper_text.as_bytes(), f2812).expect("generates"))
    });

    // What `include_model!("examples/paper-rip.toml")` does at expansion: read and check the file,
    // lower it, and build the module's tokens (the macro adds one `include_bytes!`).
    let path = std::path::Path::new(paper_path);
    c.bench_function("macro expansion paper-rip", |b| {
        b.iter(|| {
            let checked = rip_model::check_file(black_box(path)).expect("reads");
            rip_codegen::rust_module(&checked.model.expect("valid")).expect("generates")
        })
    });

    let text = synthetic(10_000);
    let checked = rip_model::check_source(rip_model::SourceFile::new("big.toml", text.clone()));
    let model = checked.model.unwrap_or_else(|| panic!("the synthetic model is valid: {:?}", checked.diagnostics));
    assert_eq!(model.blocks.len(), 10_000);
    let mut g = c.benchmark_group("synthetic");
    g.sample_size(10);
    g.bench_function("generate 10000 blocks c", |b| {
        b.iter(|| rip_codegen::generate(black_box(&model), text.as_bytes(), c_target).expect("generates"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
