//! Generated against hand-written, on both emulated chips.
//!
//! ```text
//! cargo run --release -p rip-codegen --example pil_reference [-- paper|tuned] [SECONDS]
//! ```
//!
//! - `paper`: the paper's controller (examples/paper-rip-m4.toml, examples/paper-rip-avr.toml,
//!   examples/paper-rip-stm32f4.toml) in float32: generated C, generated Rust (the `no_std`
//!   crate, PIL-Rust) and hand-written (`benches/reference/paper_rip_ref.c`).
//! - `tuned`: the tuned controller, whose rod balances the whole run so that the PID runs in
//!   every step, in six builds: generated float32 and fixed point, in C and in Rust, hand-written float32
//!   (`paper_rip_ref.c` with `RIP_REF_TUNED`) and hand-written fixed point
//!   (`benches/reference/paper_rip_fixed_ref.c`). The ATmega328P runs
//!   examples/paper-rip-avr-tuned-fixed.toml (and it with `numeric = "float32"`), the Cortex-M4F
//!   examples/paper-rip-tuned-fixed.toml and examples/paper-rip-tuned.toml.
//!
//! Without an argument, both. Each generated build runs in PIL through the model's first scenario
//! (full length unless SECONDS is given); each hand-written one is the same PIL firmware with the
//! reference in place of the core, built with the same flags, fed the generated run's recorded
//! inputs, and its outputs are checked against the generated ones step for step. Prints cycles
//! per step (min, median, max, mean), the core's `.text`, the share of steps in which the PID
//! ran (MIL's gate on the recorded inputs), and the ratios. Not a test: it needs the cross tools
//! and takes about a minute.

use rip_codegen::pil::{self, Chip, CycleStats, Firmware, Link, PilRun};
use rip_model::ir::{Model, Numeric};
use rip_model::sim::{Controller, ModelController};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// One build's figures.
struct Measured {
    label: &'static str,
    cycles: CycleStats,
    mean: f64,
    text: u64,
    stack: u64,
    /// Steps whose outputs differ from the generated build it is compared with.
    differing: usize,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn load(example: &str) -> (Model, String) {
    let path = root().join("examples").join(format!("{example}.toml"));
    let checked = rip_model::check_file(&path).expect("the example reads");
    let model = checked.model.expect("the example is valid");
    (model, checked.source.text)
}

fn scratch(tag: &str) -> PathBuf {
    rip_codegen::private::temp_dir(&format!("rip-pil-reference-{tag}-")).expect("a folder").keep()
}

fn mean(cycles: &[u64]) -> f64 {
    cycles.iter().sum::<u64>() as f64 / cycles.len().max(1) as f64
}

fn measured(label: &'static str, run: &PilRun, differing: usize) -> Measured {
    let cycles: Vec<u64> = run.records.iter().map(|r| r.cycles).collect();
    Measured { label, cycles: run.cycles, mean: mean(&cycles), text: run.core.text, stack: run.stack_bytes, differing }
}

/// The generated C core in PIL through `scenario`, and the generated Rust crate beside it (fed
/// by the same plant; `differing` counts the steps it differs from C), when `rust` names its row.
fn generated(
    label: &'static str,
    rust: Option<&'static str>,
    chip: Chip,
    model: &Model,
    text: &str,
    seconds: Option<f64>,
) -> (PilRun, Measured, Option<Measured>) {
    let mut scenario = model.scenarios[0].clone();
    if let Some(s) = seconds {
        scenario.duration = s;
    }
    let dir = scratch(&format!("{chip}-{}", model.name));
    let run = pil::run(model, text.as_bytes(), chip, &scenario, &dir).expect("PIL runs");
    assert!(run.equivalence.is_pass(), "{label} on {chip}: {}", run.equivalence);
    let m = measured(label, &run, 0);
    let r = rust.map(|rust_label| {
        let pair = pil::run_rust_beside(model, text.as_bytes(), &scenario, &dir, run.clone()).expect("PIL-Rust runs");
        measured(rust_label, &pair.rust, pair.steps_differing)
    });
    let _ = std::fs::remove_dir_all(&dir);
    (run, m, r)
}

/// The same PIL firmware with `reference` (prefixed by `defines`) as the core, fed `run`'s inputs.
fn hand(
    label: &'static str,
    chip: Chip,
    model: &Model,
    text: &str,
    reference: &str,
    defines: &str,
    run: &PilRun,
) -> Measured {
    let dir = scratch(&format!("{chip}-{}-ref", model.name));
    let mut fw: Firmware = pil::build(model, text.as_bytes(), chip, &dir).expect("builds");
    let core = format!("{}.c", fw.program.name);
    let obj = format!("{}.o", fw.program.name);
    std::fs::write(dir.join(&core), format!("{defines}{reference}")).unwrap();
    // The generated Makefile's PIL recipe, with the reference in place of the core.
    let recipe = pil::Recipe::makefile(chip, &fw.program);
    let cflags: Vec<&str> = recipe.cflags.iter().map(String::as_str).collect();
    let ldflags: Vec<&str> = recipe.ldflags.iter().map(String::as_str).collect();
    pil::compile_with(chip, &dir, &cflags, &ldflags, &[&core], &obj, false).expect("the reference compiles");
    let mut sources: Vec<&str> = recipe.sources.iter().map(String::as_str).collect();
    sources.push(&obj);
    pil::compile_with(chip, &dir, &cflags, &ldflags, &sources, "firmware-pil.elf", true).expect("the reference links");
    fw.core = pil::sizes(chip, &dir, &obj).unwrap();
    let mut link = Link::start(&fw).expect("the emulator starts");
    link.init().unwrap();
    let mut cycles = Vec::new();
    let mut differing = 0;
    for r in &run.records {
        let (out, c) = link.step(&r.raw).expect("a step");
        differing += usize::from(out != r.outputs);
        cycles.push(c);
    }
    let stack = link.stack_bytes().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    Measured { label, cycles: CycleStats::of(&cycles), mean: mean(&cycles), text: fw.core.text, stack, differing }
}

/// The share of `run`'s steps in which MIL's gate is on, on the recorded inputs.
fn pid_share(model: &Model, run: &PilRun) -> f64 {
    let mut mil = ModelController::new(model).expect("the model runs");
    mil.reset();
    let on = run
        .records
        .iter()
        .filter(|r| {
            mil.step(&r.counts);
            mil.probe().gate != Some(false)
        })
        .count();
    on as f64 / run.records.len().max(1) as f64
}

fn unit(chip: Chip) -> &'static str {
    if chip.counts_instructions() { "instructions" } else { "cycles" }
}

fn table(chip: Chip, rows: &[&Measured]) {
    println!(
        "  {:<22} {:>7} {:>7} {:>7} {:>9} {:>7} {:>7}",
        unit(chip),
        "min",
        "median",
        "max",
        "mean",
        ".text",
        "stack"
    );
    for m in rows {
        println!(
            "  {:<22} {:>7} {:>7} {:>7} {:>9.1} {:>7} {:>7}",
            m.label, m.cycles.min, m.cycles.median, m.cycles.max, m.mean, m.text, m.stack
        );
    }
}

fn ratio(a: &Measured, b: &Measured, what: &str) {
    let r = |x: f64, y: f64| x / y.max(1.0);
    println!(
        "  {:<22} {:>7.3} {:>7.3} {:>7.3} {:>9.3} {:>7.3}",
        what,
        r(a.cycles.min as f64, b.cycles.min as f64),
        r(a.cycles.median as f64, b.cycles.median as f64),
        r(a.cycles.max as f64, b.cycles.max as f64),
        r(a.mean, b.mean),
        r(a.text as f64, b.text as f64)
    );
}

/// The paper's controller, float32: generated against `paper_rip_ref.c`.
fn paper(chip: Chip, seconds: Option<f64>) -> bool {
    let example = match chip {
        Chip::CortexM4 => "paper-rip-m4",
        Chip::Stm32f4 => "paper-rip-stm32f4",
        Chip::Atmega328p => "paper-rip-avr",
    };
    let reference = std::fs::read_to_string(root().join("benches/reference/paper_rip_ref.c")).expect("the reference");
    let (mut model, text) = load(example);
    if chip == Chip::Stm32f4 {
        // The reference is written against the Cortex-M4F model's names (`paper_rip_m4.h`).
        model.name = "paper_rip_m4".into();
    }
    let (run, g, r) = generated("generated", Some("generated Rust"), chip, &model, &text, seconds);
    let r = r.expect("the Rust row");
    let h = hand("hand-written", chip, &model, &text, &reference, "", &run);
    println!(
        "{chip}, paper model ({example}, `{}`, {} steps, PID active in {:.1} %):",
        run.scenario,
        run.steps,
        100.0 * pid_share(&model, &run)
    );
    table(chip, &[&g, &r, &h]);
    ratio(&g, &h, "generated / hand");
    ratio(&r, &g, "Rust / C (generated)");
    println!(
        "  outputs: hand-written differs from generated on {} of {} steps, generated Rust on {} (must be 0)\n",
        h.differing, run.steps, r.differing
    );
    h.differing == 0 && r.differing == 0
}

/// The tuned controller: generated float32 and fixed point against both references.
fn tuned(chip: Chip, seconds: Option<f64>) -> bool {
    let (fixed_model, fixed_text, float_model, float_text) = match chip {
        Chip::Atmega328p => {
            let (m, t) = load("paper-rip-avr-tuned-fixed");
            let mut f = m.clone();
            f.numeric = Some(Numeric::Float32);
            f.name = "paper_rip_avr_tuned".into();
            (m, t.clone(), f, t)
        }
        Chip::CortexM4 | Chip::Stm32f4 => {
            let (m, t) = load("paper-rip-tuned-fixed");
            let (f, ft) = load("paper-rip-tuned");
            (m, t, f, ft)
        }
    };
    let dir = root().join("benches/reference");
    let float_ref = std::fs::read_to_string(dir.join("paper_rip_ref.c")).expect("the float reference");
    let fixed_ref = std::fs::read_to_string(dir.join("paper_rip_fixed_ref.c")).expect("the fixed reference");
    let (float_run, gf, rf) =
        generated("generated float32", Some("generated Rust float32"), chip, &float_model, &float_text, seconds);
    let (fixed_run, gx, rx) =
        generated("generated fixed", Some("generated Rust fixed"), chip, &fixed_model, &fixed_text, seconds);
    let (rf, rx) = (rf.expect("the Rust row"), rx.expect("the Rust row"));
    let hf = hand(
        "hand-written float32",
        chip,
        &float_model,
        &float_text,
        &float_ref,
        "#define RIP_REF_TUNED 1\n",
        &float_run,
    );
    let hx = hand("hand-written fixed", chip, &fixed_model, &fixed_text, &fixed_ref, "", &fixed_run);
    println!(
        "{chip}, tuned model (`{}`, {} steps; PID active in {:.1} % (float32 run) and {:.1} % (fixed run)):",
        fixed_run.scenario,
        fixed_run.steps,
        100.0 * pid_share(&float_model, &float_run),
        100.0 * pid_share(&fixed_model, &fixed_run)
    );
    table(chip, &[&gf, &gx, &rf, &rx, &hf, &hx]);
    println!("  {:<22} {:>7} {:>7} {:>7} {:>9} {:>7}", "ratios", "min", "median", "max", "mean", ".text");
    ratio(&gf, &gx, "float32 / fixed (gen)");
    ratio(&gx, &hx, "gen / hand (fixed)");
    ratio(&gf, &hf, "gen / hand (float32)");
    ratio(&rf, &gf, "Rust / C (float32)");
    ratio(&rx, &gx, "Rust / C (fixed)");
    println!(
        "  outputs: hand-written float32 differs from generated on {} of {} steps, hand-written fixed on {} of {}, \
         generated Rust on {} and {} (must be 0)\n",
        hf.differing, float_run.steps, hx.differing, fixed_run.steps, rf.differing, rx.differing
    );
    hf.differing == 0 && hx.differing == 0 && rf.differing == 0 && rx.differing == 0
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1).peekable();
    let set = match args.peek().map(String::as_str) {
        Some(s @ ("paper" | "tuned")) => {
            let s = s.to_string();
            args.next();
            Some(s)
        }
        _ => None,
    };
    let seconds: Option<f64> = args.next().map(|s| s.parse().expect("SECONDS is a number"));
    let mut ok = true;
    for chip in Chip::ALL {
        if let Some(t) = chip.missing_tool_for(pil::Lang::Rust) {
            eprintln!("skipped {chip}: {} missing (apt-get install {})", t.name, t.package);
            continue;
        }
        if set.as_deref() != Some("tuned") {
            ok &= paper(chip, seconds);
        }
        // The fixed-point reference's duty scale is the mps2-an386 PWM's; the STM32F4's differs.
        if set.as_deref() != Some("paper") && chip != Chip::Stm32f4 {
            ok &= tuned(chip, seconds);
        }
    }
    if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}
