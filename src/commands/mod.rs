//! One module per subcommand.

pub mod analyze;
pub mod build;
pub mod check;
pub mod r#gen;
pub mod pil;
pub mod schema;
pub mod sim;
pub mod verify;

use crate::exit::Exit;
use rip_model::{Checked, render};
use std::io::IsTerminal;
use std::path::Path;

/// Loads, checks and elaborates `path` for a command that reads a model: the text and the model.
/// On failure the diagnostics go to stderr and, with `json`, one JSON object to stdout
/// (`{"ok": false, "error", "file", "diagnostics": [...]}`); the caller exits with the code.
pub fn load_model(path: &Path, json: bool) -> Result<(Checked, rip_model::ir::Model), Exit> {
    match rip_model::check_file(path) {
        Ok(mut c) => {
            if !c.diagnostics.is_empty() {
                eprint!("{}", render::render_all(&c.diagnostics, &c.source, color()));
            }
            match c.model.take() {
                Some(m) => Ok((c, m)),
                None => {
                    if json {
                        let diagnostics: Vec<_> = c.diagnostics.iter().map(|d| d.to_json(&c.source)).collect();
                        let out = serde_json::json!({
                            "ok": false,
                            "error": format!("{} is not a valid model: {} error(s)", c.source.name, c.error_count()),
                            "file": c.source.name,
                            "diagnostics": diagnostics,
                        });
                        println!("{}", rip_model::terminal::safe_json(&out.to_string()));
                    }
                    Err(Exit::Invalid)
                }
            }
        }
        Err(e) => {
            eprintln!("error: {}", rip_model::terminal::safe(&e.to_string()));
            json_error(json, &e.to_string());
            Err(Exit::Invalid)
        }
    }
}

/// With `--json`, an error is one JSON object on stdout too: `{"ok": false, "error": message}`.
pub fn json_error(json: bool, message: &str) {
    if json {
        let out = serde_json::json!({ "ok": false, "error": message }).to_string();
        println!("{}", rip_model::terminal::safe_json(&out));
    }
}

/// When `behaviour` failed, prints the likely cause from the linear analysis (one paragraph,
/// wrapped), and where to look further.
pub fn explain_failure(model: &rip_model::ir::Model, file: &Path, behaviour: &rip_model::Verdict) {
    if !behaviour.is_fail() {
        return;
    }
    let Ok(analysis) = rip_model::analyze::analyze(model) else { return };
    if let Some(why) = rip_model::analyze::explain::why_behaviour_fails(&analysis) {
        println!("\nwhy the behaviour fails:");
        let mut line = String::from(" ");
        for word in why.split(' ') {
            if line.len() + word.len() > 98 {
                println!("{line}");
                line = String::from(" ");
            }
            line.push(' ');
            line.push_str(word);
        }
        println!("{line}");
        println!("  (`rip analyze {}` shows the figures and which way each gain should move)", file.display());
    }
}

/// Why a code or chip was not run: the model does not fit its target (the codegen error's first
/// line).
pub fn does_not_fit(e: &impl std::fmt::Display) -> String {
    format!("target does not fit: {}", e.to_string().lines().next().unwrap_or_default())
}

/// Colour diagnostics when stderr is a terminal and `NO_COLOR` is unset.
pub fn color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Colour the verdict summary when stdout is a terminal and `NO_COLOR` is unset.
pub fn color_stdout() -> bool {
    std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}
