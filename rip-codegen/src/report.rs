//! `report.html`: one self-contained page (inline SVG and CSS, no network resources) with the
//! model summary, a block diagram drawn from the graph, closed-loop plots of MIL and SIL, the
//! back-to-back table, the safety properties and the generated files. Template:
//! `templates/report/report.html`.

use crate::pil::PilRow;
use crate::sil::verify::Report;
use askama::Template;
use rip_model::ir::Model;
use rip_model::verdict::{Status, Verdict};
use std::fmt::Write;

/// One scenario's closed-loop tilt traces, (t s, tilt rad): MIL and SIL-C.
#[derive(Debug, Clone)]
pub struct ScenarioPlot {
    /// Scenario name.
    pub name: String,
    /// MIL trace.
    pub mil: Vec<(f64, f64)>,
    /// SIL trace.
    pub sil: Vec<(f64, f64)>,
}

/// One of the three verdicts, as the banner shows it.
struct VerdictView {
    name: &'static str,
    /// `pass`, `fail` or `not-checked` (the CSS class).
    class: &'static str,
    word: &'static str,
    reason: String,
    not_checked: Vec<String>,
}

fn verdict_view(name: &'static str, v: &Verdict) -> VerdictView {
    VerdictView {
        name,
        class: match v.status {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::NotChecked => "not-checked",
        },
        word: v.status.word(),
        reason: v.reason.clone().unwrap_or_default(),
        not_checked: v.not_checked.clone(),
    }
}

struct PlotView {
    name: String,
    svg: String,
    rows: Vec<RowView>,
}

struct RowView {
    code: String,
    values: Vec<String>,
    behaviour: VerdictView,
}

struct PairView {
    a: String,
    b: String,
    output: String,
    max_abs: String,
    max_rel: String,
    tolerance: String,
    rule: String,
    first: String,
    steps: usize,
    pass: bool,
}

struct SafetyView {
    code: String,
    name: String,
    checked: usize,
    violations: usize,
    first: String,
    pass: bool,
}

#[derive(Template)]
#[template(path = "report/report.html")]
struct Page {
    name: String,
    description: String,
    /// All three verdicts passed: the only green banner.
    all_pass: bool,
    /// Some checked verdict failed: a red banner.
    failed: bool,
    verdicts: Vec<VerdictView>,
    file: String,
    period: String,
    blocks: usize,
    scenarios: usize,
    version: &'static str,
    diagram: String,
    plots: Vec<PlotView>,
    metric_names: Vec<&'static str>,
    method: String,
    pairs: Vec<PairView>,
    safety: Vec<SafetyView>,
    skipped: Vec<String>,
    files: Vec<(String, usize)>,
    pil: Vec<PilRow>,
}

const METRICS: [&str; 4] = ["upright_time_s", "max_tilt_rad", "rms_tilt_rad", "duty_integral_s"];

/// Renders the page. `files` are (relative link, bytes) of the generated files.
pub fn render(model: &Model, file: &str, verify: &Report, plots: &[ScenarioPlot], files: &[(String, usize)]) -> String {
    let plots = plots
        .iter()
        .map(|p| PlotView {
            name: p.name.clone(),
            svg: overlay(&p.mil, &p.sil),
            rows: verify
                .closed_loop
                .iter()
                .filter(|c| c.scenario == p.name)
                .map(|c| RowView {
                    code: c.code.clone(),
                    values: METRICS
                        .iter()
                        .map(|m| c.metrics.get(*m).and_then(|v| v.as_f64()).map_or("-".into(), |v| format!("{v:.4}")))
                        .collect(),
                    behaviour: verdict_view("behaviour", &c.behaviour),
                })
                .collect(),
        })
        .collect();
    let page = Page {
        name: model.name.clone(),
        description: model.description.clone().unwrap_or_default(),
        all_pass: verify.verdicts.all_pass(),
        failed: verify.verdicts.failed(),
        verdicts: verify.verdicts.named().iter().map(|(n, v)| verdict_view(n, v)).collect(),
        file: file.to_string(),
        period: format!("{} ms", model.period * 1e3),
        blocks: model.blocks.len(),
        scenarios: model.scenarios.len(),
        version: env!("CARGO_PKG_VERSION"),
        diagram: diagram(model),
        plots,
        metric_names: METRICS.to_vec(),
        method: verify.method.clone(),
        pairs: verify
            .pairs
            .iter()
            .map(|p| PairView {
                a: p.a.clone(),
                b: p.b.clone(),
                output: p.output.clone(),
                max_abs: format!("{:.4}", p.max_abs),
                max_rel: format!("{:.2e}", p.max_rel),
                tolerance: format!("{:.4}", p.tolerance),
                rule: p.tolerance_rule.clone(),
                first: match (&p.first_violation_run, p.first_violation_step) {
                    (Some(r), Some(k)) => format!("{r} @ {k}"),
                    _ => "-".into(),
                },
                steps: p.steps,
                pass: p.pass,
            })
            .collect(),
        safety: verify
            .safety
            .iter()
            .map(|p| SafetyView {
                code: p.code.clone(),
                name: p.name.to_string(),
                checked: p.checked,
                violations: p.violations,
                first: p.first.clone().unwrap_or_else(|| "-".into()),
                pass: p.pass,
            })
            .collect(),
        skipped: verify.skipped.iter().map(|(k, w)| format!("{k}: {w}")).collect(),
        files: files.to_vec(),
        pil: verify.pil.clone(),
    };
    // askama escapes HTML; model text may still carry NUL, ESC, BEL or bidi overrides, which a
    // page has no use for (and which reach a terminal when the page is `cat`): drop them.
    rip_model::terminal::strip(&page.render().expect("the report template renders")).into_owned()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The block diagram: blocks in layers by their longest path from a source, wires as lines.
pub fn diagram(model: &Model) -> String {
    let n = model.blocks.len();
    let srcs: Vec<Vec<usize>> = model.blocks.iter().map(|b| b.kind.sources()).collect();
    let mut layer = vec![0usize; n];
    for _ in 0..n {
        let mut changed = false;
        for b in 0..n {
            for &s in &srcs[b] {
                if s != b && layer[s] + 1 > layer[b] && layer[s] < n {
                    layer[b] = layer[s] + 1;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut row = vec![0usize; n];
    let mut count = vec![0usize; n + 1];
    for b in 0..n {
        row[b] = count[layer[b]];
        count[layer[b]] += 1;
    }
    let (bw, bh, gx, gy) = (130.0, 44.0, 60.0, 20.0);
    let pos = |b: usize| (10.0 + layer[b] as f64 * (bw + gx), 10.0 + row[b] as f64 * (bh + gy));
    let width = 20.0 + (layer.iter().max().copied().unwrap_or(0) + 1) as f64 * (bw + gx);
    let height = 20.0 + count.iter().max().copied().unwrap_or(1) as f64 * (bh + gy);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" font-family=\"sans-serif\" font-size=\"12\"><defs><marker id=\"arr\" markerWidth=\"8\" markerHeight=\"8\" refX=\"8\" refY=\"4\" orient=\"auto\"><path d=\"M0,0 L8,4 L0,8 z\" fill=\"#555\"/></marker></defs>"
    );
    for (b, sources) in srcs.iter().enumerate() {
        for &src in sources {
            let ((x0, y0), (x1, y1)) = (pos(src), pos(b));
            let _ = write!(
                s,
                "<line x1=\"{:.0}\" y1=\"{:.0}\" x2=\"{:.0}\" y2=\"{:.0}\" stroke=\"#555\" marker-end=\"url(#arr)\"/>",
                x0 + bw,
                y0 + bh / 2.0,
                x1,
                y1 + bh / 2.0
            );
        }
    }
    for (b, blk) in model.blocks.iter().enumerate() {
        let (x, y) = pos(b);
        let _ = write!(
            s,
            "<rect x=\"{x:.0}\" y=\"{y:.0}\" width=\"{bw}\" height=\"{bh}\" rx=\"5\" fill=\"#eef4ff\" stroke=\"#336\"/><text x=\"{:.0}\" y=\"{:.0}\" text-anchor=\"middle\" font-weight=\"bold\">{}</text><text x=\"{:.0}\" y=\"{:.0}\" text-anchor=\"middle\" fill=\"#555\">{}</text>",
            x + bw / 2.0,
            y + 18.0,
            esc(&blk.id),
            x + bw / 2.0,
            y + 34.0,
            blk.kind.name()
        );
    }
    s + "</svg>"
}

/// Two traces (t, rad) overlaid, degrees.
pub fn overlay(a: &[(f64, f64)], b: &[(f64, f64)]) -> String {
    let (w, h, m) = (900.0, 260.0, 45.0);
    let all = a.iter().chain(b);
    let t1 = all.clone().map(|p| p.0).fold(1e-9, f64::max);
    let ymax = all.map(|p| p.1.to_degrees().abs()).filter(|v| v.is_finite()).fold(1.0, f64::max);
    let x = |t: f64| m + (w - 2.0 * m) * t / t1;
    let y = |v: f64| h / 2.0 - (h / 2.0 - 15.0) * (v.to_degrees().clamp(-ymax, ymax) / ymax);
    let line = |pts: &[(f64, f64)], color: &str, dash: &str| {
        let step = (pts.len() / 1500).max(1);
        let d: String = pts.iter().step_by(step).map(|&(t, v)| format!("{:.1},{:.1} ", x(t), y(v))).collect();
        format!("<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\" {dash} points=\"{d}\"/>")
    };
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\"><rect width=\"{w}\" height=\"{h}\" fill=\"#fff\" stroke=\"#ccc\"/><line x1=\"{m}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#999\"/><text x=\"4\" y=\"14\">+{ymax:.1}°</text><text x=\"4\" y=\"{:.0}\">−{ymax:.1}°</text><text x=\"{:.0}\" y=\"{:.0}\">{t1:.1} s</text>{}{}<text x=\"{:.0}\" y=\"14\" fill=\"#1f77b4\">MIL</text><text x=\"{:.0}\" y=\"30\" fill=\"#ff7f0e\">SIL-C</text></svg>",
        h / 2.0,
        w - m,
        h / 2.0,
        h - 4.0,
        w - m - 20.0,
        h - 4.0,
        line(a, "#1f77b4", ""),
        line(b, "#ff7f0e", "stroke-dasharray=\"4 3\""),
        w - 90.0,
        w - 90.0
    )
}
