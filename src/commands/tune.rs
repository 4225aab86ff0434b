//! `rip tune MODEL (--pid | --lqr Q R | --place POLES) [--continuous] [--seeds S] [--scenario NAME]
//! [--max-evals N] [--dry-run] [--out DIR] [--force] [--json]`: new gains for the model's blocks
//! ([`rip_model::design`]), compared before and after (poles, margins, the simulated scenarios ×
//! seeds), written back into the model file with its comments and layout kept; the comparison is
//! also a page, `DIR/tune.html`, with `DIR/tune.json` (even with `--dry-run`).

use crate::cli::TuneArgs;
use crate::exit::Exit;
use crate::progress::Progress;
use num_complex::Complex;
use rip_codegen::emit::{self, GeneratedFile};
use rip_codegen::tune_report;
use rip_model::design::pid_tune::{self, Options, Score, round4};
use rip_model::explore::grid::parse_seeds;
use rip_model::ir::Model;
use rip_model::load::{Loaded, read_model};
use rip_model::syntax::edit::{Document, Step, parse_value};
use rip_model::{SourceFile, display, terminal};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// One parameter the method changes, in the model file's units.
struct Change {
    block: String,
    param: String,
    before: Vec<f64>,
    after: Vec<f64>,
}

impl Change {
    /// The value as the file writes it: a number, or an array for `gains`.
    fn toml(&self) -> String {
        let v: Vec<String> = self.after.iter().map(ToString::to_string).collect();
        if self.param == "gains" { format!("[{}]", v.join(", ")) } else { v.join("") }
    }
}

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

fn tune(args: &TuneArgs, source: &SourceFile, model: &Model) -> Result<Exit, String> {
    let seeds = parse_seeds(&args.seeds)?;
    let scenarios = pid_tune::scenarios(model, args.scenario.as_deref())?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name).join("tune"));
    // Refused before any work, and without writing: a bad --out leaves everything as it was.
    rip_codegen::emit::check_destination(&out, args.force).map_err(|e| e.to_string())?;
    let (method, inputs, changes, notes, evaluations) = if args.pid {
        let opts = Options { seeds: seeds.clone(), scenario: args.scenario.clone(), max_evaluations: args.max_evals };
        let progress = Progress::new(args.quiet || args.json);
        let outcome = pid_tune::tune(source, model, &opts, &|n, s: &Score| {
            progress.stage(format!(
                "evaluation {n}/{}: {}/{} runs pass, cost {:.4}",
                opts.max_evaluations, s.passed, s.runs, s.cost
            ));
        })?;
        let changes = outcome
            .gains
            .iter()
            .zip(&outcome.values)
            .map(|(g, v)| Change {
                block: g.block.clone(),
                param: g.param.into(),
                before: vec![g.start],
                after: vec![*v],
            })
            .collect();
        let method = "pid (Nelder–Mead on the nonlinear simulation)".to_owned();
        (method, json!({ "max_evals": args.max_evals }), changes, Vec::new(), Some(outcome.evaluations))
    } else {
        let (tuned, inputs) = if let Some(lqr) = &args.lqr {
            let q = floats(&lqr[0], "--lqr Q")?;
            let r = floats(&lqr[1], "--lqr R")?;
            let [r] = r.as_slice() else { return Err(format!("--lqr R: one weight, not {}", r.len())) };
            let tuned = rip_model::design::lqr_for_model(model, &q, *r, !args.continuous)?;
            (tuned, json!({ "q": q, "r": r, "discrete": !args.continuous }))
        } else {
            let poles = poles(args.place.as_deref().unwrap_or_default())?;
            let tuned = rip_model::design::place_for_model(model, &poles, !args.continuous)?;
            let list: Vec<[f64; 2]> = poles.iter().map(|z| [z.re, z.im]).collect();
            (tuned, json!({ "poles": list, "discrete": !args.continuous }))
        };
        let mut changes = Vec::new();
        for s in &tuned.settings {
            let after = rip_model::design::mapping::in_file_units(source, model, s)?.into_iter().map(round4).collect();
            let prev = rip_model::design::Setting { values: s.previous.clone(), ..s.clone() };
            let before = rip_model::design::mapping::in_file_units(source, model, &prev)?;
            changes.push(Change { block: s.block.clone(), param: s.param.clone(), before, after });
        }
        (tuned.method.clone(), inputs, changes, tuned.notes.clone(), None)
    };
    // Written into the file as it is on disk: the --set overrides were for the tuning only.
    let original = match read_model(&args.model).map_err(|e| e.to_string())? {
        Loaded::Text(s) => s,
        Loaded::Refused(_) => return Err(format!("{} changed while it was being tuned", args.model.display())),
    };
    let mut doc = Document::parse(&original.text).map_err(|e| e.to_string())?;
    let mut tuned_source = Document::parse(&source.text).map_err(|e| e.to_string())?;
    for c in &changes {
        let path: Vec<Step> = ["blocks", &c.block, &c.param].iter().map(|s| Step::Key((*s).to_owned())).collect();
        doc.set(&path, parse_value(&c.toml())).map_err(|e| e.to_string())?;
        tuned_source.set(&path, parse_value(&c.toml())).map_err(|e| e.to_string())?;
    }
    let text = doc.text();
    // The "after" model is the one the file will hold: checked from the edited text (with the
    // same --set overrides the "before" had), not patched in memory.
    let after_model = rip_model::check_source(SourceFile::new(source.name.clone(), tuned_source.text()))
        .model
        .ok_or("the new gains do not check in the model file (a bug: please report it)")?;
    // Both sides scored here, on the same scenarios and seeds, keeping the runs for the page.
    let (before, before_runs) = pid_tune::evaluate(model, &scenarios, &seeds);
    let (after, after_runs) = pid_tune::evaluate(&after_model, &scenarios, &seeds);
    let pass = after.all_pass();
    let write = !args.dry_run && (pass || !args.pid);
    let snippet = snippet(&original.text, &text, &original.name);
    let (la, lb) = (rip_model::analyze::analyze(model).ok(), rip_model::analyze::analyze(&after_model).ok());
    let names: Vec<&str> = scenarios.iter().map(|s| s.name.as_str()).collect();
    let json_changes: Vec<Value> = changes
        .iter()
        .map(|c| json!({ "block": c.block, "param": c.param, "before": c.before, "after": c.after }))
        .collect();
    let object = json!({
        "ok": true, "generator": "rip", "file": args.model.display().to_string(), "model": model.name,
        "method": method, "inputs": inputs, "written": write, "dry_run": args.dry_run, "passed": pass,
        "evaluations": evaluations, "seeds": seeds, "scenarios": names, "overrides": args.overrides.set,
        "gains": json_changes, "notes": notes,
        "before": side_json(&before, la.as_ref(), &before_runs, &scenarios),
        "after": side_json(&after, lb.as_ref(), &after_runs, &scenarios), "snippet": snippet,
    });
    let scenario = first(&before_runs).map(|r| r.scenario.clone()).or_else(|| {
        scenarios
            .first()
            .map(|s| rip_model::ir::Scenario { seed: seeds.first().copied().unwrap_or(s.seed), ..s.clone() })
    });
    let html = tune_report::render(
        &object,
        scenario.as_ref(),
        rip_model::analyze::gate_tilt_limit(model),
        tune_report::Side { analysis: la.as_ref(), trace: first(&before_runs).map(|r| &r.trace) },
        tune_report::Side { analysis: lb.as_ref(), trace: first(&after_runs).map(|r| &r.trace) },
    );
    let tree = [
        GeneratedFile {
            path: "tune.json".into(),
            contents: (serde_json::to_string_pretty(&object).expect("a JSON value serialises") + "\n").into_bytes(),
        },
        GeneratedFile { path: "tune.html".into(), contents: html.into_bytes() },
    ];
    // The page first, then the model: a page that cannot be written leaves the model alone.
    {
        let _lock = super::output::claim(&out, args.force)?;
        emit::write_tree_with(&out, &tree, args.force).map_err(|e| e.to_string())?;
    }
    if write {
        write_in_place(&args.model, &text)?;
    }
    if args.json {
        println!("{}", terminal::safe_json(&object.to_string()));
    } else {
        println!("method: {method}");
        if let Some(n) = evaluations {
            println!("{n} closed-loop evaluations, each {} scenario(s) × {} seed(s)", scenarios.len(), seeds.len());
        }
        for n in &notes {
            println!("note: {n}");
        }
        println!();
        table(&changes, &before, &after, la.as_ref(), lb.as_ref());
        if write {
            println!("\nwrote the new gains into {}", args.model.display());
        } else if args.dry_run {
            println!("\n{}", object["snippet"].as_str().unwrap_or_default());
        }
        if !pass {
            println!(
                "\nthe new gains do not pass every requirement on every seed{}. The failing scenarios above say which\n\
                 requirement holds them back; more evaluations (--max-evals), other weights, or a controller with more\n\
                 measurements (an encoder on the arm, examples/encoder-cascade.toml) may be needed.",
                if args.pid && !args.dry_run {
                    format!("; {} is left as it was", args.model.display())
                } else {
                    String::new()
                }
            );
        }
        println!("\nthe report: {} (and tune.json)", out.join("tune.html").display());
    }
    Ok(if pass { Exit::Ok } else { Exit::Failed })
}

/// The first run (first scenario, first seed), when it ran.
fn first(runs: &[pid_tune::Evaluated]) -> Option<&rip_model::sim::report::Run> {
    runs.first().and_then(|(_, _, r)| r.as_ref().ok())
}

/// One side's object: the score, the linear loop (poles, margins) and, per scenario, the median
/// and spread of every metric and the verdict counts over the seeds, with why runs did not pass.
fn side_json(
    s: &Score,
    a: Option<&rip_model::analyze::Analysis>,
    runs: &[pid_tune::Evaluated],
    scenarios: &[rip_model::ir::Scenario],
) -> Value {
    let mut v = score_json(s, a);
    v["closed_loop"] = a.and_then(|a| a.closed_loop.as_ref()).map_or(Value::Null, |c| {
        let poles: Vec<[f64; 2]> = c.poles.iter().map(|z| [z.re, z.im]).collect();
        json!({ "verdict": c.verdict.name(), "spectral_radius": c.spectral_radius, "moving_radius": c.moving_radius, "poles": poles })
    });
    v["closed_loop_missing"] = json!(a.map_or(Some("not analysed"), |a| a.closed_loop_missing.as_deref()));
    v["margins"] = match a.and_then(|a| Some((a.loop_transfer.as_ref()?, a.margins.as_ref()?))) {
        Some((l, m)) => {
            let mut j = m.to_json(l);
            if let Some(o) = j.as_object_mut() {
                o.remove("loop");
            }
            j
        }
        None => Value::Null,
    };
    let records: Vec<Value> = runs
        .iter()
        .enumerate()
        .map(|(i, (sc, seed, r))| {
            let scenario = rip_model::ir::Scenario { seed: *seed, ..scenarios[*sc].clone() };
            rip_model::explore::sweep::record(i, 0, &[], &scenario, r.as_ref())
        })
        .collect();
    let names: Vec<&str> = scenarios.iter().map(|s| s.name.as_str()).collect();
    let rows = rip_model::explore::table::rows(&json!({ "scenarios": names }), &records);
    v["rows"] = rows
        .iter()
        .map(|row| {
            let mut j = row.to_json();
            // Why runs did not pass: each distinct reason once, in seed order, at most three.
            let mut why: Vec<String> = Vec::new();
            for (_, seed, r) in runs.iter().filter(|(sc, ..)| names.get(*sc) == Some(&row.scenario.as_str())) {
                let reason = match r {
                    Ok(run) => Some(run.behaviour()).filter(|b| !b.is_pass()).and_then(|b| b.reason),
                    Err(e) => Some(format!("seed {seed}: {e}")),
                };
                if let Some(reason) = reason.filter(|r| !why.contains(r) && why.len() < 3) {
                    why.push(reason);
                }
            }
            j["why"] = json!(why);
            j
        })
        .collect();
    v
}

fn floats(text: &str, what: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what}: `{}` is not a number", s.trim()))
        })
        .collect()
}

/// `0.9,0.8+0.1i,0.8-0.1i`: real numbers or `a±bi`.
fn poles(text: &str) -> Result<Vec<Complex<f64>>, String> {
    if text.trim().is_empty() {
        return Err("--place: no poles given".into());
    }
    text.split(',')
        .map(|p| {
            let p = p.trim();
            let bad = || format!("--place: `{p}` is not a pole (write 0.9 or 0.8+0.1i)");
            let Some(body) = p.strip_suffix('i') else {
                return p.parse::<f64>().map(|re| Complex::new(re, 0.0)).map_err(|_| bad());
            };
            // The sign that splits real and imaginary parts: the last + or − not at the start or after an `e`.
            let at = body
                .char_indices()
                .rev()
                .find(|&(i, c)| (c == '+' || c == '-') && i > 0 && !body[..i].ends_with(['e', 'E']))
                .map(|(i, _)| i)
                .ok_or_else(bad)?;
            let re = body[..at].parse::<f64>().map_err(|_| bad())?;
            let im = match &body[at..] {
                "+" => 1.0,
                "-" => -1.0,
                s => s.parse::<f64>().map_err(|_| bad())?,
            };
            Ok(Complex::new(re, im))
        })
        .collect()
}

fn score_json(s: &Score, a: Option<&rip_model::analyze::Analysis>) -> Value {
    let scenarios: Vec<Value> = s
        .worst
        .iter()
        .map(|(name, up, tilt)| json!({ "name": name, "min_upright_time_s": up, "max_tilt_rad": tilt }))
        .collect();
    let radius = a.and_then(|a| a.closed_loop.as_ref()).map(|c| c.moving_radius);
    let margins = a.and_then(|a| a.margins.as_ref());
    json!({
        "cost": s.cost, "runs": s.runs, "passed": s.passed, "failed": s.failed, "scenarios": scenarios, "moving_radius": radius,
        "phase_margin_deg": margins.and_then(|m| m.phase_margin()).map(|m| m.value),
        "gain_margin": margins.and_then(|m| m.upper_gain_margin()).map(|m| m.value),
    })
}

fn table(
    changes: &[Change],
    before: &Score,
    after: &Score,
    la: Option<&rip_model::analyze::Analysis>,
    lb: Option<&rip_model::analyze::Analysis>,
) {
    let row = |name: &str, a: String, b: String| println!("{name:<30} {a:>32} {b:>32}");
    row("", "before".into(), "after".into());
    let list = |v: &[f64]| v.iter().map(|x| display::sig(*x)).collect::<Vec<_>>().join(", ");
    for c in changes {
        row(&format!("{}.{}", terminal::safe(&c.block), c.param), list(&c.before), list(&c.after));
    }
    let radius = |a: Option<&rip_model::analyze::Analysis>| match a.and_then(|a| a.closed_loop.as_ref()) {
        Some(c) => format!("{:.4}{}", c.moving_radius, if c.moving_radius < 1.0 { "" } else { " (unstable)" }),
        None => "no linear loop".into(),
    };
    row("largest moving |z|", radius(la), radius(lb));
    let margin = |a: Option<&rip_model::analyze::Analysis>,
                  pick: fn(&rip_model::analyze::margins::Margins) -> Option<String>| {
        match a.and_then(|a| a.margins.as_ref()) {
            Some(m) if m.stable() => pick(m).unwrap_or_else(|| "none (unbounded)".into()),
            Some(_) => "none: unstable".into(),
            None => "not computed".into(),
        }
    };
    let phase = |m: &rip_model::analyze::margins::Margins| {
        m.phase_margin().map(|p| format!("{:.1}° at {:.1} rad/s", p.value, p.omega))
    };
    let gain = |m: &rip_model::analyze::margins::Margins| {
        m.upper_gain_margin().map(|g| format!("×{:.2} at {:.1} rad/s", g.value, g.omega))
    };
    row("phase margin", margin(la, phase), margin(lb, phase));
    row("gain margin (upper)", margin(la, gain), margin(lb, gain));
    for (i, (name, ..)) in before.worst.iter().enumerate() {
        let cell = |s: &Score| {
            let (_, up, tilt) = &s.worst[i];
            format!("upright ≥ {}, |tilt| ≤ {}", display::time(*up), display::deg(*tilt))
        };
        row(&format!("{name} (worst seed)"), cell(before), cell(after));
    }
    let verdict = |s: &Score| {
        let word = if s.all_pass() {
            "pass"
        } else if s.failed > 0 {
            "FAIL"
        } else {
            "not checked"
        };
        format!("{word}: {}/{} runs", s.passed, s.runs)
    };
    row("behaviour", verdict(before), verdict(after));
}

/// The lines that change, as TOML to paste, each under a comment with its line and old text.
fn snippet(old: &str, new: &str, name: &str) -> String {
    let mut out = format!("# new gains by `rip tune`: replace these lines of {name}\n");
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
    let dest = rip_codegen::emit::write_file(dir, &name, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", real.display()))?;
    std::fs::set_permissions(&dest, perms).map_err(|e| format!("cannot set the mode of {}: {e}", dest.display()))
}
