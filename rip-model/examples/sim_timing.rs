//! Times the closed-loop simulation in-process, for `benches/peers/sim_peer.py`.
//!
//! `cargo run --release -p rip-model --example sim_timing -- MODEL SCENARIO [REPEATS]` loads the
//! model once, then simulates the scenario REPEATS times (default 20) with the reference
//! interpreter in the loop, and prints `{"steps", "best_s", "median_s", "upright_time_s"}`: plant
//! steps (RK4 substeps) per run and the best and median wall time of one run. Loading and
//! elaboration are left out, as the Python peers leave out their interpreter's start-up.

use std::time::Instant;

use rip_model::sim::{ModelController, report};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(path), Some(name)) = (args.first(), args.get(1)) else {
        eprintln!("usage: sim_timing MODEL SCENARIO [REPEATS]");
        std::process::exit(2);
    };
    let repeats: usize = args.get(2).and_then(|r| r.parse().ok()).unwrap_or(20).max(1);
    let checked = rip_model::check_file(std::path::Path::new(path)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let Some(model) = checked.model else {
        eprintln!("error: {path} does not check; run `rip check {path}`");
        std::process::exit(2)
    };
    let Some(scenario) = model.scenario(name).cloned() else {
        eprintln!("error: no scenario `{name}` in {path}");
        std::process::exit(2)
    };
    let steps = (scenario.duration / model.period).round() as u64 * u64::from(scenario.substeps);
    let mut times = Vec::with_capacity(repeats);
    let mut upright = 0.0;
    for _ in 0..repeats {
        let start = Instant::now();
        let mut controller = ModelController::new(&model).expect("the model's controller is wired");
        let run = report::run(&model, &scenario, &mut controller, false).expect("the run completes");
        times.push(start.elapsed().as_secs_f64());
        upright = run.metrics.upright_time_s;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{}",
        serde_json::json!({
            "steps": steps, "best_s": times[0], "median_s": times[times.len() / 2], "upright_time_s": upright,
        })
    );
}
