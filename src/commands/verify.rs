//! `rip verify MODEL [--json]`: back-to-back MIL / SIL.

use crate::cli::VerifyArgs;
use crate::exit::Exit;
use rip_codegen::sil::verify::{self, Report};
use rip_codegen::sil::{Kind, SilError, Unit};
use rip_model::ir::Model;
use rip_model::terminal;

/// Random steps per random sequence.
pub const RANDOM_STEPS: usize = 2000;

/// Runs the command.
pub fn run(args: &VerifyArgs) -> Exit {
    let Ok(checked) = super::load(&args.model) else { return Exit::Invalid };
    let Some(model) = checked.model else { return Exit::Invalid };
    match run_model(&model, checked.source.text.as_bytes()) {
        Ok(report) => {
            if !args.json {
                print!("{}", terminal::safe(&table(&report)));
            }
            let (pil, pil_errors) = if args.no_pil {
                (Vec::new(), 0)
            } else {
                // The firmware is built in a private scratch folder (random name, mode 0700,
                // removed when dropped): `rip verify` writes no output.
                let json = args.json;
                match rip_codegen::private::temp_dir("rip-verify-pil-") {
                    Ok(scratch) => {
                        super::pil::run_fitting(&model, checked.source.text.as_bytes(), scratch.path(), &mut |l| {
                            let l = terminal::safe(&l);
                            if json { eprintln!("{l}") } else { println!("{l}") }
                        })
                    }
                    Err(e) => {
                        eprintln!("error: cannot create a private folder for the PIL builds: {e}");
                        (Vec::new(), 1)
                    }
                }
            };
            let pass = report.pass && pil_errors == 0 && pil.iter().all(|r| r.pass);
            if args.json {
                let mut v = serde_json::to_value(&report).expect("the report serialises");
                v["pil"] = serde_json::to_value(&pil).expect("PIL rows serialise");
                v["pass"] = serde_json::Value::Bool(pass);
                let json = serde_json::to_string_pretty(&v).expect("JSON prints");
                println!("{}", terminal::safe_json(&json));
            }
            if pass { Exit::Ok } else { Exit::Failed }
        }
        Err(e) => error_exit(&e),
    }
}

/// Prints `e` and picks the exit code (3 for a missing tool).
pub fn error_exit(e: &SilError) -> Exit {
    eprintln!("error: {}", terminal::safe(&e.to_string()));
    match e {
        SilError::ToolMissing(_) => Exit::ToolMissing,
        SilError::Codegen(_) | SilError::Cache(_) => Exit::Invalid,
        _ => Exit::Failed,
    }
}

/// Generates every SIL code that fits the model (skipping, with the reason, targets whose channels
/// the model's blocks do not fit) and verifies them.
pub fn run_model(model: &Model, bytes: &[u8]) -> Result<Report, SilError> {
    let mut units = Vec::new();
    let mut skipped = Vec::new();
    for kind in [Kind::C, Kind::Rust, Kind::Firmware] {
        match Unit::generate(model, bytes, kind) {
            Ok(u) => units.push(u),
            Err(SilError::Codegen(e)) if kind == Kind::Firmware => {
                skipped.push((kind.label().to_string(), e.to_string()))
            }
            Err(e) => return Err(e),
        }
    }
    let mut r = verify::verify(model, &units, RANDOM_STEPS)?;
    r.skipped = skipped;
    Ok(r)
}

/// The human-readable report.
pub fn table(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = format!("verify `{}`: {}\n{}\n\n", r.model, if r.pass { "PASS" } else { "FAIL" }, r.method);
    let _ = writeln!(
        s,
        "{:<8} {:<13} {:<14} {:>10} {:>10} {:>10} {:>7} {:>16}  verdict",
        "a", "b", "output", "max_abs", "max_rel", "tolerance", "ambig", "first violation"
    );
    for p in &r.pairs {
        let first = match (&p.first_violation_run, p.first_violation_step) {
            (Some(run), Some(k)) => format!("{run}@{k}"),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "{:<8} {:<13} {:<14} {:>10.4} {:>10.2e} {:>10.4} {:>7} {:>16}  {}",
            p.a,
            p.b,
            p.output,
            p.max_abs,
            p.max_rel,
            p.tolerance,
            p.ambiguous,
            first,
            if p.pass { "pass" } else { "FAIL" }
        );
    }
    let _ = writeln!(s, "\ntolerances:");
    let mut rules: Vec<&str> = r.pairs.iter().map(|p| p.tolerance_rule.as_str()).collect();
    rules.dedup();
    for rule in rules {
        let _ = writeln!(s, "  {rule}");
    }
    let _ = writeln!(s, "\nsafety properties:");
    for p in &r.safety {
        let fig = p.figure.map_or(String::new(), |f| format!(" ({f:.4})"));
        let _ = writeln!(
            s,
            "  {:<13} {:<22} {:>8} checks {:>5} violations {}{fig}  {}",
            p.code,
            p.name,
            p.checked,
            p.violations,
            p.first.as_deref().map_or(String::new(), |f| format!("first: {f}")),
            if p.pass { "pass" } else { "FAIL" }
        );
    }
    let _ = writeln!(s, "\nclosed loop (side by side; not compared, see above):");
    for c in &r.closed_loop {
        let m = &c.metrics;
        let _ = writeln!(
            s,
            "  {:<24} {:<13} upright {:>6}s  max tilt {:>8} rad  requirements {}",
            c.scenario,
            c.code,
            m.get("upright_time_s").map_or("-".into(), |v| v.to_string()),
            m.get("max_tilt_rad").and_then(|v| v.as_f64()).map_or("-".into(), |v| format!("{v:.4}")),
            if c.requirements_pass { "pass" } else { "FAIL" }
        );
    }
    for (k, why) in &r.skipped {
        let _ = writeln!(s, "skipped {k}: {why}");
    }
    s
}
