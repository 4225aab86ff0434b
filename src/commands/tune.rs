//! `rip tune MODEL --pid [--seeds S] [--scenario NAME] [--max-evals N] [--dry-run] [--json]`:
//! tunes the model's PID gains ([`rip_model::design::pid_tune`]) and writes them back into the
//! model file, its comments and layout kept.

use crate::cli::TuneArgs;
use crate::exit::Exit;
use crate::progress::Progress;
use rip_model::design::pid_tune::{self, Options, Outcome, Score};
use rip_model::explore::grid::parse_seeds;
use rip_model::ir::Model;
use rip_model::load::{Loaded, read_model};
use rip_model::syntax::edit::{Document, Step};
use rip_model::{display, terminal};
use serde_json::{Value, json};
use std::path::Path;

/// Runs the command.
pub fn run(args: &TuneArgs) -> Exit {
    let (checked, model) = match super::load_model(&args.model, &args.overrides, args.json) {
        Ok(l) => l,
        Err(code) => return code,
    };
    match tune(args, &checked.source, &model) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {}", terminal::safe(&message));
            super::json_error(args.json, &message);
            Exit::Invalid
        }
    }
}

fn tune(args: &TuneArgs, source: &rip_model::SourceFile, model: &Model) -> Result<Exit, String> {
    let seeds = parse_seeds(&args.seeds)?;
    let opts = Options { seeds, scenario: args.scenario.clone(), max_evaluations: args.max_evals };
    let progress = Progress::new(args.quiet || args.json);
    let runs = opts.seeds.len();
    let outcome = pid_tune::tune(source, model, &opts, &|n, s: &Score| {
        progress.stage(format!("evaluation {n}/{}: {}/{} runs pass, cost {:.4}", opts.max_evaluations, s.passed, s.runs, s.cost));
    })?;
    drop(progress);
    // Written into the file as it is on disk: the --set overrides were for the tuning only.
    let original = match read_model(&args.model).map_err(|e| e.to_string())? {
        Loaded::Text(s) => s,
        Loaded::Refused(_) => return Err(format!("{} changed while it was being tuned", args.model.display())),
    };
    let mut doc = Document::parse(&original.text).map_err(|e| e.to_string())?;
    for (g, v) in outcome.gains.iter().zip(&outcome.values) {
        let path: Vec<Step> = ["blocks", &g.block, g.param].iter().map(|s| Step::Key((*s).to_owned())).collect();
        doc.set(&path, rip_model::syntax::edit::parse_value(&v.to_string())).map_err(|e| e.to_string())?;
    }
    let text = doc.text();
    // The file as it will be written must check, and give the tuned model.
    let recheck = rip_model::check_source(rip_model::SourceFile::new(original.name.clone(), text.clone()));
    if recheck.model.is_none() {
        return Err("the tuned gains do not check in the model file (a bug: please report it)".into());
    }
    let snippet = snippet(&original.text, &text, &original.name);
    let pass = outcome.after.all_pass();
    let write = pass && !args.dry_run;
    if write {
        write_in_place(&args.model, &text)?;
    }
    let before_r = moving_radius(model);
    let after_r = moving_radius(&pid_tune::with_gains(model, &outcome.gains, &outcome.values));
    if args.json {
        let gains: Vec<Value> = outcome
            .gains
            .iter()
            .zip(&outcome.values)
            .map(|(g, v)| json!({ "block": g.block, "param": g.param, "before": g.start, "after": v }))
            .collect();
        let out = json!({
            "ok": true, "file": args.model.display().to_string(), "written": write, "passed": pass,
            "evaluations": outcome.evaluations, "seeds": opts.seeds, "gains": gains,
            "before": score_json(&outcome.before, before_r), "after": score_json(&outcome.after, after_r),
            "snippet": snippet,
        });
        println!("{}", terminal::safe_json(&out.to_string()));
    } else {
        table(&outcome, runs, before_r, after_r);
        if write {
            println!("\nwrote the tuned gains into {}", args.model.display());
        } else if pass {
            println!("\n{snippet}");
        } else {
            println!(
                "\nno gains found that pass every requirement on every seed in {} evaluations; {} left as it was.\n\
                 The best found are above (--dry-run shows them as TOML); the failing runs say which requirement\n\
                 holds them back. More evaluations (--max-evals) or a controller structure with more\n\
                 measurements (an encoder on the arm, examples/encoder-cascade.toml) may be needed.",
                outcome.evaluations,
                args.model.display()
            );
        }
    }
    Ok(if pass { Exit::Ok } else { Exit::Failed })
}

/// The largest |z| the gains can move, from the linear analysis, if there is a linear loop.
fn moving_radius(model: &Model) -> Option<f64> {
    rip_model::analyze::analyze(model).ok()?.closed_loop.map(|c| c.moving_radius)
}

fn score_json(s: &Score, radius: Option<f64>) -> Value {
    let scenarios: Vec<Value> = s
        .worst
        .iter()
        .map(|(name, up, tilt)| json!({ "name": name, "min_upright_time_s": up, "max_tilt_rad": tilt }))
        .collect();
    json!({ "cost": s.cost, "runs": s.runs, "passed": s.passed, "failed": s.failed, "scenarios": scenarios, "moving_radius": radius })
}

fn table(o: &Outcome, seeds: usize, before_r: Option<f64>, after_r: Option<f64>) {
    println!(
        "tuned {} gain(s) over {} scenario(s) × {seeds} seed(s) in {} evaluations\n",
        o.gains.len(),
        o.before.worst.len(),
        o.evaluations
    );
    println!("{:<28} {:>22} {:>22}", "", "before", "after");
    for (g, v) in o.gains.iter().zip(&o.values) {
        println!("{:<28} {:>22} {:>22}", format!("{}.{}", terminal::safe(&g.block), g.param), display::sig(g.start), display::sig(*v));
    }
    let radius = |r: Option<f64>| r.map_or("no linear loop".into(), |r| format!("{r:.4}{}", if r < 1.0 { "" } else { " (unstable)" }));
    println!("{:<28} {:>22} {:>22}", "largest moving |z|", radius(before_r), radius(after_r));
    for (i, (name, ..)) in o.before.worst.iter().enumerate() {
        let cell = |s: &Score| {
            let (_, up, tilt) = &s.worst[i];
            format!("upright ≥ {}, |tilt| ≤ {}", display::time(*up), display::deg(*tilt))
        };
        println!("{:<28} {:>22} {:>22}", format!("{name} (worst seed)"), cell(&o.before), cell(&o.after));
    }
    let verdict = |s: &Score| {
        let word = if s.all_pass() { "pass" } else if s.failed > 0 { "FAIL" } else { "not checked" };
        format!("{word} {}/{}", s.passed, s.runs)
    };
    println!("{:<28} {:>22} {:>22}", "behaviour (runs)", verdict(&o.before), verdict(&o.after));
}

/// The lines that change, as TOML to paste, each under a comment with its line and old text.
fn snippet(old: &str, new: &str, name: &str) -> String {
    let mut out = format!("# tuned by `rip tune --pid`: replace these lines of {name}\n");
    for (i, (a, b)) in old.lines().zip(new.lines()).enumerate() {
        if a != b {
            out.push_str(&format!("# line {}, was: {}\n{b}\n", i + 1, a.trim()));
        }
    }
    out
}

/// Replaces `path`'s contents with `text` in one rename, keeping its permissions; a link is
/// followed to the file it names, and that file is replaced.
fn write_in_place(path: &Path, text: &str) -> Result<(), String> {
    let real = std::fs::canonicalize(path).map_err(|e| format!("cannot resolve {}: {e}", path.display()))?;
    let perms = std::fs::metadata(&real).map_err(|e| format!("cannot read {}: {e}", real.display()))?.permissions();
    let dir = real.parent().unwrap_or(Path::new("."));
    let name = real.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let dest = rip_codegen::emit::write_file(dir, &name, text.as_bytes()).map_err(|e| format!("cannot write {}: {e}", real.display()))?;
    std::fs::set_permissions(&dest, perms).map_err(|e| format!("cannot set the mode of {}: {e}", dest.display()))
}
