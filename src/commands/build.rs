//! `rip build MODEL [--out DIR]`: the whole flow. Check; generate every target that fits (c, rust,
//! and each chip whose channels the model's blocks name, else a note) into `DIR/<target>/`;
//! simulate every scenario; verify back to back (MIL vs SIL-C, SIL-Rust, SIL-firmware, with the
//! safety properties and fault scenarios); run PIL on the emulated chips that fit (unless
//! `--no-pil`); write `DIR/report.html` and `DIR/model.json`; print the three verdicts.
//! A model without `[plant]` gets its code and a report whose verdicts are all not checked.
//! Exit 0 when nothing checked failed, 1 when a checked verdict failed, 2 invalid model, 3 no C
//! compiler.

use crate::cli::BuildArgs;
use crate::exit::Exit;
use rip_codegen::emit;
use rip_codegen::report::{self, ScenarioPlot};
use rip_codegen::sil::verify::Report;
use rip_codegen::sil::{Kind, Unit};
use rip_model::ir::Model;
use rip_model::summary;
use std::path::{Path, PathBuf};

/// The targets `rip build` generates, each where the model fits it.
const TARGETS: [&str; 5] = ["c", "rust", "f2812", "cortex-m4", "atmega328p"];

/// Why a model without a plant has no verdicts.
const NO_PLANT: &str = "no [plant]: nothing to simulate the controller against";

/// Runs the command.
pub fn run(args: &BuildArgs) -> Exit {
    let Ok(checked) = super::load(&args.model) else { return Exit::Invalid };
    let Some(model) = checked.model else { return Exit::Invalid };
    let bytes = checked.source.text.as_bytes();
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name));
    print!("{}", summary::text(&model));
    let json = serde_json::to_string_pretty(&summary::json(&model)).expect("a JSON value serialises") + "\n";
    if let Err(e) = write_atomically(&out, "model.json", json.as_bytes()) {
        eprintln!("error: cannot write to {}: {e}", out.display());
        return Exit::Invalid;
    }
    // Generate every target that fits: the portable ones and each chip whose channels exist.
    let mut files = Vec::new();
    println!("\ngenerate:");
    for target in TARGETS {
        let desc = rip_model::target::find(target).expect("a built-in target");
        match rip_codegen::generate(&model, bytes, desc) {
            Ok(g) => match emit::write_tree(&out.join(target), &g.files) {
                Ok(written) => {
                    let total: u64 = written.iter().map(|w| w.bytes as u64).sum();
                    println!(
                        "  {target:<10} {:>3} files {total:>8} bytes  {}",
                        written.len(),
                        out.join(target).display()
                    );
                    for w in &written {
                        let rel = w.path.strip_prefix(&out).unwrap_or(&w.path);
                        files.push((rel.display().to_string(), w.bytes));
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return Exit::Invalid;
                }
            },
            Err(e) => println!("  {target:<10} skipped: {e}"),
        }
    }
    if model.plant.is_none() {
        let report = Report::unchecked(&model, NO_PLANT);
        return finish(args, &model, &out, &report, &[], &files);
    }
    // Verify (this simulates every scenario in closed loop, MIL and SIL, too).
    let mut report = match super::verify::run_model(&model, bytes) {
        Ok(r) => r,
        Err(e) => return super::verify::error_exit(&e),
    };
    // Plots: MIL (with the logged blocks) and SIL-C per model scenario, PIL where it ran.
    let mut plots = Vec::new();
    if let Ok(unit) = Unit::generate(&model, bytes, Kind::C) {
        for sc in &model.scenarios {
            let Ok(mut mil) = rip_model::sim::ModelController::new(&model) else { break };
            let Ok(m) = rip_model::sim::report::run(&model, sc, &mut mil, false) else { continue };
            let mut traces = vec![("MIL".to_string(), m.trace)];
            match unit.load(&model) {
                Ok(mut c) => {
                    if let Ok(r) = rip_model::sim::report::run(&model, sc, &mut c, false) {
                        traces.push(("SIL-C".to_string(), r.trace));
                    }
                }
                Err(e) => return super::verify::error_exit(&e),
            }
            plots.push(ScenarioPlot { name: sc.name.clone(), traces });
        }
    }
    if !args.no_pil {
        let found = super::pil::run_fitting(&model, bytes, &out, &mut |l| println!("{l}"));
        for (chip, scenario, trace) in found.traces {
            if let Some(p) = plots.iter_mut().find(|p| p.name == scenario) {
                p.traces.push((format!("PIL {chip}"), trace));
            }
        }
        report.add_pil(found.rows, found.skipped, found.failed);
    }
    finish(args, &model, &out, &report, &plots, &files)
}

/// Writes the report, prints the summary and picks the exit code: 1 when a checked verdict failed.
fn finish(
    args: &BuildArgs,
    model: &Model,
    out: &Path,
    report: &Report,
    plots: &[ScenarioPlot],
    files: &[(String, usize)],
) -> Exit {
    let file = args.model.file_name().map_or(String::new(), |f| f.to_string_lossy().into_owned());
    let html = report::render(model, &file, report, plots, files);
    match write_atomically(out, "report.html", html.as_bytes()) {
        Ok(p) => println!("\nwrote {} ({} bytes)", p.display(), html.len()),
        Err(e) => {
            eprintln!("error: cannot write to {}: {e}", out.display());
            return Exit::Invalid;
        }
    }
    println!();
    for r in &report.pil {
        println!(
            "  PIL {:<10} {} per step {}/{}/{} (min/median/max, {} of the period at most), .text {} B, stack {} B",
            r.chip,
            r.cycles_unit,
            r.cycles[0],
            r.cycles[1],
            r.cycles[2],
            rip_model::display::percent(r.period_share[1]),
            r.core[0],
            r.stack
        );
    }
    print!("{}", report.verdicts.terminal(super::color_stdout()));
    if report.verdicts.failed() { Exit::Failed } else { Exit::Ok }
}

/// Writes `dir/name` through a temporary file and a rename, so a reader never sees half a file.
fn write_atomically(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes)?;
    let dest = dir.join(name);
    std::fs::rename(&tmp, &dest)?;
    Ok(dest)
}
