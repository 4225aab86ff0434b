//! `rip pil MODEL --target cortex-m4|stm32f4|atmega328p [--scenario NAME] [--duration T] [--out DIR] [--json]`:
//! the generated controller cross-compiled and run on an emulated chip, in closed loop with the
//! plant, compared with SIL and MIL on the same inputs.

use crate::cli::PilArgs;
use crate::exit::Exit;
use crate::progress::Progress;
use rip_codegen::pil::{self, Chip, Lang, PilError, PilRow, PilRun, RustPilRun};
use rip_model::terminal;
use rip_model::units::{Dim, parse_quantity};
use rip_model::verdict::{Verdict, Verdicts};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run(args: &PilArgs) -> Exit {
    let Some(chip) = Chip::from_target(&args.target) else {
        let message = format!(
            "`rip pil` runs on an emulated chip: --target cortex-m4, stm32f4 or atmega328p, not `{}`",
            args.target.escape_debug()
        );
        super::json_error(args.json, &message);
        eprintln!("error: {message}");
        return Exit::Invalid;
    };
    let (checked, model) = match super::load_model(&args.model, &args.overrides, args.json) {
        Ok(l) => l,
        Err(code) => return code,
    };
    if model.plant.is_none() {
        let message = format!("model `{}` has no [plant]: there is nothing to run the firmware against", model.name);
        super::json_error(args.json, &message);
        eprintln!("error: {message}");
        return Exit::Invalid;
    }
    let scenario = match pick_scenario(&model, args.scenario.as_deref(), args.duration.as_deref(), args.json) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let lang = if args.lang == "rust" { Lang::Rust } else { Lang::C };
    let folder = match lang {
        Lang::C => format!("pil-{chip}"),
        Lang::Rust => format!("pil-rust-{chip}"),
    };
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name).join(folder));
    // The folder is claimed first (refused if rip did not make it, locked), the firmware built in
    // a private scratch folder, and the whole build folder then written at once.
    let build = match super::output::ScratchBuild::start(&dir, args.force, &args.model, "pil") {
        Ok(b) => b,
        Err(message) => {
            super::json_error(args.json, &message);
            eprintln!("error: {}", terminal::safe(&message));
            return Exit::Invalid;
        }
    };
    let progress = Progress::new(args.quiet || args.json);
    progress.stage(format!("{} on {chip}: building and running {}", lang.label(), scenario.name));
    let bytes = checked.source.text.as_bytes();
    let result = match lang {
        Lang::C => pil::run(&model, bytes, chip, &scenario, build.path()).map(|r| (r, None)),
        Lang::Rust => pil::run_rust(&model, bytes, chip, &scenario, build.path()).map(|r| (r.rust.clone(), Some(r))),
    };
    drop(progress);
    if !matches!(result, Err(PilError::ToolMissing(_) | PilError::Codegen(_))) {
        // What was built is kept for a look, also when the build or the run failed.
        if let Err(message) = build.publish() {
            super::json_error(args.json, &message);
            eprintln!("error: {}", terminal::safe(&message));
            return Exit::Invalid;
        }
    }
    match result {
        Ok((r, pair)) => {
            let verdicts = Verdicts {
                behaviour: r.behaviour.clone(),
                equivalence: r.equivalence.clone(),
                safety: Verdict::not_checked(
                    "rip pil runs no fault scenarios; rip verify checks the safety properties",
                ),
            };
            if args.json {
                let mut value = to_json(&r, &verdicts, model.period);
                value["lang"] = lang.name().into();
                if let Some(p) = &pair {
                    value["toolchain"] = toolchain_line(chip).into();
                    value["vs_c"] = vs_c_json(p);
                }
                value["ok"] = true.into();
                println!("{}", terminal::safe_json(&value.to_string()));
            } else {
                print_table(&r, model.period);
                if let Some(p) = &pair {
                    print_vs_c(p, chip);
                }
                print!("\n{}", verdicts.terminal(super::color_stdout()));
            }
            if verdicts.failed() { Exit::Failed } else { Exit::Ok }
        }
        Err(PilError::ToolMissing(t)) => {
            let message = format!("{} missing: apt-get install {}", t.name, t.package);
            super::json_error(args.json, &message);
            eprintln!("error: {message}");
            Exit::ToolMissing
        }
        Err(e @ PilError::Codegen(_)) => {
            super::json_error(args.json, &e.to_string());
            eprintln!("error: {}: {e}", rip_model::terminal::path(&args.model));
            Exit::Invalid
        }
        Err(e) => {
            super::json_error(args.json, &e.to_string());
            eprintln!("error: {e}");
            Exit::Failed
        }
    }
}

/// The scenario `name` of `model` (its first, or a plain 10 s run, if `None`), cut to
/// `duration` (`"2 s"`) if given; an error printed (as JSON with `json`) if there is none.
pub(crate) fn pick_scenario(
    model: &rip_model::ir::Model,
    name: Option<&str>,
    duration: Option<&str>,
    json: bool,
) -> Result<rip_model::ir::Scenario, Exit> {
    let mut scenario = match name {
        Some(name) => match model.scenario(name) {
            Some(s) => s.clone(),
            None => {
                let names: Vec<&str> = model.scenarios.iter().map(|s| s.name.as_str()).collect();
                let message = format!("model `{}` has no scenario `{name}`; it has: {}", model.name, names.join(", "));
                super::json_error(json, &message);
                eprintln!("error: {}", terminal::safe(&message));
                return Err(Exit::Invalid);
            }
        },
        None => model.scenarios.first().cloned().unwrap_or_else(|| rip_model::sim::plain_scenario("default", 10.0)),
    };
    if let Some(d) = duration {
        match parse_quantity(d) {
            Ok(q)
                if q.dim == Dim::TIME
                    && q.si >= model.period
                    && rip_model::sim::check_length(q.si, model.period, scenario.substeps, false).is_ok() =>
            {
                scenario.duration = q.si;
            }
            _ => {
                let message = format!(
                    "--duration {d:?}: expected a time from one control period ({}) up to 24 h (\"2 s\")",
                    rip_model::display::time(model.period)
                );
                super::json_error(json, &message);
                eprintln!("error: {}", terminal::safe(&message));
                return Err(Exit::Invalid);
            }
        }
    }
    Ok(scenario)
}

/// The `--json` object.
fn to_json(r: &PilRun, verdicts: &Verdicts, period: f64) -> serde_json::Value {
    let d = &r.deviation;
    let row = r.row(period);
    json!({
        "verdicts": verdicts.to_json(),
        "target": r.chip.name(),
        "scenario": r.scenario,
        "steps": r.steps,
        "cycles_per_step": {"min": r.cycles.min, "median": r.cycles.median, "max": r.cycles.max},
        "clock_hz": row.clock_hz,
        "period_share": {"median": row.period_share[0], "max": row.period_share[1]},
        "metrics": row.metrics,
        "requirements": row.requirements,
        "cycles_meaning": match r.chip {
            Chip::CortexM4 | Chip::Stm32f4 => "instructions executed by NAME_step (QEMU -icount, read through SysTick)",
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

/// The Rust toolchain used for `chip`, in words.
fn toolchain_line(chip: Chip) -> String {
    pil::rust::toolchain(chip.rust_triple()).map_or_else(String::new, |t| t.describe(chip.rust_triple()))
}

/// `"vs_c"`: PIL-Rust against PIL-C, step by step, and the C core's figures beside Rust's.
fn vs_c_json(p: &RustPilRun) -> serde_json::Value {
    let c = &p.c;
    json!({
        "steps_differing": p.steps_differing,
        "first_step": p.first_step,
        "cycles_per_step": {"min": c.cycles.min, "median": c.cycles.median, "max": c.cycles.max},
        "text_bytes": c.core.text,
        "data_bytes": c.core.data,
        "bss_bytes": c.core.bss,
        "stack_bytes": c.stack_bytes,
        "image": {"text_bytes": c.image.text, "data_bytes": c.image.data, "bss_bytes": c.image.bss},
        "equivalence": c.equivalence.to_json(),
    })
}

fn print_vs_c(p: &RustPilRun, chip: Chip) {
    let (c, r) = (&p.c, &p.rust);
    println!(
        "  vs PIL-C          {} of {} steps differ{}",
        p.steps_differing,
        r.steps.max(c.steps),
        p.first_step.map_or(String::new(), |k| format!(", first at step {k}"))
    );
    let ratio = |a: u64, b: u64| if b == 0 { "-".to_string() } else { format!("{:.2}×", a as f64 / b as f64) };
    println!(
        "  C core            {} per step min {}  median {}  max {}  .text {} B  stack {} B  (Rust/C: median {}, .text {})",
        if chip.counts_instructions() { "instructions" } else { "cycles" },
        c.cycles.min,
        c.cycles.median,
        c.cycles.max,
        c.core.text,
        c.stack_bytes,
        ratio(r.cycles.median, c.cycles.median),
        ratio(r.core.text, c.core.text)
    );
    println!("  toolchain         {}", toolchain_line(chip));
}

fn print_table(r: &PilRun, period: f64) {
    let d = &r.deviation;
    let row = r.row(period);
    println!(
        "{} `{}` on {} ({} steps, {:.1} s wall):",
        r.lang.label(),
        terminal::safe(&r.scenario),
        r.chip,
        r.steps,
        r.wall_seconds
    );
    println!(
        "  {:<17} min {}  median {}  max {}  ({} and {} of the {} period at {})",
        format!("{} per step", row.cycles_unit),
        r.cycles.min,
        r.cycles.median,
        r.cycles.max,
        rip_model::display::percent(row.period_share[0]),
        rip_model::display::percent(row.period_share[1]),
        rip_model::display::time(period),
        rip_model::display::hz(row.clock_hz as f64),
    );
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
    let m = &r.metrics;
    println!(
        "  closed loop       upright {}, max tilt {}{}",
        rip_model::display::time(m.upright_time_s),
        rip_model::display::deg(m.max_tilt_rad),
        m.fall_time_s.map_or(String::new(), |t| format!(", fell at {}", rip_model::display::time(t)))
    );
    for q in &r.requirements {
        println!("  requirement       {}", q.describe());
    }
}

/// What [`run_fitting`] found.
#[derive(Debug, Default)]
pub struct Fitting {
    /// The runs that completed.
    pub rows: Vec<PilRow>,
    /// Chips not run, with the reason (`PIL cortex-m4`, "channel … not on this chip"): not checked.
    pub skipped: Vec<(String, String)>,
    /// Chips whose run did not complete (an emulator that crashed), with the error: failed.
    pub failed: Vec<(String, String)>,
    /// The closed-loop trace of each completed run, (chip, scenario, trace), for the report's plots.
    pub traces: Vec<(String, String, rip_model::sim::Trace)>,
}

/// PIL on every emulated chip whose channels fit the model and whose tools are installed, over the
/// model's first scenario, with the C core and then the Rust crate (compared with the C run step
/// by step). A chip that does not fit, or lacks a tool, is skipped with its reason.
/// A run that does not complete (an emulator that crashed) is listed in [`Fitting::failed`].
pub fn run_fitting(
    model: &rip_model::ir::Model,
    bytes: &[u8],
    out: &Path,
    progress: &Progress,
    say: &mut dyn FnMut(String),
) -> Fitting {
    let mut found = Fitting::default();
    let Some(scenario) = model.scenarios.first() else {
        found.skipped.push(("PIL".into(), "the model declares no scenario to run".into()));
        return found;
    };
    say(format!("\nprocessor in the loop ({}):", scenario.name));
    let chips = rip_model::target::chips_for(model);
    for chip in Chip::ALL.into_iter().filter(|c| chips.contains(&c.name())) {
        let label = format!("PIL {chip}");
        if let Err(e) = rip_codegen::generate(model, bytes, chip.target()) {
            say(format!("  {chip:<10} skipped: {e}"));
            found.skipped.push((label, super::does_not_fit(&e)));
            continue;
        }
        if let Some(t) = chip.missing_tool() {
            say(format!("  {chip:<10} skipped: {}", t.missing()));
            found.skipped.push((label, t.missing()));
            continue;
        }
        progress.stage(format!("PIL on {chip}: building and running {}", scenario.name));
        let dir = out.join(format!("pil-{chip}"));
        let c = match pil::run(model, bytes, chip, scenario, &dir) {
            Ok(r) => {
                let row = r.row(model.period);
                say(format!(
                    "  {chip:<10} {} steps in {:.1} s: behaviour {}, equivalence {}",
                    r.steps,
                    r.wall_seconds,
                    row.behaviour.status.word(),
                    row.equivalence.status.word()
                ));
                found.rows.push(row);
                found.traces.push((chip.name().to_string(), r.scenario.clone(), r.trace.clone()));
                r
            }
            Err(e) => {
                say(format!("  {chip:<10} FAIL: {e}"));
                found.failed.push((label, e.to_string()));
                continue;
            }
        };
        // The Rust crate on the same chip, against that run step by step.
        let label = format!("{} {chip}", Lang::Rust.label());
        let rust_tool = chip.rust_tool();
        if rust_tool.find().is_none() {
            let why = rust_tool.missing();
            say(format!("  {:<10} skipped: {why}", format!("{chip} Rust")));
            found.skipped.push((label, why));
            continue;
        }
        progress.stage(format!("PIL-Rust on {chip}: building and running {}", scenario.name));
        match pil::run_rust_beside(model, bytes, scenario, &dir, c) {
            Ok(p) => {
                let row = p.rust.row(model.period);
                say(format!(
                    "  {:<10} {} steps in {:.1} s: behaviour {}, equivalence {} ({} of them differ from PIL-C)",
                    format!("{chip} Rust"),
                    p.rust.steps,
                    p.rust.wall_seconds,
                    row.behaviour.status.word(),
                    row.equivalence.status.word(),
                    p.steps_differing
                ));
                found.rows.push(row);
            }
            Err(e) => {
                say(format!("  {:<10} FAIL: {e}", format!("{chip} Rust")));
                found.failed.push((label, e.to_string()));
            }
        }
    }
    found
}
