//! `rip check MODEL [--json]`.

use crate::cli::CheckArgs;
use crate::exit::Exit;
use rip_model::{Severity, summary, terminal};
use serde_json::json;

/// Runs the command.
pub fn run(args: &CheckArgs) -> Exit {
    if !args.json {
        return match super::load_model(&args.model, &args.overrides, false) {
            Ok((_, m)) => {
                eprintln!(
                    "ok: `{}` is valid: {} blocks, period {} s",
                    terminal::safe(&m.name),
                    m.blocks.len(),
                    m.period
                );
                Exit::Ok
            }
            Err(code) => code,
        };
    }
    let checked = match super::check_with(&args.model, &args.overrides.set) {
        Ok(c) => c,
        Err(e) => {
            let out = json!({
                "ok": false,
                "file": args.model.display().to_string(),
                "errors": 1,
                "warnings": 0,
                "diagnostics": [{ "severity": "error", "code": "unreadable", "message": e,
                                  "line": null, "column": null, "help": null }],
            });
            println!("{}", terminal::safe_json(&out.to_string()));
            return Exit::Invalid;
        }
    };
    let errors = checked.error_count();
    let out = json!({
        "ok": checked.model.is_some(),
        "file": checked.source.name,
        "errors": errors,
        "warnings": checked.diagnostics.iter().filter(|d| d.severity == Severity::Warning).count(),
        "diagnostics": checked.diagnostics.iter().map(|d| d.to_json(&checked.source)).collect::<Vec<_>>(),
        "model": checked.model.as_ref().map(summary::json),
    });
    println!("{}", terminal::safe_json(&out.to_string()));
    if checked.model.is_some() { Exit::Ok } else { Exit::Invalid }
}
