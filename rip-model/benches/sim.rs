//! Simulation throughput: the paper model for 60 s at its 10 ms period with 10 RK4 substeps, in
//! closed loop with the reference interpreter; one RK4 substep of the plant alone; a batch of
//! scenarios on rayon with 1 and 2 threads; and `batch_vs_single`, the same 16 closed loops on one
//! core through `simulate` one after another and through the SIMD batch (`sim::batch`).
//!
//! `cargo bench -p rip-model --bench sim`. Criterion reports plant steps (RK4 substeps) per second
//! as its throughput. `benches/peers/sim_peer.py` runs the same closed loop in Python.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rip_model::ir::{Model, Scenario};
use rip_model::plant::PlantParams;
use rip_model::plant::dynamics::{Drive, Plant, State};
use rip_model::plant::integrate;
use rip_model::sim::batch::{BatchRun, Lanes, simulate_batch, simulate_batch_in, simulate_batch_with_stats};
use rip_model::sim::{Controller, ModelController, report, simulate};
use rip_model::source::SourceFile;

fn paper() -> Model {
    let text = include_str!("../../examples/paper-rip.toml");
    rip_model::check_source(SourceFile::new("examples/paper-rip.toml", text)).model.expect("the example elaborates")
}

fn sixty_seconds(m: &Model) -> Scenario {
    let mut sc = m.scenario("upright_hold").expect("paper-rip has upright_hold").clone();
    sc.duration = 60.0;
    sc.substeps = 10;
    sc
}

fn closed_loop(c: &mut Criterion) {
    let m = paper();
    let sc = sixty_seconds(&m);
    let plant = m.plant.clone().expect("a plant");
    let steps = (sc.duration / m.period).round() as u64 * u64::from(sc.substeps);
    let mut g = c.benchmark_group("paper_60s");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(20);
    g.bench_function("closed_loop_interpreter", |b| {
        b.iter(|| {
            let mut ctl = ModelController::new(&m).expect("wired");
            black_box(simulate(&plant, black_box(&sc), m.period, &mut ctl).expect("runs").final_state)
        });
    });
    g.finish();

    let p = Plant::new(&plant);
    let drive = Drive { voltage: 6.0, ..Drive::default() };
    let mut g = c.benchmark_group("plant");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("rk4_substep_x1000", |b| {
        b.iter(|| {
            let mut x: State = [0.0, 0.0, PI + 0.5, 0.0, 0.0];
            for k in 0..1000 {
                integrate::step(&p, None, &mut x, f64::from(k) * 1e-3, 1e-3, &|_| drive).expect("finite");
            }
            black_box(x)
        });
    });
    g.finish();
}

fn batch(c: &mut Criterion) {
    let m = paper();
    let base = sixty_seconds(&m);
    let scenarios: Vec<Scenario> =
        (0..8).map(|i| Scenario { name: format!("seed{i}"), seed: i, ..base.clone() }).collect();
    let steps = 8 * (base.duration / m.period).round() as u64 * u64::from(base.substeps);
    let mut g = c.benchmark_group("batch_8x60s");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
        g.bench_function(format!("rayon_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| black_box(report::run_all(&m, &scenarios, false).len())));
        });
    }
    g.finish();
}

fn tuned() -> Model {
    let text = include_str!("../../examples/paper-rip-tuned.toml");
    rip_model::check_source(SourceFile::new("examples/paper-rip-tuned.toml", text))
        .model
        .expect("the example elaborates")
}

fn batch_runs<'a>(
    plant: &'a PlantParams,
    scenarios: &'a [Scenario],
    period: f64,
    ctls: &'a mut [ModelController],
) -> Vec<BatchRun<'a>> {
    scenarios
        .iter()
        .zip(ctls.iter_mut())
        .map(|(sc, ctl)| BatchRun { plant, scenario: sc, period, controller: ctl as &mut dyn Controller })
        .collect()
}

/// 16 × 60 s of `paper-rip-tuned.toml`'s `upright_hold`, seeds 1–16, single-threaded: `simulate`
/// in a loop against `simulate_batch` (AVX2 where the CPU has it) and against the portable
/// kernel; controllers (the interpreter) and trace rows included in all three.
fn batch_vs_single(c: &mut Criterion) {
    let m = tuned();
    let plant = m.plant.clone().expect("a plant");
    let base = sixty_seconds(&m);
    let scenarios: Vec<Scenario> =
        (1..=16).map(|i| Scenario { name: format!("seed{i}"), seed: i, ..base.clone() }).collect();
    let steps = scenarios.len() as u64 * (base.duration / m.period).round() as u64 * u64::from(base.substeps);
    let controllers =
        || -> Vec<ModelController> { scenarios.iter().map(|_| ModelController::new(&m).expect("wired")).collect() };

    // Once, outside the timing: the batch must equal the single runs; and how it used its lanes.
    let single: Vec<_> = scenarios
        .iter()
        .map(|sc| simulate(&plant, sc, m.period, &mut ModelController::new(&m).expect("wired")))
        .collect();
    let mut ctls = controllers();
    let (batch, stats) = simulate_batch_with_stats(&mut batch_runs(&plant, &scenarios, m.period, &mut ctls));
    assert!(batch == single, "the batch must reproduce simulate");
    let mut ctls = controllers();
    let (portable, _) = simulate_batch_in::<Lanes>(&mut batch_runs(&plant, &scenarios, m.period, &mut ctls));
    assert!(portable == single, "the portable batch must reproduce simulate");
    eprintln!(
        "batch_vs_single: {steps} plant steps, {} of them on the SIMD path ({:.1} %), {} lanes, {} kernel, lane occupancy {:.1} %",
        stats.plant_steps,
        100.0 * stats.plant_steps as f64 / steps as f64,
        stats.lanes,
        stats.kernel,
        100.0 * stats.occupancy()
    );

    let mut g = c.benchmark_group("batch_vs_single");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(10);
    g.bench_function("single_16x60s", |b| {
        b.iter(|| {
            for sc in &scenarios {
                let mut ctl = ModelController::new(&m).expect("wired");
                black_box(simulate(&plant, black_box(sc), m.period, &mut ctl).expect("runs").final_state);
            }
        });
    });
    g.bench_function("batch_16x60s", |b| {
        b.iter(|| {
            let mut ctls = controllers();
            black_box(simulate_batch(&mut batch_runs(&plant, &scenarios, m.period, &mut ctls)).len())
        });
    });
    // The portable kernel (`wide::f64x4` as compiled: two SSE2 halves on x86-64's baseline), which
    // CPUs without AVX2 run.
    g.bench_function("batch_16x60s_portable", |b| {
        b.iter(|| {
            let mut ctls = controllers();
            black_box(simulate_batch_in::<Lanes>(&mut batch_runs(&plant, &scenarios, m.period, &mut ctls)).1)
        });
    });
    g.finish();
}

criterion_group!(benches, closed_loop, batch, batch_vs_single);
criterion_main!(benches);
