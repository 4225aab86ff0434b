//! Back-to-back verification: MIL (the f64 reference interpreter) against SIL-C, SIL-Rust and
//! SIL-firmware, and SIL-C against SIL-Rust bit for bit.
//!
//! **Open loop on the same inputs.** In closed loop the controller sees quantised ADC counts, and
//! the paper's gains act as a relay: one count read differently (a float32 rounding in the
//! controller, a different plant step) sends the run down another, equally valid path, so closed-
//! loop MIL and SIL traces diverge chaotically and a deviation table of them measures chaos, not
//! code. The deviation table therefore feeds every code the *same* sensor counts: those recorded
//! in the MIL closed-loop run of each scenario (the model's and the harness's fault scenarios),
//! and seeded random sequences (uniform over the full count range, random steps, ramps, noise
//! around mid-scale). Closed-loop metrics of MIL and each SIL are reported side by side apart.
//!
//! **Tolerances (derived).** Let ε = 2⁻²⁴ (float32 unit roundoff) and N the number of float
//! operations in the step program. Every output of the float32 step is within N·ε relative of
//! the exact result of its operations on the same inputs ([Higham, §3.1], first order); the command is
//! bounded by its range R = 2 (−1 … 1), so its float32 error is at most δ = N·ε·R. The duty is
//! `round(d·P)` in compare counts (P the PWM period), so it lies within 0.5 counts of MIL's
//! `d·P` plus `P·δ`: tolerance **0.5 + P·N·ε·2 counts**. Pins and duty jump where the command
//! crosses 0 (direction, dead-zone step to the motor's start duty): on steps where MIL's |command|
//! ≤ δ the sign is not determined by float32 and those steps are excused (counted as `ambiguous`).
//! SIL-C vs SIL-Rust: tolerance 0, on every state and output field, as raw bits.

use super::controller::{BridgeState, Kind, SilController};
use super::safety::{self, Property, StepChecks};
use super::windup;
use super::{SilError, Unit};
use crate::eval::Machine;
use crate::pil::PilRow;
use crate::program::{Expr, ExprKind, Numeric, Program, Scalar, Stmt, Value};
use rip_model::ir::{Model, Scenario};
use rip_model::plant::sensors;
use rip_model::sim::{Controller, Metrics, ModelController, RequirementResult};
use rip_model::verdict::{Verdict, Verdicts};
use serde::Serialize;

/// float32 unit roundoff.
pub const EPS32: f64 = 1.0 / 16_777_216.0;

/// One row of the deviation table.
#[derive(Debug, Clone, Serialize)]
pub struct Pair {
    /// Reference side.
    pub a: String,
    /// Compared side.
    pub b: String,
    /// Output (`duty`, `pin_a`, `pin_b`, or `state+outputs` for the bit comparison).
    pub output: String,
    /// Largest absolute deviation (duty in counts; pins 0/1; bits: mismatching fields).
    pub max_abs: f64,
    /// Largest deviation relative to the output's range.
    pub max_rel: f64,
    /// First step (over the sequences in order) exceeding the tolerance.
    pub first_violation_step: Option<usize>,
    /// The sequence of that step.
    pub first_violation_run: Option<String>,
    /// The tolerance, in the unit of `max_abs`: the largest any step was held to.
    pub tolerance: f64,
    /// The smallest tolerance a step was held to (less than `tolerance` where the bound grows
    /// along a sequence, as a fixed-point integrator's does).
    pub tolerance_min: f64,
    /// How the tolerance was derived.
    pub tolerance_rule: String,
    /// Steps compared.
    pub steps: usize,
    /// Steps excused because MIL's command was within the float32 error of 0.
    pub ambiguous: usize,
    /// The output's full range, in the unit of `max_abs` (duty: the period in counts; pins: 1).
    pub range: f64,
    /// No deviation exceeded the tolerance.
    pub pass: bool,
    /// The verdict: `not_checked` when no step was compared or when the tolerance is more than
    /// [`TOLERANCE_SHARE_MAX`] of the output's range (a comparison that can hardly fail checks
    /// nothing).
    pub status: rip_model::Status,
}

impl Pair {
    fn new(a: &str, b: &str, output: &str, tolerance: f64, rule: String) -> Self {
        Pair {
            a: a.into(),
            b: b.into(),
            output: output.into(),
            max_abs: 0.0,
            max_rel: 0.0,
            first_violation_step: None,
            first_violation_run: None,
            tolerance,
            tolerance_min: tolerance,
            tolerance_rule: rule,
            steps: 0,
            ambiguous: 0,
            range: 0.0,
            status: rip_model::Status::NotChecked,
            pass: true,
        }
    }

    fn record(&mut self, dev: f64, range: f64, run: &str, k: usize) {
        self.record_within(dev, self.tolerance, range, run, k);
    }

    /// Records a step whose own tolerance is `tolerance` (one that grows along the sequence);
    /// the pair's stated tolerance is the largest used.
    fn record_within(&mut self, dev: f64, tolerance: f64, range: f64, run: &str, k: usize) {
        self.tolerance_min = if self.steps == 0 { tolerance } else { self.tolerance_min.min(tolerance) };
        self.tolerance = self.tolerance.max(tolerance);
        self.steps += 1;
        self.range = self.range.max(range);
        self.max_abs = self.max_abs.max(dev);
        self.max_rel = self.max_rel.max(dev / range);
        if dev > tolerance && self.pass {
            self.pass = false;
            self.first_violation_step = Some(k);
            self.first_violation_run = Some(run.into());
        }
    }
}

/// Closed-loop metrics of one code on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedLoop {
    /// Scenario.
    pub scenario: String,
    /// Code (`MIL`, `SIL-C`, …).
    pub code: String,
    /// Whether the scenario is one of the model's own (false: a fault scenario of the harness,
    /// which carries no requirements and feeds the safety verdict, not the behaviour one).
    pub model_scenario: bool,
    /// Its metrics.
    pub metrics: serde_json::Value,
    /// The scenario's requirements, checked: `{"metric", "min", "max", "value", "passed", "line"}`.
    pub requirements: Vec<serde_json::Value>,
    /// The behaviour verdict of this code on this scenario.
    pub behaviour: Verdict,
}

/// The whole verification.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The three verdicts over everything this report holds (see [`Report::recompute`]).
    pub verdicts: Verdicts,
    /// The model.
    pub model: String,
    /// The deviation table.
    pub pairs: Vec<Pair>,
    /// The safety properties, per code.
    pub safety: Vec<Property>,
    /// Closed-loop metrics side by side.
    pub closed_loop: Vec<ClosedLoop>,
    /// The input sequences of the deviation table, with their lengths.
    pub sequences: Vec<(String, usize)>,
    /// Codes that could not run on this model, with the reason (e.g. channels the target lacks,
    /// a missing emulator): their behaviour and equivalence are not checked.
    pub skipped: Vec<(String, String)>,
    /// Processor-in-the-loop runs, one per chip (added by [`Report::add_pil`]).
    pub pil: Vec<PilRow>,
    /// Processor-in-the-loop runs that did not complete, with the error: behaviour and
    /// equivalence fail.
    pub pil_errors: Vec<(String, String)>,
    /// Float operations N per step, per code (the tolerance's N).
    pub float_ops: Vec<(String, usize)>,
    /// Why the deviation table is open loop.
    pub method: String,
    /// With a power-up calibration: each scenario calibrated and with the compile-time default
    /// (informative; not in the verdicts). Empty otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub calibration: Vec<super::calibration::CalibrationRow>,
}

/// Float operations in a program's step (each rounds once).
pub fn float_ops(prog: &Program) -> usize {
    fn expr(e: &Expr) -> usize {
        match &e.kind {
            ExprKind::Const(_) | ExprKind::Read(_) => 0,
            ExprKind::Unary(_, a) | ExprKind::Convert(a, _) => expr(a) + usize::from(e.ty == Scalar::F32),
            ExprKind::Binary(_, a, b) | ExprKind::FixedMul(a, b, _) => {
                expr(a) + expr(b) + usize::from(a.ty == Scalar::F32)
            }
            ExprKind::Select(c, a, b) => expr(c) + expr(a).max(expr(b)),
        }
    }
    fn stmts(s: &[Stmt]) -> usize {
        s.iter()
            .map(|s| match s {
                Stmt::Let(_, e) | Stmt::Assign(_, e) => expr(e),
                Stmt::If(c, a, b) => expr(c) + stmts(a).max(stmts(b)),
            })
            .sum()
    }
    prog.step.iter().map(|g| stmts(&g.stmts)).sum::<usize>().max(1)
}

/// Input sequences: a name and counts per step in the plant's sensor order.
pub type Sequence = (String, Vec<Vec<i32>>);

/// A small deterministic generator (SplitMix64), so sequences are the same on every machine.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `lo..=hi`.
    pub fn range(&mut self, lo: i32, hi: i32) -> i32 {
        lo + (self.next_u64() % (i64::from(hi) - i64::from(lo) + 1) as u64) as i32
    }
}

/// How a random sequence picks a reading: generator, step, sensor range.
type Shape<'a> = dyn Fn(&mut SplitMix, usize, (i32, i32)) -> i32 + 'a;

/// Seeded random sequences over every sensor's full range: uniform, steps, ramps, noise.
pub fn random_sequences(model: &Model, steps: usize, seed: u64) -> Vec<Sequence> {
    let Some(plant) = &model.plant else { return Vec::new() };
    let ranges: Vec<(i32, i32)> =
        plant.sensors.iter().map(|s| sensors::max_count(s).map_or((-4096, 4096), |m| (0, m))).collect();
    let mut rng = SplitMix(seed);
    let mut out = Vec::new();
    let make = |name: &str, rng: &mut SplitMix, f: &Shape<'_>| -> Sequence {
        let rows = (0..steps).map(|k| ranges.iter().map(|&r| f(rng, k, r).clamp(r.0, r.1)).collect()).collect();
        (name.to_string(), rows)
    };
    out.push(make("random-uniform", &mut rng, &|g, _, (lo, hi)| g.range(lo, hi)));
    let level = std::cell::Cell::new(0);
    out.push(make("random-steps", &mut rng, &|g, k, (lo, hi)| {
        if k % 50 == 0 {
            level.set(g.range(lo, hi));
        }
        level.get()
    }));
    out.push(make("ramp", &mut rng, &|_, k, (lo, hi)| {
        let span = i64::from(hi) - i64::from(lo);
        let phase = (k as i64 * span * 2 / steps.max(1) as i64) % (2 * span).max(1);
        (i64::from(lo) + if phase <= span { phase } else { 2 * span - phase }) as i32
    }));
    out.push(make("noise-mid", &mut rng, &|g, _, (lo, hi)| (lo + hi) / 2 + g.range(-150, 150)));
    out
}

struct Side {
    kind: Kind,
    ctl: SilController,
    checks: StepChecks,
}

pub(crate) fn rest_and_saturating(model: &Model) -> Option<(i32, i32, i32)> {
    // The reading of the first sensor at which the fresh controller's command is smallest (rest),
    // the nearest one at which it saturates with the gate armed, others at mid/zero, and the
    // saturating reading mirrored about rest (the error reversed; rest itself when the mirror is
    // out of range or trips the gate).
    let plant = model.plant.as_ref()?;
    let max = sensors::max_count(plant.sensors.first()?)?;
    let mut best: Option<(f64, i32)> = None;
    let mut cmd = vec![0.0; max as usize + 1];
    for c in 0..=max {
        let mut m = ModelController::new(model).ok()?;
        m.reset();
        let mut counts = vec![0; plant.sensors.len()];
        counts[0] = c;
        let _ = m.step(&counts);
        let p = m.probe();
        cmd[c as usize] = if p.gate == Some(false) { f64::NAN } else { p.command.unwrap_or(f64::NAN) };
        if cmd[c as usize].is_finite() && best.is_none_or(|(v, _)| cmd[c as usize].abs() < v) {
            best = Some((cmd[c as usize].abs(), c));
        }
    }
    let (_, rest) = best?;
    let first = (1..=max).find_map(|d| {
        [rest + d, rest - d].into_iter().find(|&c| (0..=max).contains(&c) && cmd[c as usize].abs() >= 1.0 - 1e-9)
    });
    // When no reading saturates the first command (integral action only, as in the velocity form),
    // the nearest one whose hold saturates it within half the hold, the gate armed throughout.
    let sat = first.or_else(|| {
        let mut m = ModelController::new(model).ok()?;
        let mut counts = vec![0; plant.sensors.len()];
        (1..=max).find_map(|d| {
            [rest + d, rest - d].into_iter().find(|&c| {
                if !(0..=max).contains(&c) || !cmd[c as usize].is_finite() {
                    return false;
                }
                m.reset();
                counts[0] = c;
                for _ in 0..windup::HOLD_STEPS / 2 {
                    let _ = m.step(&counts);
                    let p = m.probe();
                    if p.gate == Some(false) {
                        return false;
                    }
                    if p.command.is_some_and(|v| v.abs() >= 1.0 - 1e-9) {
                        return true;
                    }
                }
                false
            })
        })
    })?;
    let mirror = 2 * rest - sat;
    let back = if (0..=max).contains(&mirror) && cmd[mirror as usize].is_finite() { mirror } else { rest };
    Some((rest, sat, back))
}

/// Runs the whole verification of `model` on the given codes (`random_steps` per random sequence).
/// Codes whose target the model does not fit are skipped with their reason.
///
/// # Errors
/// A missing compiler or a failed build, or a run that blows up.
pub fn verify(model: &Model, units: &[Unit], random_steps: usize) -> Result<Report, SilError> {
    verify_with(model, units, random_steps, &mut |_| {})
}

/// [`verify`], naming each stage to `progress` as it starts (for a progress display).
///
/// # Errors
/// As [`verify`].
pub fn verify_with(
    model: &Model,
    units: &[Unit],
    random_steps: usize,
    progress: &mut dyn FnMut(String),
) -> Result<Report, SilError> {
    let plant = model.plant.as_ref().ok_or_else(|| SilError::Load(format!("model `{}` has no [plant]", model.name)))?;
    let mut sides = Vec::new();
    let mut float_ops_list = Vec::new();
    for u in units {
        sides.push(Side { kind: u.kind, ctl: u.load(model)?, checks: StepChecks::new(u.kind.label()) });
        float_ops_list.push((u.kind.label().to_string(), float_ops(&u.program)));
    }
    let mut scenarios: Vec<Scenario> = model.scenarios.clone();
    if scenarios.is_empty() {
        scenarios.push(rip_model::sim::plain_scenario("default", 5.0));
    }
    let own = model.scenarios.len();
    scenarios.extend(super::faults::scenarios(model));

    // Closed loop: MIL and each SIL, side by side; the MIL run's counts become a sequence.
    let mut closed_loop = Vec::new();
    let mut sequences: Vec<Sequence> = Vec::new();
    for (i, sc) in scenarios.iter().enumerate() {
        progress(format!("verify: closed loop, scenario {} of {} ({})", i + 1, scenarios.len(), sc.name));
        let own = i < own;
        let mut mil = ModelController::new(model).map_err(SilError::Load)?;
        let run = rip_model::sim::report::run(model, sc, &mut mil, false).map_err(|e| SilError::Load(e.to_string()))?;
        closed_loop.push(closed(sc, own, "MIL", &run.metrics, &run));
        sequences.push((sc.name.clone(), run.trace.rows.iter().map(|r| r.counts.to_vec()).collect()));
        for s in &mut sides {
            let mut shadow = Shadow {
                sil: &mut s.ctl,
                mil: ModelController::new(model).map_err(SilError::Load)?,
                checks: &mut s.checks,
                run: sc.name.clone(),
                k: 0,
            };
            let r = rip_model::sim::report::run(model, sc, &mut shadow, false)
                .map_err(|e| SilError::Load(e.to_string()))?;
            closed_loop.push(closed(sc, own, s.kind.label(), &r.metrics, &r));
        }
    }
    sequences.extend(random_sequences(model, random_steps, 0x5EED));

    // The deviation table.
    let longest = sequences.iter().map(|(_, r)| r.len()).max().unwrap_or(0);
    let mut pairs = Vec::new();
    let mut idx = Vec::new();
    for s in &sides {
        let prog = s.ctl.program();
        let n = float_ops(prog);
        let delta = n as f64 * EPS32 * 2.0;
        let period = prog.bridges.first().map_or(1.0, |b| match prog.params[b.period].value {
            crate::program::Value::U16(p) => f64::from(p),
            _ => 1.0,
        });
        // Fixed point: the bound, and how many steps of a sequence it is compared over.
        let fixed = prog.command_error.map(|e| (e, fixed_horizon(e, period)));
        let (delta, tolerance, rule) = match fixed {
            // Fixed point: the formats' worst-case command error after k steps of a sequence,
            // plus the duty's own roundings (its operand shortened to 15 bits, its product). It
            // grows along the sequence (an integrator adds its rounding every step), so each step
            // is held to its own bound, and only while that bound is below the whole range.
            Some((err, horizon)) => {
                let horizon = horizon.min(longest);
                let rule = format!(
                    "0.5 count rounding + 1 count of duty rounding + P·δ(k) at step k (P = {period}, δ(k) = {:.2e} + {:.2e}·k: from the Q formats), compared while it is below the whole range: the first {horizon} steps of each sequence",
                    err.per_step, err.growth
                );
                (err.per_step, 0.0, rule)
            }
            None => (
                delta,
                0.5 + period * delta,
                format!("0.5 count rounding + P·N·ε·2 (P = {period}, N = {n}, ε = 2^-24)"),
            ),
        };
        // The F2812 firmware writes full duty as CMPRx = 1, (T1PR − 1) / T1PR, never as a forced
        // level, so that a debugger halt leaves the enable low: one count short of the core's.
        let (tolerance, rule) = if s.kind == Kind::Firmware && fixed.is_none() {
            (tolerance + 1.0, format!("{rule} + 1 count at full duty (the firmware's 100 % is (T1PR − 1) / T1PR)"))
        } else {
            (tolerance, rule)
        };
        let base = pairs.len();
        pairs.push(Pair::new("MIL", s.kind.label(), "duty", tolerance, rule));
        for pin in ["pin_a", "pin_b"] {
            pairs.push(Pair::new(
                "MIL",
                s.kind.label(),
                pin,
                0.0,
                if prog.command_error.is_some() {
                    format!("exact, except where |MIL command| ≤ δ = {delta:.2e}")
                } else {
                    format!("exact, except where |MIL command| ≤ N·ε·2 = {delta:.2e}")
                },
            ));
        }
        idx.push((base, period, delta, fixed));
    }
    let bit_pair = sides.iter().position(|s| s.kind == Kind::C).zip(sides.iter().position(|s| s.kind == Kind::Rust));
    let bit_index = pairs.len();
    if bit_pair.is_some() {
        pairs.push(Pair::new(
            "SIL-C",
            "SIL-Rust",
            "state+outputs",
            0.0,
            "bit-identical (every field's raw bits)".into(),
        ));
    }
    // Fixed point: MIL-fixed (the step program run by `eval`) against each code, bit for bit.
    let fixed_base = pairs.len();
    let fixed_sides: Vec<usize> = (0..sides.len()).filter(|&i| units[i].program.numeric == Numeric::Fixed).collect();
    for &i in &fixed_sides {
        pairs.push(Pair::new(
            "MIL-fixed",
            sides[i].kind.label(),
            "outputs",
            0.0,
            "bit-identical (duty counts and pins of every step)".into(),
        ));
    }
    for (i, (name, rows)) in sequences.iter().enumerate() {
        progress(format!("verify: deviation table, sequence {} of {} ({name})", i + 1, sequences.len()));
        let mut machines: Vec<Machine> = fixed_sides.iter().map(|&i| Machine::new(&units[i].program)).collect();
        let mut mil = ModelController::new(model).map_err(SilError::Load)?;
        mil.reset();
        for s in &mut sides {
            s.ctl.reset();
        }
        for (k, counts) in rows.iter().enumerate() {
            let act = mil.step(counts);
            let probe = mil.probe();
            let command = probe.command.unwrap_or(0.0);
            let tripped = probe.gate == Some(false);
            for (s, &(base, period, delta, err)) in sides.iter_mut().zip(&idx) {
                let _ = s.ctl.step(counts);
                let b: BridgeState = s.ctl.bridges().first().copied().unwrap_or_default();
                let finite = s.ctl.state_bits().is_none_or(|bits| safety::finite(&bits, &s.ctl.program().state));
                let bridges = s.ctl.bridges().to_vec();
                s.checks.step(name, k, &bridges, tripped, finite);
                // Fixed point: this step's own bound; past the horizon nothing is compared.
                let (delta, tolerance) = match err {
                    Some((_, horizon)) if k >= horizon => continue,
                    Some((e, _)) => (e.after(k), 0.5 + 1.0 + period * e.after(k)),
                    None => (delta, pairs[base].tolerance),
                };
                if command.abs() <= delta && !tripped {
                    for p in &mut pairs[base..base + 3] {
                        p.ambiguous += 1;
                    }
                    continue;
                }
                let dev = (f64::from(b.duty) - act.duty * period).abs();
                pairs[base].record_within(dev, tolerance, period, name, k);
                pairs[base + 1].record(f64::from(u8::from(b.a != act.in1)), 1.0, name, k);
                pairs[base + 2].record(f64::from(u8::from(b.b != act.in2)), 1.0, name, k);
            }
            for (j, (&si, m)) in fixed_sides.iter().zip(&mut machines).enumerate() {
                let raw = sides[si].ctl.last_raw().to_vec();
                let out = m.step(&raw).to_vec();
                let got = sides[si].ctl.bridges().first().copied().unwrap_or_default();
                let diff = units[si].program.bridges.first().map_or(0, |br| {
                    let want = (out[br.duty], out[br.a], out[br.b]);
                    let duty = match want.0 {
                        Value::U16(d) => u32::from(d),
                        _ => u32::MAX,
                    };
                    // Full duty on the F2812 firmware is one count short (see the duty pair).
                    let full_short = sides[si].kind == Kind::Firmware && duty == got.period && got.duty + 1 == duty;
                    usize::from(duty != got.duty && !full_short)
                        + usize::from(want.1 != Value::Bool(got.a))
                        + usize::from(want.2 != Value::Bool(got.b))
                });
                pairs[fixed_base + j].record(diff as f64, 3.0, name, k);
            }
            if let Some((c, r)) = bit_pair {
                let bits = |s: &Side| (s.ctl.state_bits().unwrap_or_default(), s.ctl.output_bits().unwrap_or_default());
                let ((sc, oc), (sr, or)) = (bits(&sides[c]), bits(&sides[r]));
                let diff = sc.iter().zip(&sr).filter(|(x, y)| x != y).count()
                    + oc.iter().zip(&or).filter(|(x, y)| x != y).count()
                    + (sc.len() != sr.len() || oc.len() != or.len()) as usize;
                let total = (sc.len() + oc.len()).max(1) as f64;
                pairs[bit_index].record(diff as f64, total, name, k);
            }
        }
    }

    // Saturation: integrator bounded, and recovery (the derivations are in `windup`).
    let mut safety_props: Vec<Property> = Vec::new();
    let recovery = (safety::RECOVERY_S / model.period).ceil() as usize;
    let readings = rest_and_saturating(model);
    for s in &mut sides {
        safety_props.extend(s.checks.props.iter().cloned());
        let (bounded, recovers) = match readings {
            Some(r) => windup::check(model, &mut s.ctl, s.kind.label(), plant.sensors.len(), r, recovery),
            None => {
                let mut props = (
                    Property::new(safety::PROPERTIES[4], s.kind.label()),
                    Property::new(safety::PROPERTIES[5], s.kind.label()),
                );
                // The harness holds readings from power-on, which a calibration takes as its own.
                if let Some((b, _, _)) = model.tunables().into_iter().find(|(_, _, t)| t.calibration.is_some()) {
                    let why = format!(
                        "the controller calibrates `{}` from its first readings at power-up, so a held reading is its rest and nothing saturates; the same PID without the calibration is what `rip verify` checks on a fixed setpoint",
                        model.blocks[b].id
                    );
                    props.0.rule = Some(why.clone());
                    props.1.rule = Some(why);
                }
                props
            }
        };
        safety_props.push(bounded);
        safety_props.push(recovers);
    }
    // The same over the box of values a bench tuner can set live, on the C core.
    if sides.iter().any(|s| s.kind == Kind::C) {
        progress("verify: the safety properties over the tunable box".to_string());
        match super::tunable_box::check(model, recovery)? {
            super::tunable_box::BoxCheck::NoLiveValues => {}
            super::tunable_box::BoxCheck::TooMany(n) => {
                for name in safety::PROPERTIES {
                    let mut p = Property::new(name, super::tunable_box::CODE);
                    p.rule = Some(format!(
                        "not checked: {n} live values, more than the {} whose corners are visited",
                        super::tunable_box::MAX_DIMENSIONS
                    ));
                    safety_props.push(p);
                }
            }
            super::tunable_box::BoxCheck::Checked { properties, .. } => safety_props.extend(properties),
        }
    }
    for p in &mut pairs {
        p.status = pair_verdict(p).status;
    }
    progress("verify: the scenarios with the calibration taken out".to_string());
    let calibration = super::calibration::compare(model, &closed_loop)?;
    let mut report = Report {
        verdicts: Verdicts::none_checked("not computed"),
        model: model.name.clone(),
        pairs,
        safety: safety_props,
        closed_loop,
        sequences: sequences.iter().map(|(n, r)| (n.clone(), r.len())).collect(),
        skipped: Vec::new(),
        pil: Vec::new(),
        pil_errors: Vec::new(),
        float_ops: float_ops_list,
        method: "deviations: open loop, every code fed the same recorded sensor counts (MIL closed-loop runs of every scenario, harness fault scenarios, seeded random sequences); closed-loop metrics side by side apart, since quantised closed loops diverge chaotically".into(),
        calibration,
    };
    report.recompute();
    Ok(report)
}

/// The steps from the start of a sequence over which the fixed-point duty bound
/// `1.5 + P·δ(k)` stays below the whole range `P`: `k < K`.
fn fixed_horizon(err: crate::program::ErrorBound, period: f64) -> usize {
    let room = 1.0 - 1.5 / period - err.per_step;
    match (room > 0.0, err.growth > 0.0) {
        (false, _) => 0,
        (true, false) => usize::MAX,
        (true, true) => (room / err.growth).ceil() as usize,
    }
}

/// The widest tolerance a pair may pass with, as a share of the output's range.
pub const TOLERANCE_SHARE_MAX: f64 = 0.01;

fn pair_verdict(p: &Pair) -> Verdict {
    if p.steps == 0 {
        return Verdict::not_checked(format!(
            "every step excused ({} within the error of a zero command)",
            p.ambiguous
        ));
    }
    if p.tolerance >= p.range {
        return Verdict::not_checked(format!(
            "the derived tolerance {:.4} covers the whole range {:.4}: this comparison cannot fail ({})",
            p.tolerance, p.range, p.tolerance_rule
        ));
    }
    // A tolerance wider than a hundredth of the range would let a real difference pass: a pass
    // with it checks nothing (a deviation over even that tolerance still fails).
    if p.pass && p.tolerance > TOLERANCE_SHARE_MAX * p.range {
        return Verdict::not_checked(format!(
            "the derived tolerance {:.4} is {} of the range {:.4}, over the {} a check may allow: a difference that \
             large would pass ({})",
            p.tolerance,
            rip_model::display::percent(p.tolerance / p.range),
            p.range,
            rip_model::display::percent(TOLERANCE_SHARE_MAX),
            p.tolerance_rule
        ));
    }
    Verdict::check(p.pass, || {
        format!(
            "max deviation {:.4} over tolerance {:.4}, first at {} step {}",
            p.max_abs,
            p.tolerance,
            p.first_violation_run.as_deref().unwrap_or("?"),
            p.first_violation_step.unwrap_or(0)
        )
    })
}

fn property_verdict(p: &Property) -> Verdict {
    if p.checked == 0 {
        return Verdict::not_checked(p.rule.clone().unwrap_or_else(|| "no step exercised it".into()));
    }
    Verdict::check(p.pass, || {
        format!("{} of {} checks violated, first at {}", p.violations, p.checked, p.first.as_deref().unwrap_or("?"))
    })
}

impl Report {
    /// A report of a model that could not be verified (no `[plant]`, say): empty tables and
    /// three verdicts not checked, for `reason`.
    pub fn unchecked(model: &Model, reason: &str) -> Self {
        Report {
            verdicts: Verdicts::none_checked(reason),
            model: model.name.clone(),
            pairs: Vec::new(),
            safety: Vec::new(),
            closed_loop: Vec::new(),
            sequences: Vec::new(),
            skipped: Vec::new(),
            pil: Vec::new(),
            pil_errors: Vec::new(),
            float_ops: Vec::new(),
            method: format!("not verified: {reason}"),
            calibration: Vec::new(),
        }
    }

    /// Adds processor-in-the-loop runs, chips that were skipped and runs that did not complete
    /// (each with the reason), and recomputes the verdicts.
    pub fn add_pil(&mut self, rows: Vec<PilRow>, skipped: Vec<(String, String)>, errors: Vec<(String, String)>) {
        self.pil.extend(rows);
        self.skipped.extend(skipped);
        self.pil_errors.extend(errors);
        self.recompute();
    }

    /// The three verdicts from the rows: behaviour over the model's own scenarios in MIL, every
    /// SIL code and every PIL chip; equivalence over the deviation pairs and each chip's
    /// comparison with SIL and MIL; safety over the properties. Skipped codes and chips are
    /// listed as not checked under behaviour and equivalence.
    pub fn recompute(&mut self) {
        let skipped = || {
            let not_run = self.skipped.iter().map(|(k, why)| (k.clone(), Verdict::not_checked(why.clone())));
            not_run.chain(
                self.pil_errors.iter().map(|(k, e)| (k.clone(), Verdict::fail(format!("did not complete: {e}")))),
            )
        };
        // Scenario by scenario: MIL, each SIL code, then each chip.
        let mut behaviour: Vec<(String, Verdict)> = Vec::new();
        for c in self.closed_loop.iter().filter(|c| c.model_scenario) {
            behaviour.push((format!("{} {}", c.scenario, c.code), c.behaviour.clone()));
            let last_of_scenario =
                self.closed_loop.iter().rfind(|d| d.scenario == c.scenario).is_some_and(|d| std::ptr::eq(c, d));
            if last_of_scenario {
                behaviour.extend(
                    self.pil
                        .iter()
                        .filter(|r| r.scenario == c.scenario)
                        .map(|r| (format!("{} {}", r.scenario, r.label()), r.behaviour.clone())),
                );
            }
        }
        let behaviour = behaviour.into_iter();
        let behaviour = Verdict::combine(behaviour.chain(skipped()), "no scenarios declared");
        let equivalence = self
            .pairs
            .iter()
            .map(|p| (format!("{} vs {} {}", p.a, p.b, p.output), pair_verdict(p)))
            .chain(self.pil.iter().map(|r| (format!("{} vs {}", r.label(), r.reference()), r.equivalence.clone())));
        let equivalence = Verdict::combine(equivalence.chain(skipped()), "no code to compare");
        let safety = Verdict::combine(
            self.safety.iter().map(|p| (format!("{} {}", p.code, p.name), property_verdict(p))),
            "no code to check",
        );
        self.verdicts = Verdicts { behaviour, equivalence, safety };
    }
}

fn closed(
    sc: &Scenario,
    model_scenario: bool,
    code: &str,
    m: &Metrics,
    run: &rip_model::sim::report::Run,
) -> ClosedLoop {
    ClosedLoop {
        scenario: sc.name.clone(),
        code: code.into(),
        model_scenario,
        metrics: m.to_json(),
        requirements: run.requirements.iter().map(RequirementResult::to_json).collect(),
        behaviour: run.behaviour(),
    }
}

/// A SIL controller in the closed loop, with the reference interpreter stepped on the same counts
/// (for the gate reference of the safety checks).
struct Shadow<'a> {
    sil: &'a mut SilController,
    mil: ModelController,
    checks: &'a mut StepChecks,
    run: String,
    k: usize,
}

impl Controller for Shadow<'_> {
    fn reset(&mut self) {
        self.sil.reset();
        self.mil.reset();
        self.k = 0;
    }
    fn step(&mut self, counts: &[i32]) -> rip_model::plant::bridge::Actuation {
        let a = self.sil.step(counts);
        let _ = self.mil.step(counts);
        let tripped = self.mil.probe().gate == Some(false);
        let finite = self.sil.state_bits().is_none_or(|b| safety::finite(&b, &self.sil.program().state));
        let bridges = self.sil.bridges().to_vec();
        self.checks.step(&self.run, self.k, &bridges, tripped, finite);
        self.k += 1;
        a
    }
    fn probe(&self) -> rip_model::sim::Probe {
        self.mil.probe()
    }
}
