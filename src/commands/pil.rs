//! `rip pil MODEL --target cortex-m4|atmega328p [--scenario NAME] [--duration T] [--out DIR] [--json]`:
//! the generated controller cross-compiled and run on an emulated chip, in closed loop with the
//! plant, compared with SIL and MIL on the same inputs.

use crate::cli::PilArgs;
use crate::exit::Exit;
use rip_codegen::pil::{self, Chip, PilError, PilRun};
use rip_model::terminal;
use rip_model::units::{Dim, parse_quantity};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run(args: &PilArgs) -> Exit {
    let Some(chip) = Chip::from_target(&args.target) else {
        eprintln!(
            "error: `rip pil` runs on an emulated chip: --target cortex-m4 or atmega328p, not `{}`",
            args.target.escape_debug()
        );
        return Exit::Invalid;
    };
    let Ok(checked) = super::load(&args.model) else { return Exit::Invalid };
    let Some(model) = checked.model else { return Exit::Invalid };
    let mut scenario = match &args.scenario {
        Some(name) => match model.scenario(name) {
            Some(s) => s.clone(),
            None => {
                let names: Vec<&str> = model.scenarios.iter().map(|s| s.name.as_str()).collect();
                eprintln!(
                    "error: {}",
                    terminal::safe(&format!(
                        "model `{}` has no scenario `{name}`; it has: {}",
                        model.name,
                        names.join(", ")
                    ))
                );
                return Exit::Invalid;
            }
        },
        None => model.scenarios.first().cloned().unwrap_or_else(|| rip_model::sim::plain_scenario("default", 10.0)),
    };
    if let Some(d) = &args.duration {
        match parse_quantity(d) {
            Ok(q)
                if q.dim == Dim::TIME
                    && rip_model::sim::check_length(q.si, model.period, scenario.substeps, false).is_ok() =>
            {
                scenario.duration = q.si;
            }
            _ => {
                eprintln!("error: --duration {d:?}: expected a positive time up to 24 h (\"2 s\")");
                return Exit::Invalid;
            }
        }
    }
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name).join(format!("pil-{chip}")));
    match pil::run(&model, checked.source.text.as_bytes(), chip, &scenario, &dir) {
        Ok(r) => {
            if args.json {
                println!("{}", terminal::safe_json(&to_json(&r).to_string()));
            } else {
                print_table(&r);
            }
            if r.pass { Exit::Ok } else { Exit::Failed }
        }
        Err(PilError::ToolMissing(t)) => {
            eprintln!("error: {} missing: apt-get install {}", t.name, t.package);
            Exit::ToolMissing
        }
        Err(e @ PilError::Codegen(_)) => {
            eprintln!("error: {}", terminal::safe(&format!("{}: {e}", args.model.display())));
            Exit::Invalid
        }
        Err(e) => {
            eprintln!("error: {}", terminal::safe(&e.to_string()));
            Exit::Failed
        }
    }
}

/// The `--json` object.
fn to_json(r: &PilRun) -> serde_json::Value {
    let d = &r.deviation;
    json!({
        "pass": r.pass,
        "target": r.chip.name(),
        "scenario": r.scenario,
        "steps": r.steps,
        "cycles_per_step": {"min": r.cycles.min, "median": r.cycles.median, "max": r.cycles.max},
        "cycles_meaning": match r.chip {
            Chip::CortexM4 => "instructions executed by NAME_step (QEMU -icount, read through SysTick)",
            Chip::Atmega328p => "CPU cycles of NAME_step, exact (simavr), bracket included (2 cycles)",
        },
        "text_bytes": r.core.text,
        "data_bytes": r.core.data,
        "bss_bytes": r.core.bss,
        "stack_bytes": r.stack_bytes,
        "image": {"text_bytes": r.image.text, "data_bytes": r.image.data, "bss_bytes": r.image.bss},
        "wall_seconds": r.wall_seconds,
        "max_dev": {
            "sil": {
                "steps_differing": d.sil_steps_differing,
                "first_step": d.sil_first_step,
                "max_output": d.sil_max_output,
            },
            "mil": {
                "duty": d.mil_max_duty,
                "duty_tolerance": d.mil_duty_tolerance,
                "direction_steps": d.mil_direction_steps,
                "near_zero_steps": d.mil_near_zero_steps,
                "first_step": d.mil_first_step,
            },
        },
    })
}

fn print_table(r: &PilRun) {
    let d = &r.deviation;
    println!("PIL `{}` on {} ({} steps, {:.1} s wall):", terminal::safe(&r.scenario), r.chip, r.steps, r.wall_seconds);
    let unit = if r.chip == Chip::CortexM4 { "instructions" } else { "cycles" };
    println!("  {unit} per step   min {}  median {}  max {}", r.cycles.min, r.cycles.median, r.cycles.max);
    println!("  core              .text {} B  .data {} B  .bss {} B", r.core.text, r.core.data, r.core.bss);
    println!("  stack             {} B (painted, PIL main included)", r.stack_bytes);
    println!(
        "  vs SIL            {} of {} steps differ{}",
        d.sil_steps_differing,
        r.steps,
        d.sil_first_step.map_or(String::new(), |k| format!(", first at step {k}"))
    );
    println!(
        "  vs MIL            max duty deviation {:.2e} (tolerance {:.2e}), {} direction mismatches, {} near-zero steps",
        d.mil_max_duty, d.mil_duty_tolerance, d.mil_direction_steps, d.mil_near_zero_steps
    );
    println!("  verdict           {}", if r.pass { "pass" } else { "FAIL" });
}

/// PIL on every emulated chip whose channels fit the model and whose tools are installed, over the
/// model's first scenario. A chip that does not fit, or lacks a tool, is skipped with a note.
/// Returns the runs and the number of chips whose run failed to complete.
pub fn run_fitting(
    model: &rip_model::ir::Model,
    bytes: &[u8],
    out: &Path,
    say: &mut dyn FnMut(String),
) -> (Vec<rip_codegen::report::PilRow>, usize) {
    let Some(scenario) = model.scenarios.first() else { return (Vec::new(), 0) };
    let (mut rows, mut errors) = (Vec::new(), 0);
    say(format!("\nprocessor in the loop ({}):", scenario.name));
    for chip in Chip::ALL {
        if let Err(e) = rip_codegen::generate(model, bytes, chip.target()) {
            say(format!("  {chip:<10} skipped: {e}"));
            continue;
        }
        if let Some(t) = chip.missing_tool() {
            say(format!("  {chip:<10} skipped: {} missing (apt-get install {})", t.name, t.package));
            continue;
        }
        match pil::run(model, bytes, chip, scenario, &out.join(format!("pil-{chip}"))) {
            Ok(r) => {
                say(format!(
                    "  {chip:<10} {} steps in {:.1} s: {}",
                    r.steps,
                    r.wall_seconds,
                    if r.pass { "pass" } else { "FAIL" }
                ));
                rows.push(rip_codegen::report::PilRow {
                    chip: chip.name().to_string(),
                    scenario: r.scenario.clone(),
                    steps: r.steps,
                    cycles: [r.cycles.min, r.cycles.median, r.cycles.max],
                    core: [r.core.text, r.core.data, r.core.bss],
                    stack: r.stack_bytes,
                    pass: r.pass,
                });
            }
            Err(e) => {
                say(format!("  {chip:<10} FAIL: {e}"));
                errors += 1;
            }
        }
    }
    (rows, errors)
}
