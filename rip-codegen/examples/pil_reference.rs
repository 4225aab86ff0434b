//! Generated against hand-written: the paper's controller on both emulated chips.
//!
//! ```text
//! cargo run --release -p rip-codegen --example pil_reference [-- SECONDS]
//! ```
//!
//! For each chip, runs the generated core in PIL through the model's first scenario (full length
//! unless SECONDS is given), then builds the same PIL firmware with the hand-written
//! `benches/reference/paper_rip_ref.c` in place of the core, with the same flags, replays the
//! recorded inputs, checks that every output is the same, and prints cycles per step and
//! section sizes of both, with their ratios. Not a test: it needs the cross tools and takes a
//! few seconds.

use rip_codegen::pil::{self, Chip, CycleStats, Firmware, Link};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let seconds: Option<f64> = std::env::args().nth(1).map(|s| s.parse().expect("SECONDS is a number"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let reference = std::fs::read_to_string(root.join("benches/reference/paper_rip_ref.c")).expect("the reference");
    let mut ok = true;
    for (chip, example) in [(Chip::CortexM4, "paper-rip-m4"), (Chip::Atmega328p, "paper-rip-avr")] {
        if let Some(t) = chip.missing_tool() {
            eprintln!("skipped {chip}: {} missing (apt-get install {})", t.name, t.package);
            continue;
        }
        let path = root.join("examples").join(format!("{example}.toml"));
        let checked = rip_model::check_file(&path).expect("the example reads");
        let model = checked.model.expect("the example is valid");
        let mut scenario = model.scenarios[0].clone();
        if let Some(s) = seconds {
            scenario.duration = s;
        }
        let dir = rip_codegen::private::temp_dir(&format!("rip-pil-reference-{chip}-")).expect("a folder").keep();
        let gen_dir = dir.join("generated");
        let run = pil::run(&model, checked.source.text.as_bytes(), chip, &scenario, &gen_dir).expect("PIL runs");

        // The same build with the reference as the core.
        let ref_dir = dir.join("reference");
        let mut fw: Firmware = pil::build(&model, checked.source.text.as_bytes(), chip, &ref_dir).expect("builds");
        let core = format!("{}.c", fw.program.name);
        let obj = format!("{}.o", fw.program.name);
        std::fs::write(ref_dir.join(&core), &reference).unwrap();
        pil::compile(chip, &ref_dir, &[&core], &obj, false).expect("the reference compiles");
        let mut sources = vec!["rip_pil.c"];
        if chip == Chip::CortexM4 {
            sources.push("startup.c");
        }
        sources.push(&obj);
        pil::compile(chip, &ref_dir, &sources, "firmware-pil.elf", true).expect("the reference links");
        fw.core = pil::sizes(chip, &ref_dir, &obj).unwrap();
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
        let hand = CycleStats::of(&cycles);
        let gen_sum: u64 = run.records.iter().map(|r| r.cycles).sum();
        let hand_sum: u64 = cycles.iter().sum();
        let unit = if chip == Chip::CortexM4 { "instructions" } else { "cycles" };
        println!("{chip} ({example}, `{}`, {} steps, PIL wall {:.2} s):", scenario.name, run.steps, run.wall_seconds);
        println!("  {unit}/step       min  median     max     mean");
        let mean = |s: u64| s as f64 / run.steps.max(1) as f64;
        let g = run.cycles;
        println!("  generated     {:6} {:7} {:7} {:8.1}", g.min, g.median, g.max, mean(gen_sum));
        println!("  hand-written  {:6} {:7} {:7} {:8.1}", hand.min, hand.median, hand.max, mean(hand_sum));
        let ratio = |a: u64, b: u64| a as f64 / b.max(1) as f64;
        println!(
            "  ratio         {:6.3} {:7.3} {:7.3} {:8.3}",
            ratio(g.min, hand.min),
            ratio(g.median, hand.median),
            ratio(g.max, hand.max),
            ratio(gen_sum, hand_sum)
        );
        println!(
            "  .text bytes   generated {}  hand-written {}  ratio {:.3}",
            run.core.text,
            fw.core.text,
            ratio(run.core.text, fw.core.text)
        );
        println!(
            "  .data/.bss    generated {}/{}  hand-written {}/{}; stack {} / {} B",
            run.core.data, run.core.bss, fw.core.data, fw.core.bss, run.stack_bytes, stack
        );
        println!("  outputs       {differing} of {} steps differ (must be 0)", run.steps);
        println!("  PIL equivalence {}", run.equivalence);
        ok &= differing == 0 && run.equivalence.is_pass();
        let _ = std::fs::remove_dir_all(&dir);
    }
    if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}
