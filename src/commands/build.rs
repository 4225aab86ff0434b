//! `rip build MODEL [--out DIR]`: the whole flow. Check; generate every target that fits (c, rust,
//! and f2812 when the model's channels exist on it, else a note) into `DIR/<target>/`; simulate
//! every scenario; verify back to back (MIL vs SIL-C, SIL-Rust, SIL-firmware, with the safety
//! properties and fault scenarios); run PIL on the emulated chips that fit (unless `--no-pil`);
//! write `DIR/report.html` and `DIR/model.json`; print a summary.
//! Exit 0 all good, 1 a requirement or verification failed, 2 invalid model, 3 no C compiler.

use crate::cli::BuildArgs;
use crate::exit::Exit;
use rip_codegen::emit;
use rip_codegen::report::{self, ScenarioPlot};
use rip_codegen::sil::{Kind, Unit};
use rip_model::{summary, terminal};
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run(args: &BuildArgs) -> Exit {
    let Ok(checked) = super::load(&args.model) else { return Exit::Invalid };
    let Some(model) = checked.model else { return Exit::Invalid };
    let bytes = checked.source.text.as_bytes();
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name));
    print!("{}", terminal::safe(&summary::text(&model)));
    let json = serde_json::to_string_pretty(&summary::json(&model)).expect("a JSON value serialises") + "\n";
    if let Err(e) = write_atomically(&out, "model.json", json.as_bytes()) {
        eprintln!("error: cannot write to {}: {e}", out.display());
        return Exit::Invalid;
    }
    // Generate every target that fits.
    let mut files = Vec::new();
    println!("\ngenerate:");
    for target in ["c", "rust", "f2812"] {
        let desc = rip_model::target::find(target).expect("a built-in target");
        match rip_codegen::generate(&model, bytes, desc) {
            Ok(g) => match emit::write_tree(&out.join(target), &g.files) {
                Ok(written) => {
                    let total: u64 = written.iter().map(|w| w.bytes as u64).sum();
                    println!(
                        "  {target:<6} {:>3} files {total:>8} bytes  {}",
                        written.len(),
                        out.join(target).display()
                    );
                    for w in &written {
                        let rel = w.path.strip_prefix(&out).unwrap_or(&w.path);
                        files.push((rel.display().to_string(), w.bytes));
                    }
                }
                Err(e) => {
                    eprintln!("error: {}", terminal::safe(&e.to_string()));
                    return Exit::Invalid;
                }
            },
            Err(e) => println!("  {target:<6} skipped: {}", terminal::safe(&e.to_string())),
        }
    }
    // Verify (this simulates every scenario in closed loop, MIL and SIL, too).
    let report = match super::verify::run_model(&model, bytes) {
        Ok(r) => r,
        Err(e) => return super::verify::error_exit(&e),
    };
    // Plots: MIL and SIL-C tilt per model scenario.
    let mut plots = Vec::new();
    if let Ok(unit) = Unit::generate(&model, bytes, Kind::C) {
        for sc in &model.scenarios {
            let Ok(mut mil) = rip_model::sim::ModelController::new(&model) else { break };
            let Ok(m) = rip_model::sim::report::run(&model, sc, &mut mil, false) else { continue };
            let s = match unit.load(&model) {
                Ok(mut c) => rip_model::sim::report::run(&model, sc, &mut c, false).ok(),
                Err(e) => return super::verify::error_exit(&e),
            };
            // The tilt unwrapped, so that a fallen, swinging rod draws as one curve.
            let tilt = |t: &rip_model::sim::Trace| {
                let mut last = 0.0f64;
                let mut acc = 0.0f64;
                t.rows
                    .iter()
                    .map(|r| {
                        let d = (r.tilt - last + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                            - std::f64::consts::PI;
                        last = r.tilt;
                        acc += d;
                        (r.t, acc)
                    })
                    .collect::<Vec<_>>()
            };
            plots.push(ScenarioPlot {
                name: sc.name.clone(),
                mil: tilt(&m.trace),
                sil: s.map(|r| tilt(&r.trace)).unwrap_or_default(),
            });
        }
    }
    let (pil, pil_errors) = if args.no_pil {
        (Vec::new(), 0)
    } else {
        super::pil::run_fitting(&model, bytes, &out, &mut |l| println!("{}", terminal::safe(&l)))
    };
    let file = args.model.file_name().map_or(String::new(), |f| f.to_string_lossy().into_owned());
    let html = report::render(&model, &file, &report, &plots, &files, &pil);
    match write_atomically(&out, "report.html", html.as_bytes()) {
        Ok(p) => println!("\nwrote {} ({} bytes)", p.display(), html.len()),
        Err(e) => {
            eprintln!("error: cannot write to {}: {e}", out.display());
            return Exit::Invalid;
        }
    }
    // Summary.
    let requirements = report.closed_loop.iter().filter(|c| c.code == "MIL").all(|c| c.requirements_pass);
    let pairs_ok = report.pairs.iter().all(|p| p.pass);
    let safety_ok = report.safety.iter().all(|p| p.pass);
    println!("\nsummary:");
    println!("  {:<28} {}", "requirements (MIL)", verdict(requirements));
    println!("  {:<28} {} ({} pairs)", "back-to-back MIL/SIL", verdict(pairs_ok), report.pairs.len());
    println!("  {:<28} {} ({} checks)", "safety properties", verdict(safety_ok), report.safety.len());
    for (k, why) in &report.skipped {
        println!("  skipped {k}: {}", terminal::safe(why));
    }
    for r in &pil {
        println!(
            "  {:<28} {} (cycles/step {}/{}/{}, .text {} B, stack {} B)",
            format!("PIL {}", r.chip),
            verdict(r.pass),
            r.cycles[0],
            r.cycles[1],
            r.cycles[2],
            r.core[0],
            r.stack
        );
    }
    let pil_ok = pil_errors == 0 && pil.iter().all(|r| r.pass);
    if requirements && report.pass && pil_ok { Exit::Ok } else { Exit::Failed }
}

fn verdict(ok: bool) -> &'static str {
    if ok { "pass" } else { "FAIL" }
}

/// Writes `dir/name` through a temporary file and a rename, so a reader never sees half a file
/// (and never through a link planted there: [`emit::write_file`]).
fn write_atomically(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    emit::write_file(dir, name, bytes)
}
