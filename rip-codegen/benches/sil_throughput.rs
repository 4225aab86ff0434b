//! Throughput: a 60 s closed-loop run of the paper model with MIL (the f64 interpreter) and with
//! each SIL code, in the same process, side by side. Prints the best of 5 runs each and the ratio
//! SIL / MIL (the issue asks for ≤ 1.5×). A measurement, not an assertion:
//! `cargo bench -p rip-codegen --bench sil_throughput`.

use rip_codegen::sil::{Kind, Unit};
use rip_model::ir::Scenario;
use rip_model::sim::{Controller, ModelController};
use std::time::{Duration, Instant};

fn best(mut f: impl FnMut()) -> Duration {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .expect("five runs")
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip.toml");
    let checked = rip_model::check_file(std::path::Path::new(path)).expect("the example reads");
    let model = checked.model.expect("valid");
    let bytes = checked.source.text.as_bytes();
    let base = model.scenarios.first().cloned().unwrap_or_else(|| rip_model::sim::plain_scenario("run", 60.0));
    let sc = Scenario { duration: 60.0, ..base };
    let plant = model.plant.clone().expect("a plant");
    let run = |c: &mut dyn Controller| {
        let t = rip_model::sim::simulate(&plant, &sc, model.period, c).expect("runs");
        std::hint::black_box(t.rows.len());
    };
    let mut mil = ModelController::new(&model).expect("a plant");
    let t_mil = best(|| run(&mut mil));
    println!(
        "paper-rip, 60 s closed loop ({} periods, {} RK4 substeps each):",
        (60.0 / model.period) as u64,
        sc.substeps
    );
    println!("  {:<14} {:>9.2} ms", "MIL", t_mil.as_secs_f64() * 1e3);
    for kind in [Kind::C, Kind::Rust, Kind::Firmware] {
        let unit = Unit::generate(&model, bytes, kind).expect("generates");
        let Ok(mut sil) = unit.load(&model) else {
            println!("  {:<14} skipped (no compiler)", kind.label());
            continue;
        };
        let t = best(|| run(&mut sil));
        println!(
            "  {:<14} {:>9.2} ms   {:.3}x MIL",
            kind.label(),
            t.as_secs_f64() * 1e3,
            t.as_secs_f64() / t_mil.as_secs_f64()
        );
    }
}
