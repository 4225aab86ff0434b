//! `report.html`: one self-contained page (inline SVG and CSS, no script, no network resources).
//! Template: `templates/report/report.html`.
//!
//! What it shows, top to bottom:
//! - the banner: the three verdicts (behaviour, equivalence, safety), green only when all three
//!   pass, red when a checked one failed, amber otherwise;
//! - the model, and its block diagram (laid out in layers, wrapped into bands of at most
//!   [`LAYERS_PER_BAND`] layers, drawn in a `viewBox` that scales to any width);
//! - per model scenario: the tilt, arm angle, command and duty over time with MIL, SIL-C and PIL
//!   overlaid where they ran, the scenario's requirements drawn on them, a plot per block logged
//!   with `log = true` (MIL: only the reference interpreter records internal signals), and a table
//!   of every requirement with its measured value and verdict per code (MIL, SIL-C, SIL-Rust,
//!   SIL-firmware, PIL per chip), then the other metrics;
//! - the analysis of `rip analyze` ([`rip_model::analyze::analyze`]): closed-loop poles on the
//!   unit circle, open-loop poles, warnings;
//! - back-to-back deviations, safety properties, PIL (cycles with their unit, share of the control
//!   period, code and stack sizes per chip), and the generated files.
//!
//! Plots come from [`rip_model::sim::svg`] (plotters' SVG backend), the same code as `rip sim`'s
//! `sim.svg`; long traces are thinned to two points per pixel column there.

use crate::pil::PilRow;
use crate::sil::verify::Report;
use askama::Template;
use rip_model::display;
use rip_model::ir::{BlockKind, Model, Scenario, SignalType};
use rip_model::sim::svg::{self, Signal, Style};
use rip_model::sim::{self, Trace};
use rip_model::spec::sections::METRICS;
use rip_model::units::Dim;
use rip_model::verdict::{Status, Verdict};
use std::fmt::Write;

/// One scenario's closed-loop runs for the plots: (code, trace), MIL first (`MIL`, `SIL-C`,
/// `PIL atmega328p`, …). MIL's trace also carries the blocks logged with `log = true`.
#[derive(Debug, Clone)]
pub struct ScenarioPlot {
    /// Scenario name.
    pub name: String,
    /// The traces, one per code.
    pub traces: Vec<(String, Trace)>,
}

/// Plot size in the SVG's own pixels; the page scales it to the column width.
pub(crate) const PLOT_W: u32 = 600;
pub(crate) const PLOT_H: u32 = 230;
/// Pole map size.
pub(crate) const POLES: u32 = 340;

/// The stroke of a code's trace: MIL wide and light underneath, SIL-C thinner, PIL thinnest on
/// top, so that agreement shows as a thin line inside a wider one.
fn style(code: &str) -> Style {
    match code {
        "MIL" => Style { color: (31, 119, 180), width: 4, opacity: 0.45 },
        "SIL-C" => Style { color: (230, 110, 0), width: 2, opacity: 0.9 },
        c if c.contains("cortex") => Style::solid((148, 60, 190), 1),
        c if c.starts_with("PIL") => Style::solid((20, 150, 40), 1),
        _ => Style::solid((90, 90, 90), 1),
    }
}

fn css(s: &Style) -> String {
    format!("rgba({},{},{},{})", s.color.0, s.color.1, s.color.2, s.opacity)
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

fn class(s: Status) -> &'static str {
    match s {
        Status::Pass => "pass",
        Status::Fail => "fail",
        Status::NotChecked => "not-checked",
    }
}

fn verdict_view(name: &'static str, v: &Verdict) -> VerdictView {
    VerdictView {
        name,
        class: class(v.status),
        word: v.status.word(),
        reason: v.reason.clone().unwrap_or_default(),
        not_checked: v.not_checked.clone(),
    }
}

struct FigureView {
    signal: String,
    caption: String,
    svg: String,
}

struct LegendView {
    code: String,
    color: String,
    width: u32,
}

struct CellView {
    text: String,
    class: &'static str,
}

struct RowView {
    label: String,
    cells: Vec<CellView>,
}

struct ScenarioView {
    name: String,
    description: String,
    setup: String,
    legend: Vec<LegendView>,
    figures: Vec<FigureView>,
    notes: Vec<String>,
    codes: Vec<String>,
    requirements: Vec<RowView>,
    behaviour: Vec<CellView>,
    metrics: Vec<RowView>,
}

struct PoleView {
    z: String,
    abs: String,
    tau: String,
    class: &'static str,
}

struct WarningView {
    code: String,
    block: String,
    message: String,
}

struct AnalysisView {
    /// Why there is no analysis (no plant), else empty.
    missing: String,
    open_loop: String,
    closed_missing: String,
    verdict: String,
    verdict_class: &'static str,
    radius: String,
    svg: String,
    /// Bode plot of the loop broken at the actuator, empty without a linear loop.
    bode: String,
    /// Nyquist plot of the same loop, empty without one.
    nyquist: String,
    /// How the Nyquist locus goes round −1, in words, for its caption.
    nyquist_count: String,
    /// The margins in words, or why none are given.
    margins: String,
    poles: Vec<PoleView>,
    warnings: Vec<WarningView>,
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

struct PilView {
    chip: String,
    scenario: String,
    steps: usize,
    unit: &'static str,
    cycles: [u64; 3],
    clock: String,
    share_median: String,
    share_max: String,
    /// Width of the share bar, % of its track (the max share, at least 1 px wide in effect).
    bar: String,
    text: u64,
    data: u64,
    bss: u64,
    stack: u64,
    behaviour: CellView,
    equivalence: CellView,
}

struct BlockNote {
    id: String,
    line: usize,
}

/// A live parameter: a `tunable` or calibrated constant.
struct ParamView {
    name: String,
    line: usize,
    unit: String,
    default: String,
    min: String,
    max: String,
    /// Calibrated (from which block, how many readings) or tunable only.
    how: String,
}

/// One scenario with and without the calibration.
struct CalibrationView {
    scenario: String,
    code: String,
    calibrated: CellView,
    fixed: CellView,
}

/// A bridge's driver in the model table.
struct DriverView {
    id: String,
    text: String,
}

/// What the report says of each bridge's driver: the ratings `rip check` held it to, or that
/// they were not checked.
fn drivers(model: &Model) -> Vec<DriverView> {
    model
        .blocks
        .iter()
        .filter_map(|b| match &b.kind {
            rip_model::ir::BlockKind::HBridge { params, .. } => Some(DriverView {
                id: b.id.clone(),
                text: if params.driver_named {
                    let l = &params.driver_limits;
                    let mut held = Vec::new();
                    if let Some(f) = l.max_pwm_frequency {
                        held.push(format!("PWM {} ≤ {}", display::hz(params.pwm_frequency), display::hz(f)));
                    }
                    if let Some(p) = l.min_pulse {
                        held.push(format!("shortest pulse ≥ {}", display::time(p)));
                    }
                    if let Some(c) = l.current_limit {
                        held.push(format!("current ≤ {} A", display::sig(c)));
                    }
                    if held.is_empty() {
                        format!("{}, no rating given, so none checked", params.driver)
                    } else {
                        format!("{}, ratings checked: {}", params.driver, held.join(", "))
                    }
                } else {
                    "not checked: the model names no driver (warning driver-unknown)".to_string()
                },
            }),
            _ => None,
        })
        .collect()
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
    /// When behaviour failed: the likely cause, from the linear analysis (one paragraph).
    why: String,
    file: String,
    period: String,
    rate: String,
    blocks: usize,
    scenario_count: usize,
    version: &'static str,
    diagram: String,
    logged: Vec<BlockNote>,
    /// Each bridge's driver, and whether its ratings were checked.
    drivers: Vec<DriverView>,
    scenarios: Vec<ScenarioView>,
    analysis: AnalysisView,
    method: String,
    pairs: Vec<PairView>,
    safety: Vec<SafetyView>,
    skipped: Vec<String>,
    files: Vec<(String, usize)>,
    /// The chips the model is not built for, in one line (none for a portable model).
    not_built_for: Option<String>,
    pil: Vec<PilView>,
    pil_errors: Vec<String>,
    params: Vec<ParamView>,
    calibration: Vec<CalibrationView>,
    /// `rip build --variants N`: the behaviour over the plant variants (None without).
    variants: Option<VariantsView>,
}

/// The plant variants of `--variants N`: the pass rate, what matters most, the worst variants
/// and the pass/fail scatter.
struct VariantsView {
    summary: String,
    class: &'static str,
    count: usize,
    seed: u64,
    sensitivity: String,
    worst: Vec<WorstVariantView>,
    scatter: String,
}

/// One of the worst variants.
struct WorstVariantView {
    index: usize,
    word: &'static str,
    class: &'static str,
    max_tilt: String,
    values: String,
    failed: String,
}

/// Rows of the worst-variants table.
const WORST_VARIANTS: usize = 5;

fn variants_view(r: &rip_model::explore::variants::Robust) -> VariantsView {
    use rip_model::verdict::Status;
    let class = |s: Status| match s {
        Status::Pass => "pass",
        Status::Fail => "fail",
        Status::NotChecked => "not-checked",
    };
    let names = r.variants.tolerances.names();
    let sensitivity =
        r.sensitivity().iter().take(4).map(|(j, c)| format!("{} ({c:+.2})", names[*j])).collect::<Vec<_>>().join(", ");
    let worst = r
        .worst(WORST_VARIANTS)
        .into_iter()
        .map(|w| WorstVariantView {
            index: w.index,
            word: w.behaviour.word(),
            class: class(w.behaviour),
            max_tilt: display::deg(w.max_tilt),
            values: r
                .variants
                .describe(&r.variants.variants[w.index])
                .into_iter()
                .map(|(k, x)| format!("{k} = {}", display::sig(x)))
                .collect::<Vec<_>>()
                .join(", "),
            failed: w.failed.join("; "),
        })
        .collect();
    let scatter = r.scatter_svg().map_or(String::new(), |s| {
        responsive(&s, "class=\"plot\" data-plot=\"variants\" role=\"img\" aria-label=\"pass/fail of the variants\"")
    });
    VariantsView {
        summary: r.rate.summary(),
        class: class(r.rate.verdict.status),
        count: r.variants.variants.len(),
        seed: r.variants.seed,
        sensitivity,
        worst,
        scatter,
    }
}

/// Renders the page. `plots` are the closed-loop traces per scenario; `files` are (relative
/// link, bytes) of the generated files.
pub fn render(model: &Model, file: &str, verify: &Report, plots: &[ScenarioPlot], files: &[(String, usize)]) -> String {
    render_with_variants(model, file, verify, plots, files, None)
}

/// [`render`], with the behaviour over the plant variants of `rip build --variants N` (its own
/// section: pass rate, what matters most, the worst variants, the pass/fail scatter).
pub fn render_with_variants(
    model: &Model,
    file: &str,
    verify: &Report,
    plots: &[ScenarioPlot],
    files: &[(String, usize)],
    robust: Option<&rip_model::explore::variants::Robust>,
) -> String {
    let scenarios = model
        .scenarios
        .iter()
        .map(|sc| scenario_view(model, sc, verify, plots.iter().find(|p| p.name == sc.name)))
        .collect();
    let page = Page {
        name: model.name.clone(),
        description: model.description.clone().unwrap_or_default(),
        all_pass: verify.verdicts.all_pass(),
        failed: verify.verdicts.failed(),
        verdicts: verify.verdicts.named().iter().map(|(n, v)| verdict_view(n, v)).collect(),
        why: if verify.verdicts.behaviour.is_fail() {
            rip_model::analyze::analyze(model)
                .ok()
                .and_then(|a| rip_model::analyze::explain::why_behaviour_fails(&a))
                .unwrap_or_default()
        } else {
            String::new()
        },
        file: file.to_string(),
        period: display::time(model.period),
        rate: display::hz(1.0 / model.period),
        blocks: model.blocks.len(),
        scenario_count: model.scenarios.len(),
        version: env!("CARGO_PKG_VERSION"),
        diagram: diagram(model),
        logged: model
            .logged()
            .iter()
            .map(|&b| BlockNote { id: model.blocks[b].id.clone(), line: model.blocks[b].line })
            .collect(),
        drivers: drivers(model),
        scenarios,
        analysis: analysis_view(model),
        method: verify.method.clone(),
        pairs: verify
            .pairs
            .iter()
            .map(|p| PairView {
                a: p.a.clone(),
                b: p.b.clone(),
                output: p.output.clone(),
                max_abs: display::sig(p.max_abs),
                max_rel: display::sig(p.max_rel),
                tolerance: if p.tolerance_min < p.tolerance {
                    format!("{} … {}", display::sig(p.tolerance_min), display::sig(p.tolerance))
                } else {
                    display::sig(p.tolerance)
                },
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
        not_built_for: rip_model::target::not_built_for(model),
        pil: verify.pil.iter().map(pil_view).collect(),
        pil_errors: verify.pil_errors.iter().map(|(k, e)| format!("{k}: {e}")).collect(),
        // The parameter block as the portable core has it (the same on every target).
        params: crate::lower::lower(model, &crate::target::Portable)
            .map(|prog| crate::trace::ParamTrace::of(&prog))
            .unwrap_or_default()
            .into_iter()
            .map(|p| ParamView {
                how: match (&p.calibrate, p.samples, &p.param) {
                    (Some(src), Some(n), _) => format!("calibrated at power-up: the mean of {n} readings of {src}"),
                    (_, _, Some(g)) => format!("live gain: {g} of {}", p.block.as_deref().unwrap_or_default()),
                    _ => "tunable (not calibrated)".to_string(),
                },
                name: p.name,
                line: p.line,
                unit: p.unit,
                default: display::sig(p.default),
                min: display::sig(p.min),
                max: display::sig(p.max),
            })
            .collect(),
        calibration: verify
            .calibration
            .iter()
            .map(|c| CalibrationView {
                scenario: c.scenario.clone(),
                code: c.code.clone(),
                calibrated: verdict_cell(&c.calibrated),
                fixed: verdict_cell(&c.fixed),
            })
            .collect(),
        variants: robust.map(variants_view),
    };
    // askama escapes HTML; model text may still carry NUL, ESC, BEL or bidi overrides, which a
    // page has no use for (and which reach a terminal when the page is `cat`): drop them.
    rip_model::terminal::strip(&page.render().expect("the report template renders")).into_owned()
}

/// An SVG document from plotters, made to scale with the page: its fixed `width`/`height` go
/// (the `viewBox` stays), and it gets `attrs` (class, data-…).
pub(crate) fn responsive(svg: &str, attrs: &str) -> String {
    let Some(end) = svg.find('>') else { return svg.to_string() };
    let head = &svg[..end];
    let mut kept = String::new();
    for part in head.trim_start_matches("<svg").split(' ').filter(|p| !p.is_empty()) {
        if !(part.starts_with("width=") || part.starts_with("height=")) {
            kept.push(' ');
            kept.push_str(part);
        }
    }
    format!("<svg{kept} {attrs}>{}", &svg[end + 1..])
}

fn figure(signal: &str, caption: String, chart: &svg::Chart, scenario: &str) -> FigureView {
    let svg = svg::chart(chart, PLOT_W, PLOT_H).unwrap_or_else(|e| format!("<p>{}</p>", esc(&e)));
    let attrs = format!(
        "class=\"plot\" data-scenario=\"{}\" data-signal=\"{}\" role=\"img\" aria-label=\"{}\"",
        esc(scenario),
        esc(signal),
        esc(&caption)
    );
    FigureView { signal: signal.to_string(), caption, svg: responsive(&svg, &attrs) }
}

/// A metric's value for people, in its unit: angles in degrees, times in s/ms; `null` is `never`.
pub(crate) fn metric_text(metric: &str, v: &serde_json::Value) -> String {
    let dim = METRICS.iter().find(|(m, _, _)| *m == metric).map(|(_, d, _)| *d);
    match v.as_f64().map(tidy) {
        None => "never".into(),
        Some(x) if dim == Some(Dim::ANGLE) => display::deg(x),
        Some(x) => display::time(x),
    }
}

pub(crate) fn bounds_text(metric: &str, min: &serde_json::Value, max: &serde_json::Value) -> String {
    let mut b = Vec::new();
    if !min.is_null() {
        b.push(format!("≥ {}", metric_text(metric, min)));
    }
    if !max.is_null() {
        b.push(format!("≤ {}", metric_text(metric, max)));
    }
    b.join(" and ")
}

/// The other metrics, (label, JSON key, how to show it).
pub(crate) const METRIC_ROWS: [(&str, &str); 9] = [
    ("upright time", "upright_time_s"),
    ("fall time (90°)", "fall_time_s"),
    ("max |tilt|", "max_tilt_rad"),
    ("rms tilt", "rms_tilt_rad"),
    ("arm drift", "arm_drift_rad"),
    ("settling time (±2°)", "settling_time_s"),
    ("∫ duty dt", "duty_integral_s"),
    ("time at full duty", "saturation_time_s"),
    ("effort ∫ Va² dt", "effort_v2s"),
];

/// `v`, with the round-off dust of an interpolation or a cancellation (|v| < 1e-9) shown as 0.
pub(crate) fn tidy(v: f64) -> f64 {
    if v.abs() < 1e-9 { 0.0 } else { v }
}

pub(crate) fn metric_cell(key: &str, m: &serde_json::Value) -> String {
    let v = &m[key];
    match (key, v.as_f64().map(tidy)) {
        (_, None) if key == "settling_time_s" => "not settled".into(),
        (_, None) => "never".into(),
        (k, Some(x)) if k.ends_with("_rad") => display::deg(x),
        ("effort_v2s", Some(x)) => format!("{} V²·s", display::sig(x)),
        (_, Some(x)) => display::time(x),
    }
}

fn scenario_view(model: &Model, sc: &Scenario, verify: &Report, plot: Option<&ScenarioPlot>) -> ScenarioView {
    // The codes that ran this scenario, in order: MIL and the SILs, then PIL per chip.
    struct Code<'a> {
        name: String,
        metrics: &'a serde_json::Value,
        requirements: &'a [serde_json::Value],
        behaviour: &'a Verdict,
    }
    let mut codes: Vec<Code<'_>> = verify
        .closed_loop
        .iter()
        .filter(|c| c.scenario == sc.name && c.model_scenario)
        .map(|c| Code {
            name: c.code.clone(),
            metrics: &c.metrics,
            requirements: &c.requirements,
            behaviour: &c.behaviour,
        })
        .collect();
    codes.extend(verify.pil.iter().filter(|r| r.scenario == sc.name).map(|r| Code {
        name: format!("PIL {}", r.chip),
        metrics: &r.metrics,
        requirements: &r.requirements,
        behaviour: &r.behaviour,
    }));
    let requirements = sc
        .requirements
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let min = r.min.map_or(serde_json::Value::Null, serde_json::Value::from);
            let max = r.max.map_or(serde_json::Value::Null, serde_json::Value::from);
            RowView {
                label: format!("{} {} (line {})", r.metric, bounds_text(&r.metric, &min, &max), r.line),
                cells: codes
                    .iter()
                    .map(|c| match c.requirements.get(i).filter(|q| q["metric"] == r.metric.as_str()) {
                        Some(q) => {
                            let passed = q["passed"] == true;
                            CellView {
                                text: format!(
                                    "{} {}",
                                    metric_text(&r.metric, &q["value"]),
                                    if passed { "pass" } else { "FAIL" }
                                ),
                                class: if passed { "pass" } else { "fail" },
                            }
                        }
                        None => CellView { text: "not checked".into(), class: "not-checked" },
                    })
                    .collect(),
            }
        })
        .collect();
    let behaviour = codes
        .iter()
        .map(|c| CellView { text: c.behaviour.status.word().to_string(), class: class(c.behaviour.status) })
        .collect();
    let metrics = METRIC_ROWS
        .iter()
        .map(|(label, key)| RowView {
            label: label.to_string(),
            cells: codes.iter().map(|c| CellView { text: metric_cell(key, c.metrics), class: "" }).collect(),
        })
        .collect();

    let mut figures = Vec::new();
    let mut notes = Vec::new();
    let mut legend = Vec::new();
    if let Some(p) = plot {
        let traces: Vec<(&str, Style, &Trace)> = p.traces.iter().map(|(c, t)| (c.as_str(), style(c), t)).collect();
        legend = traces
            .iter()
            .map(|(c, s, _)| LegendView { code: c.to_string(), color: css(s), width: s.width.max(2) })
            .collect();
        let gate = rip_model::analyze::gate_tilt_limit(model);
        let names: Vec<&str> = traces.iter().map(|t| t.0).collect();
        for signal in Signal::ALL {
            let chart = svg::signal_chart(signal, sc, gate, &traces);
            let shown: Vec<&str> = chart.series.iter().map(|s| s.label.as_str()).collect();
            let caption = format!("{} — {}", signal.axis(), shown.join(", "));
            if signal == Signal::Command && shown.len() < names.len() {
                notes.push(format!(
                    "command: {} only; the generated code does not report its internal command (duty and pins are compared instead)",
                    shown.join(", ")
                ));
            }
            figures.push(figure(signal.name(), caption, &chart, &sc.name));
        }
        let logged = sim::logged(model);
        if let Some((_, mil)) = p.traces.iter().find(|(c, _)| c == "MIL") {
            for (i, l) in logged.iter().enumerate() {
                let values = mil.rows.iter().filter_map(|r| r.probe.logged.get(i).map(|v| (r.t, *v))).collect();
                let series = svg::Series { label: "MIL".into(), style: style("MIL"), points: values };
                let chart = svg::logged_chart(&l.id, l.dim, mil.final_time, vec![series]);
                let caption = format!("{} — MIL (logged with log = true)", chart.y_label);
                figures.push(figure(&format!("log_{}", l.id), caption, &chart, &sc.name));
            }
            if !logged.is_empty() {
                notes.push(
                    "logged blocks (log = true) are recorded by the reference interpreter, so their plots show MIL only"
                        .into(),
                );
            }
        }
    } else {
        notes.push("not simulated: no traces for this scenario".into());
    }
    let mut setup = vec![
        format!("{} from {} tilt", display::time(sc.duration), display::deg(sc.initial_tilt)),
        if sc.noise { format!("sensor noise on (seed {})", sc.seed) } else { "no sensor noise".into() },
    ];
    if !sc.disturbances.is_empty() {
        setup.push(format!("{} disturbance(s)", sc.disturbances.len()));
    }
    if !sc.faults.is_empty() {
        setup.push(format!("{} fault(s)", sc.faults.len()));
    }
    if sc.delay {
        setup.push("one-period computation delay".into());
    }
    ScenarioView {
        name: sc.name.clone(),
        description: sc.description.clone().unwrap_or_default(),
        setup: setup.join(", "),
        legend,
        figures,
        notes,
        codes: codes.iter().map(|c| c.name.clone()).collect(),
        requirements,
        behaviour,
        metrics,
    }
}

fn analysis_view(model: &Model) -> AnalysisView {
    let mut v = AnalysisView {
        missing: String::new(),
        open_loop: String::new(),
        closed_missing: String::new(),
        verdict: String::new(),
        verdict_class: "not-checked",
        radius: String::new(),
        svg: String::new(),
        bode: String::new(),
        nyquist: String::new(),
        nyquist_count: String::new(),
        margins: String::new(),
        poles: Vec::new(),
        warnings: Vec::new(),
    };
    let a = match rip_model::analyze::analyze(model) {
        Ok(a) => a,
        Err(e) => {
            v.missing = e;
            return v;
        }
    };
    let fmt = |re: f64, im: f64| {
        let (re, im) = (tidy(re), tidy(im));
        if im == 0.0 {
            display::sig(re)
        } else {
            format!("{} {} {}i", display::sig(re), if im < 0.0 { "−" } else { "+" }, display::sig(im.abs()))
        }
    };
    v.open_loop = a.open_loop_poles.iter().map(|z| fmt(z.re, z.im)).collect::<Vec<_>>().join(", ");
    match &a.closed_loop {
        Some(c) => {
            v.verdict = c.verdict.name().to_string();
            v.verdict_class = match c.verdict {
                rip_model::analyze::Verdict::Stable => "pass",
                rip_model::analyze::Verdict::Marginal => "not-checked",
                rip_model::analyze::Verdict::Unstable => "fail",
            };
            v.radius = display::sig(c.spectral_radius);
            let pts: Vec<(f64, f64)> = c.poles.iter().map(|z| (z.re, z.im)).collect();
            v.svg = match svg::pole_map(&pts, POLES) {
                Ok(s) => responsive(&s, "class=\"poles\" role=\"img\" aria-label=\"closed-loop poles in the z plane\""),
                Err(e) => format!("<p>{}</p>", esc(&e)),
            };
            v.poles = c
                .poles
                .iter()
                .map(|z| {
                    let r = z.norm();
                    let marginal = (r - 1.0).abs() < rip_model::analyze::MARGINAL;
                    // Time constant of the mode, −T / ln|z|: none on or outside the circle, none
                    // for a pole at the origin (gone after one step).
                    let tau = if r > 1e-6 && r < 1.0 && !marginal {
                        display::time(-model.period / r.ln())
                    } else {
                        "—".into()
                    };
                    PoleView {
                        z: fmt(z.re, z.im),
                        abs: display::sig(tidy(r)),
                        tau,
                        class: if marginal {
                            "not-checked"
                        } else if r > 1.0 {
                            "fail"
                        } else {
                            ""
                        },
                    }
                })
                .collect();
        }
        None => v.closed_missing = a.closed_loop_missing.clone().unwrap_or_else(|| "not analysed".into()),
    }
    if let (Some(l), Some(m)) = (&a.loop_transfer, &a.margins) {
        v.bode = bode(l);
        v.nyquist = nyquist(l, m);
        let count = m.lines(l.period).swap_remove(0);
        v.nyquist_count = format!("By the Nyquist count: {}.", count.trim_start_matches("Nyquist: "));
        v.margins = margins_text(m);
    }
    v.warnings = a
        .warnings
        .iter()
        .map(|w| WarningView {
            code: w.code.to_string(),
            block: w.block.clone().unwrap_or_default(),
            message: w.message.clone(),
        })
        .collect();
    v
}

/// The Bode plot of `l`: magnitude in dB and phase in degrees (unwrapped) against log10 ω.
fn bode(l: &rip_model::analyze::margins::LoopTransfer) -> String {
    bode_of(
        &[("L", svg::Style::solid((31, 119, 180), 2), l)],
        "class=\"plot\" data-plot=\"bode\" role=\"img\" aria-label=\"Bode plot of the loop broken at the actuator\"",
    )
}

/// The Bode plot of several loops overlaid, one series each (label, stroke, loop), as an
/// inline SVG with `attrs`.
pub(crate) fn bode_of(loops: &[(&str, Style, &rip_model::analyze::margins::LoopTransfer)], attrs: &str) -> String {
    match bode_svg(loops) {
        Ok(s) => responsive(&s, attrs),
        Err(e) => format!("<p>{}</p>", esc(&e)),
    }
}

/// The phase of a frequency response `(ω, |L|, arg L)` (rad), degrees against log10 ω: unwrapped (no jump of
/// more than half a turn between points) and around the −180° line, the whole curve moved by
/// whole turns so that at the first gain crossover, where the phase margin is read, it lies in
/// [−360°, 0°] (its distance from −180° the margin); without a crossover, at the lowest frequency.
fn unwrapped_phase(fr: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    let (mut phase, mut last) = (Vec::with_capacity(fr.len()), None::<f64>);
    for &(w, _, arg) in fr {
        let mut p = arg.to_degrees();
        if let Some(q) = last {
            p -= 360.0 * ((p - q) / 360.0).round();
        }
        last = Some(p);
        phase.push((w.log10(), p));
    }
    let crossing = fr.windows(2).position(|p| (p[0].1 - 1.0) * (p[1].1 - 1.0) <= 0.0);
    if let Some(&(_, at)) = phase.get(crossing.unwrap_or(0)) {
        let turns = ((at + 180.0) / 360.0).round();
        phase.iter_mut().for_each(|p| p.1 -= 360.0 * turns);
    }
    phase
}

/// The Bode plot of `loops` as a standalone SVG document.
fn bode_svg(loops: &[(&str, Style, &rip_model::analyze::margins::LoopTransfer)]) -> Result<String, String> {
    let (mut mags, mut phases) = (Vec::new(), Vec::new());
    for (label, style, l) in loops {
        let fr = rip_model::analyze::margins::loop_frequency_response(l, 400);
        let phase = unwrapped_phase(&fr.iter().map(|(w, z)| (*w, z.norm(), z.arg())).collect::<Vec<_>>());
        let mag: Vec<(f64, f64)> = fr.iter().map(|(w, z)| (w.log10(), 20.0 * z.norm().max(1e-300).log10())).collect();
        mags.push(svg::Series { label: (*label).to_string(), style: *style, points: mag });
        phases.push(svg::Series { label: (*label).to_string(), style: *style, points: phase });
    }
    let ends = mags.iter().filter_map(|s| Some((s.points.first()?.0, s.points.last()?.0)));
    let x = ends.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (lo, hi)| (a.min(lo), b.max(hi)));
    let chart = |y_label: &str, series: Vec<svg::Series>, level: f64, label: &str, limit: (f64, f64)| svg::Chart {
        x_label: "ω (rad/s)".into(),
        x_log10: true,
        y_label: y_label.into(),
        x,
        y_limit: Some(limit),
        series,
        levels: vec![svg::Level { y: level, label: label.into(), color: (200, 0, 0) }],
        legend: loops.len() > 1,
        ..svg::Chart::default()
    };
    let charts = [
        chart("|L| (dB)", mags, 0.0, "0 dB", (-120.0, 120.0)),
        chart("phase of L (deg)", phases, -180.0, "−180°", (-720.0, 360.0)),
    ];
    svg::stack(&charts, PLOT_W, PLOT_H / 2 + 40)
}

/// Side of the Nyquist plot, px.
const NYQUIST: u32 = 420;

/// Phase crossovers with a gain factor beyond this (|L| below 1/100) are not marked.
const NYQUIST_FACTOR: f64 = 100.0;

/// The Nyquist plot of `l` ([`svg::nyquist`]), with the crossovers of `m` marked when the loop is
/// stable (when it is not, margins would mislead: the plot then shows why, the locus and −1):
/// each gain crossover with its phase margin, each phase crossover with its gain factor, but
/// those beyond ×[`NYQUIST_FACTOR`], which sit on the origin. The frequencies are in the margins'
/// sentence beside the plot.
fn nyquist(l: &rip_model::analyze::margins::LoopTransfer, m: &rip_model::analyze::margins::Margins) -> String {
    nyquist_with(
        l,
        m,
        "class=\"plot\" data-plot=\"nyquist\" role=\"img\" aria-label=\"Nyquist plot of the loop broken at the actuator\"",
    )
}

/// [`nyquist`], as an inline SVG with `attrs`.
pub(crate) fn nyquist_with(
    l: &rip_model::analyze::margins::LoopTransfer,
    m: &rip_model::analyze::margins::Margins,
    attrs: &str,
) -> String {
    match nyquist_svg(l, m) {
        Ok(s) => responsive(&s, attrs),
        Err(e) => format!("<p>{}</p>", esc(&e)),
    }
}

/// The Nyquist plot of [`nyquist`] as a standalone SVG document.
fn nyquist_svg(
    l: &rip_model::analyze::margins::LoopTransfer,
    m: &rip_model::analyze::margins::Margins,
) -> Result<String, String> {
    use rip_model::analyze::margins::nyquist_locus;
    let locus = nyquist_locus(l, m, 800);
    let at = |w: f64| locus.iter().find(|p| p.0 == w).map(|p| (p.1.re, p.1.im)).expect("crossovers are on the locus");
    let mut marks = Vec::new();
    if m.stable() {
        for c in &m.gain_crossovers {
            let label = format!("PM {:.1}°", c.margin);
            marks.push(svg::NyquistMark { at: at(c.omega), label, color: (0, 130, 60) });
        }
        for c in m.phase_crossovers.iter().filter(|c| c.margin <= NYQUIST_FACTOR) {
            let label = format!("×{}", display::sig(c.margin));
            marks.push(svg::NyquistMark { at: at(c.omega), label, color: (200, 110, 0) });
        }
    }
    let plot = svg::NyquistPlot { locus: locus.iter().map(|p| (p.1.re, p.1.im)).collect(), marks };
    svg::nyquist(&plot, NYQUIST)
}

/// The plots of the report's linear analysis as standalone SVG files, for `rip analyze --plots
/// DIR`: `bode.svg` and `nyquist.svg` of the loop broken at the actuator and `poles.svg` of the
/// closed loop in the z plane, each only when the analysis has it; and, for every one left out,
/// why.
///
/// # Errors
/// A plot that cannot be drawn.
pub fn analysis_plots(
    a: &rip_model::analyze::Analysis,
) -> Result<(Vec<crate::emit::GeneratedFile>, Vec<String>), String> {
    let (mut files, mut missing) = (Vec::new(), Vec::new());
    let file = |name: &str, svg: String| crate::emit::GeneratedFile { path: name.into(), contents: svg.into_bytes() };
    match (&a.loop_transfer, &a.margins) {
        (Some(l), Some(m)) => {
            files.push(file("bode.svg", bode_svg(&[("L", svg::Style::solid((31, 119, 180), 2), l)])?));
            files.push(file("nyquist.svg", nyquist_svg(l, m)?));
        }
        _ => missing.push(format!(
            "bode.svg, nyquist.svg: no loop broken at the actuator ({})",
            a.closed_loop_missing.as_deref().unwrap_or("the loop is not linearised")
        )),
    }
    match &a.closed_loop {
        Some(c) => {
            let pts: Vec<(f64, f64)> = c.poles.iter().map(|z| (z.re, z.im)).collect();
            files.push(file("poles.svg", svg::pole_map(&pts, POLES)?));
        }
        None => missing.push(format!(
            "poles.svg: no closed loop ({})",
            a.closed_loop_missing.as_deref().unwrap_or("not analysed")
        )),
    }
    Ok((files, missing))
}

/// The margins in one sentence, or why the classic margins are not given.
fn margins_text(m: &rip_model::analyze::margins::Margins) -> String {
    if !m.stable() {
        return format!(
            "No margins: by the Nyquist count the loop has {} closed-loop pole(s) outside the unit circle ({} open-loop), \
             so gain and phase margins would not describe a stable loop.",
            m.closed_loop_unstable, m.open_loop_unstable
        );
    }
    let mut parts = Vec::new();
    if let Some(p) = m.phase_margin() {
        parts.push(format!("phase margin {:.1}° at {:.1} rad/s", p.value, p.omega));
    }
    match (m.lower_gain_margin(), m.upper_gain_margin()) {
        (Some(lo), Some(hi)) => parts.push(format!("stable for loop gains ×{:.3} to ×{:.3}", lo.value, hi.value)),
        (None, Some(hi)) => parts.push(format!("gain margin ×{:.3} at {:.1} rad/s", hi.value, hi.omega)),
        (Some(lo), None) => parts.push(format!("stable for loop gains above ×{:.3}", lo.value)),
        (None, None) => parts.push("no gain limit".into()),
    }
    if let Some(d) = m.delay_margin() {
        parts.push(format!("delay margin {}", display::time(d.value)));
    }
    format!("Loop broken at the actuator: {}.", parts.join("; "))
}

/// A verdict in a table cell: its word, and the reason unless it passed.
fn verdict_cell(v: &Verdict) -> CellView {
    CellView {
        text: match &v.reason {
            Some(why) if v.status != Status::Pass => format!("{}: {why}", v.status.word()),
            _ => v.status.word().to_string(),
        },
        class: class(v.status),
    }
}

fn pil_view(r: &PilRow) -> PilView {
    let cell = verdict_cell;
    PilView {
        chip: match r.lang {
            crate::pil::Lang::C => r.chip.clone(),
            crate::pil::Lang::Rust => format!("{} (Rust)", r.chip),
        },
        scenario: r.scenario.clone(),
        steps: r.steps,
        unit: r.cycles_unit,
        cycles: r.cycles,
        clock: display::hz(r.clock_hz as f64),
        share_median: display::percent(r.period_share[0]),
        share_max: display::percent(r.period_share[1]),
        bar: format!("{:.1}", (r.period_share[1] * 100.0).clamp(0.5, 100.0)),
        text: r.core[0],
        data: r.core[1],
        bss: r.core[2],
        stack: r.stack,
        behaviour: cell(&r.behaviour),
        equivalence: cell(&r.equivalence),
    }
}

pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Layers per band of the block diagram: a longer chain wraps into the next band, so the drawing
/// stays readable in a narrow window.
pub const LAYERS_PER_BAND: usize = 5;

/// The block diagram: blocks in layers by their longest path from a source, layers wrapped into
/// bands of at most [`LAYERS_PER_BAND`], wires as curves (dashed for logic signals such as a
/// gate's enable, `−` at a subtracted `sum` input). Logged blocks carry a `log` tag; hovering a
/// block shows its description. The SVG has a `viewBox` and scales to its container.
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
    let layers = layer.iter().max().map_or(1, |m| m + 1);
    let bands = layers.div_ceil(LAYERS_PER_BAND);
    let per_band = layers.div_ceil(bands);
    let band_of = |b: usize| layer[b] / per_band;
    let mut row = vec![0usize; n];
    let mut count = vec![0usize; layers];
    for b in 0..n {
        row[b] = count[layer[b]];
        count[layer[b]] += 1;
    }
    // The wires, each one of: to the next layer of the same band (a curve); over a layer or more
    // of the same band (along a lane above the band); to another band or backwards (along a lane
    // in the channel under the source's band).
    #[derive(Clone, Copy, PartialEq)]
    enum Route {
        Next,
        Over(usize),
        Under(usize),
    }
    let (mut over, mut under) = (vec![0usize; bands], vec![0usize; bands]);
    let mut wires = Vec::new();
    for (b, sources) in srcs.iter().enumerate() {
        for (port, &src) in sources.iter().enumerate() {
            let k = band_of(src);
            let route = if k == band_of(b) && layer[b] == layer[src] + 1 {
                Route::Next
            } else if k == band_of(b) && layer[b] > layer[src] {
                over[k] += 1;
                Route::Over(over[k] - 1)
            } else {
                under[k] += 1;
                Route::Under(under[k] - 1)
            };
            wires.push((src, b, port, sources.len(), route));
        }
    }
    let (bw, bh, gx, gy, pad, lane) = (124.0, 46.0, 44.0, 14.0, 10.0, 5.0);
    let band_rows: Vec<usize> =
        (0..bands).map(|k| (0..layers).filter(|l| l / per_band == k).map(|l| count[l]).max().unwrap_or(1)).collect();
    let lanes = |c: usize| if c == 0 { 0.0 } else { 6.0 + lane * c.min(6) as f64 };
    let mut band_top = Vec::with_capacity(bands);
    let mut y = pad;
    for k in 0..bands {
        y += lanes(over[k]);
        band_top.push(y);
        y += band_rows[k] as f64 * (bh + gy) - gy + lanes(under[k]).max(if k + 1 < bands { 18.0 } else { 0.0 }) + 8.0;
    }
    let height = y - 8.0 + pad;
    let left = pad + 14.0;
    let pos =
        |b: usize| (left + (layer[b] % per_band) as f64 * (bw + gx), band_top[band_of(b)] + row[b] as f64 * (bh + gy));
    let width = left + per_band as f64 * (bw + gx) - gx + 14.0 + pad;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"diagram\" viewBox=\"0 0 {width:.0} {height:.0}\" \
         style=\"max-width:{width:.0}px\" font-family=\"sans-serif\" font-size=\"14\" role=\"img\" \
         aria-label=\"block diagram of {}\"><defs><marker id=\"arr\" markerWidth=\"8\" markerHeight=\"8\" refX=\"8\" \
         refY=\"4\" orient=\"auto\"><path d=\"M0,0 L8,4 L0,8 z\" fill=\"#555\"/></marker></defs>",
        esc(&model.name)
    );
    for &(src, b, port, ports, route) in &wires {
        let ((x0, y0), (x1, y1)) = (pos(src), pos(b));
        let (x0, y0) = (x0 + bw, y0 + bh / 2.0);
        // Spread the inputs of one block over its left edge.
        let y1 = y1 + bh * (port as f64 + 1.0) / (ports as f64 + 1.0);
        let (xa, xb) = (x0 + gx / 3.0, x1 - gx / 3.0);
        let d = match route {
            Route::Next => {
                let mid = (x0 + x1) / 2.0;
                format!("M{x0:.0},{y0:.0} C{mid:.0},{y0:.0} {mid:.0},{y1:.0} {x1:.0},{y1:.0}")
            }
            Route::Over(i) => {
                let ly = band_top[band_of(src)] - 6.0 - lane * (i % 6) as f64;
                let xb = xb - 3.0 * (i % 3) as f64;
                format!(
                    "M{x0:.0},{y0:.0} L{xa:.0},{y0:.0} L{xa:.0},{ly:.0} L{xb:.0},{ly:.0} L{xb:.0},{y1:.0} L{x1:.0},{y1:.0}"
                )
            }
            Route::Under(i) => {
                let k = band_of(src);
                let ly = band_top[k] + band_rows[k] as f64 * (bh + gy) - gy + 8.0 + lane * (i % 6) as f64;
                let xb = xb - 3.0 * (i % 3) as f64;
                format!(
                    "M{x0:.0},{y0:.0} L{xa:.0},{y0:.0} L{xa:.0},{ly:.0} L{xb:.0},{ly:.0} L{xb:.0},{y1:.0} L{x1:.0},{y1:.0}"
                )
            }
        };
        let logic = model.blocks[src].output == SignalType::Logic;
        let _ = write!(
            s,
            "<path d=\"{d}\" fill=\"none\" stroke=\"#555\" stroke-width=\"1.3\"{} marker-end=\"url(#arr)\"/>",
            if logic { " stroke-dasharray=\"5 3\"" } else { "" }
        );
        let negated = match &model.blocks[b].kind {
            BlockKind::Sum { terms } => terms.get(port).is_some_and(|t| t.negate && t.source == src),
            _ => false,
        };
        if negated {
            let _ = write!(
                s,
                "<text x=\"{:.0}\" y=\"{:.0}\" font-size=\"16\" font-weight=\"bold\" fill=\"#b00\">−</text>",
                x1 - 13.0,
                y1 + 14.0
            );
        }
    }
    for (b, blk) in model.blocks.iter().enumerate() {
        let (x, y) = pos(b);
        let title = match &blk.description {
            Some(d) => format!("{} (line {}): {}", blk.id, blk.line, d),
            None => format!("{} (line {})", blk.id, blk.line),
        };
        let (fill, stroke) = if blk.live { ("#eef4ff", "#336") } else { ("#f4f4f4", "#999") };
        let _ = write!(
            s,
            "<g><title>{}</title><rect x=\"{x:.0}\" y=\"{y:.0}\" width=\"{bw}\" height=\"{bh}\" rx=\"5\" fill=\"{fill}\" \
             stroke=\"{stroke}\"/><text x=\"{:.0}\" y=\"{:.0}\" text-anchor=\"middle\" font-weight=\"bold\">{}</text>\
             <text x=\"{:.0}\" y=\"{:.0}\" text-anchor=\"middle\" fill=\"#555\" font-size=\"12\">{}</text>",
            esc(&title),
            x + bw / 2.0,
            y + 19.0,
            // A long id gets a smaller font, so it stays inside its box.
            if blk.id.chars().count() > 13 {
                format!(
                    "<tspan font-size=\"{:.1}\">{}</tspan>",
                    14.0 * 13.0 / blk.id.chars().count() as f64,
                    esc(&blk.id)
                )
            } else {
                esc(&blk.id)
            },
            x + bw / 2.0,
            y + 36.0,
            blk.kind.name()
        );
        if blk.log {
            let _ = write!(
                s,
                "<rect x=\"{:.0}\" y=\"{:.0}\" width=\"26\" height=\"14\" rx=\"3\" fill=\"#1f77b4\"/><text x=\"{:.0}\" \
                 y=\"{:.0}\" text-anchor=\"middle\" font-size=\"10\" fill=\"#fff\">log</text>",
                x + bw - 28.0,
                y - 7.0,
                x + bw - 15.0,
                y + 3.5
            );
        }
        s.push_str("</g>");
    }
    s + "</svg>"
}

#[cfg(test)]
mod why_tests {
    #[test]
    fn the_template_shows_why_behaviour_failed() {
        let t = include_str!("../../templates/report/report.html");
        assert!(t.contains("{% if !why.is_empty() %}<p class=\"why\" id=\"why\">"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rip_model::source::SourceFile;

    /// The Bode phase sits about −180° where the margin is read, whatever turn `arg` starts on:
    /// an integrator and a delay, 10 / (jω)·e^{−jω} (|L| = 1 at ω = 10), its phase given a turn
    /// up (+270° − ω), is brought to within [−360°, 0°] at the crossover, continuous, and equal
    /// there to the true −90° − ω up to whole turns.
    #[test]
    fn the_bode_phase_is_unwrapped_about_minus_180_at_the_crossover() {
        // (ω, |L|, arg L): |L| = 10/ω, arg = +270° − ω (arg as atan2 gives it, in (−π, π]).
        let fr: Vec<(f64, f64, f64)> = (0..400)
            .map(|i| {
                let w = 10f64.powf(-1.0 + 3.0 * f64::from(i) / 399.0);
                let arg = 1.5 * std::f64::consts::PI - w;
                (w, 10.0 / w, arg.sin().atan2(arg.cos()))
            })
            .collect();
        let phase = unwrapped_phase(&fr);
        let at = fr.windows(2).position(|p| (p[0].1 - 1.0) * (p[1].1 - 1.0) <= 0.0).unwrap();
        assert!((-360.0..=0.0).contains(&phase[at].1), "{}", phase[at].1);
        // Continuous: no jump over half a turn anywhere.
        assert!(phase.windows(2).all(|p| (p[1].1 - p[0].1).abs() < 180.0));
        // The true phase there: −90° − ω·(180/π) at ω ≈ 10, brought within a turn of −180°.
        let want = -90.0 - fr[at].0.to_degrees();
        let turns = ((want - phase[at].1) / 360.0).round();
        assert!((want - 360.0 * turns - phase[at].1).abs() < 1e-9);
    }

    fn model(text: &str) -> Model {
        let c = rip_model::check_source(SourceFile::new("t.toml", text));
        c.model.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
    }

    fn paper(extra: &str) -> Model {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip.toml");
        let text = std::fs::read_to_string(path).unwrap();
        // Keep the blocks and the plant; replace the scenarios with `extra`.
        let cut = text.find("[[scenario]]").expect("the paper model has scenarios");
        model(&format!("{}{extra}", &text[..cut]))
    }

    /// A report of MIL alone (no C compiler needed): the verdicts from MIL's rows; equivalence and
    /// safety are not checked.
    fn mil_report(m: &Model) -> (Report, Vec<ScenarioPlot>) {
        let mut report = Report::unchecked(m, "MIL only in this test");
        let mut plots = Vec::new();
        for sc in &m.scenarios {
            let mut c = rip_model::sim::ModelController::new(m).unwrap();
            let run = rip_model::sim::report::run(m, sc, &mut c, false).unwrap();
            report.closed_loop.push(crate::sil::verify::ClosedLoop {
                scenario: sc.name.clone(),
                code: "MIL".into(),
                model_scenario: true,
                metrics: run.metrics.to_json(),
                requirements: run.requirements.iter().map(|r| r.to_json()).collect(),
                behaviour: run.behaviour(),
            });
            plots.push(ScenarioPlot { name: sc.name.clone(), traces: vec![("MIL".into(), run.trace)] });
        }
        report.recompute();
        (report, plots)
    }

    fn status_of<'a>(html: &'a str, verdict: &str) -> &'a str {
        let key = format!("data-verdict=\"{verdict}\" data-status=\"");
        let at = html.find(&key).unwrap_or_else(|| panic!("no {verdict} row")) + key.len();
        &html[at..at + html[at..].find('"').unwrap()]
    }

    #[test]
    fn failing_requirements_make_a_red_banner() {
        let m = paper(
            "[[scenario]]\nname = \"hold\"\nduration = \"20 s\"\ninitial_tilt = \"2 deg\"\n\n\
             [[scenario.require]]\nmetric = \"upright_time\"\nmin = \"20 s\"\n\n\
             [[scenario.require]]\nmetric = \"max_tilt\"\nmax = \"5 deg\"\n",
        );
        let (report, plots) = mil_report(&m);
        let html = render(&m, "t.toml", &report, &plots, &[]);
        assert_eq!(status_of(&html, "behaviour"), "fail");
        assert!(html.contains("class=\"banner fail\""), "red banner");
        assert!(!html.contains("class=\"banner pass\""));
        // The requirement table: each requirement with MIL's value and verdict.
        assert!(html.contains("class=\"requirements\" data-scenario=\"hold\""));
        assert!(html.contains("upright_time ≥ 20 s (line"), "requirement label");
        assert!(html.contains("FAIL</td>"), "the failing cell");
        // Plots: four signals, the requirement band and marker on the tilt.
        for s in ["tilt", "arm", "command", "duty"] {
            assert!(html.contains(&format!("data-signal=\"{s}\"")), "{s} plot");
        }
        assert!(html.contains("max_tilt ≤ 5°") && html.contains("upright_time ≥ 20 s"), "drawn requirements");
        assert!(html.contains("tilt from upright (°)") && html.contains("time (s)"), "axis labels");
        for bad in ["<script", "src=\"http", "href=\"http", "<link", "url(http"] {
            assert!(!html.contains(bad), "offline, no script: {bad}");
        }
    }

    #[test]
    fn a_model_without_requirements_is_amber_never_green() {
        let m = paper("[[scenario]]\nname = \"free\"\nduration = \"2 s\"\n");
        let (report, plots) = mil_report(&m);
        let html = render(&m, "t.toml", &report, &plots, &[]);
        assert_eq!(status_of(&html, "behaviour"), "not-checked");
        assert!(html.contains("class=\"banner not-checked\""), "amber banner");
        assert!(!html.contains("class=\"banner pass\"") && !html.contains("data-status=\"pass\""), "never green");
        assert!(html.contains("no requirements declared"));
    }

    #[test]
    fn a_model_without_a_plant_renders_with_nothing_checked() {
        let m = model(
            "[model]\nname = \"bare\"\nperiod = \"10 ms\"\n[blocks]\npot = { kind = \"adc\", channel = \"A0\" }\n\
             k = { kind = \"gain\", input = \"pot\", k = 0.001, unit = \"%\" }\nmotor = { kind = \"hbridge\", input = \"k\" }\n",
        );
        let report = Report::unchecked(&m, "no [plant]");
        let html = render(&m, "t.toml", &report, &[], &[]);
        assert!(html.contains("class=\"banner not-checked\""));
        assert_eq!(html.matches("class=\"verdict-row\"").count(), 3);
        assert!(html.contains("class=\"diagram\""));
    }

    #[test]
    fn the_diagram_scales_and_wraps_long_chains() {
        let mut blocks = String::from("a0 = { kind = \"adc\", channel = \"A0\" }\n");
        for k in 1..12 {
            let _ = writeln!(blocks, "a{k} = {{ kind = \"gain\", input = \"a{}\", k = 2 }}", k - 1);
        }
        blocks.push_str("k = { kind = \"gain\", input = \"a11\", k = 0.001, unit = \"%\" }\n");
        blocks.push_str("motor = { kind = \"hbridge\", input = \"k\" }\n");
        let m = model(&format!("[model]\nname = \"chain\"\nperiod = \"10 ms\"\n[blocks]\n{blocks}"));
        let svg = diagram(&m);
        let vb = svg.split("viewBox=\"0 0 ").nth(1).unwrap();
        let w: f64 = vb.split(' ').next().unwrap().parse().unwrap();
        assert!(w < 1000.0, "13 layers wrap into bands: {w} px wide");
        let head = &svg[..svg.find('>').unwrap()];
        assert!(!head.contains(" width=") && head.contains("max-width"), "no fixed width: {head}");
    }

    /// The SVG element of the report's plot `name` (`data-plot="…"`).
    fn plot<'a>(html: &'a str, name: &str) -> &'a str {
        let key = format!("data-plot=\"{name}\"");
        let at = html.find(&key).unwrap_or_else(|| panic!("no {name} plot"));
        let start = html[..at].rfind("<svg").unwrap();
        &html[start..at + html[at..].find("</svg>").unwrap() + "</svg>".len()]
    }

    /// The points of a `points="x,y x,y …"` attribute.
    fn points(node: roxmltree::Node<'_, '_>) -> Vec<(f64, f64)> {
        let p = node.attribute("points").unwrap_or_default();
        p.split_whitespace()
            .map(|xy| {
                let (x, y) = xy.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect()
    }

    fn hex(c: (u8, u8, u8)) -> String {
        format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    }

    /// The report's Nyquist plot is well-formed SVG, and drawn where the margins say: the unit
    /// circle about the origin, −1 on it, each gain crossover on the unit circle at the phase
    /// margin's angle, each phase crossover on the negative real axis at −1/GM, and the locus
    /// through every one of them.
    #[test]
    fn the_nyquist_plot_passes_where_the_margins_say() {
        use rip_model::analyze::margins::Margins;
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip-tuned.toml");
        let mut m = model(&std::fs::read_to_string(path).unwrap());
        for sc in &mut m.scenarios {
            sc.duration = 0.5;
        }
        let (report, plots) = mil_report(&m);
        let html = render(&m, "t.toml", &report, &plots, &[]);
        let svg = plot(&html, "nyquist");
        let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not well-formed: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(html.contains("L encircles −1 once counter-clockwise"), "the count in the caption");
        let margins: Margins = rip_model::analyze::analyze(&m).unwrap().margins.unwrap();
        assert!(margins.stable() && !margins.gain_crossovers.is_empty() && margins.phase_crossovers.len() >= 2);

        let lines: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("polyline")).collect();
        let stroke = |n: &roxmltree::Node<'_, '_>| n.attribute("stroke").unwrap_or_default().to_string();
        let circle = lines.iter().find(|n| stroke(n) == hex(svg::NYQUIST_CIRCLE)).expect("the unit circle");
        let c = points(*circle);
        let (x0, x1) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0)));
        let (y0, y1) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        let (cx, cy, rx, ry) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0, (x1 - x0) / 2.0, (y1 - y0) / 2.0);
        assert!(rx > 20.0 && (rx - ry).abs() <= 2.0, "a circle, not an ellipse: {rx} × {ry} px");
        // Pixels to the plot's (compressed) plane.
        let plane = |(x, y): (f64, f64)| ((x - cx) / rx, (cy - y) / ry);
        let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) < 0.04;
        // The −1 cross: two lines through (−1, 0).
        let red = hex((200, 20, 20));
        let cross: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("line") && stroke(n) == red).collect();
        assert_eq!(cross.len(), 2, "a cross at −1");
        for l in &cross {
            let a = |k: &str| l.attribute(k).unwrap().parse::<f64>().unwrap();
            assert!(near(plane(((a("x1") + a("x2")) / 2.0, (a("y1") + a("y2")) / 2.0)), (-1.0, 0.0)), "−1");
        }
        let locus: Vec<(f64, f64)> = lines
            .iter()
            .filter(|n| stroke(n) == hex(svg::NYQUIST_LOCUS) && n.attribute("opacity") == Some("1"))
            .flat_map(|n| points(*n))
            .map(plane)
            .collect();
        assert!(locus.len() > 100, "the locus ({} points)", locus.len());
        let dots: Vec<((f64, f64), String)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("circle"))
            .map(|n| {
                let a = |k: &str| n.attribute(k).unwrap().parse::<f64>().unwrap();
                (plane((a("cx"), a("cy"))), n.attribute("fill").unwrap_or_default().to_string())
            })
            .collect();
        let on_locus = |p: (f64, f64)| locus.iter().any(|&q| near(p, q));
        let gain: Vec<_> = dots.iter().filter(|d| d.1 == hex((0, 130, 60))).map(|d| d.0).collect();
        assert_eq!(gain.len(), margins.gain_crossovers.len(), "a dot per gain crossover");
        for (p, c) in gain.iter().zip(&margins.gain_crossovers) {
            let want = (c.margin - 180.0).to_radians();
            assert!(near(*p, (want.cos(), want.sin())), "gain crossover at {p:?}, phase margin {}°", c.margin);
            assert!(on_locus(*p), "the locus passes through the gain crossover {p:?}");
        }
        let phase: Vec<_> = dots.iter().filter(|d| d.1 == hex((200, 110, 0))).map(|d| d.0).collect();
        let shown: Vec<_> = margins.phase_crossovers.iter().filter(|c| c.margin <= NYQUIST_FACTOR).collect();
        assert!(shown.len() >= 2, "the tuned loop's two crossovers about −1: {shown:?}");
        assert_eq!(phase.len(), shown.len(), "a dot per phase crossover");
        for (p, c) in phase.iter().zip(shown) {
            assert!(near(*p, svg::nyquist_point((-1.0 / c.margin, 0.0))), "phase crossover at {p:?}, ×{}", c.margin);
            assert!(on_locus(*p), "the locus passes through the phase crossover {p:?}");
        }
    }

    #[test]
    fn logged_blocks_are_plotted_from_mil() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip-tuned.toml");
        let m = model(&std::fs::read_to_string(path).unwrap());
        assert_eq!(sim::logged(&m).len(), 1, "the tuned example logs its pid");
        let mut m = m;
        for sc in &mut m.scenarios {
            sc.duration = 1.0;
        }
        let (report, plots) = mil_report(&m);
        let html = render(&m, "t.toml", &report, &plots, &[]);
        assert!(html.contains("data-signal=\"log_pid\""), "a plot of the logged pid");
        assert!(html.contains("pid (%)"), "in percent");
        assert!(html.contains(">log</text>"), "the diagram marks it");
    }
}
