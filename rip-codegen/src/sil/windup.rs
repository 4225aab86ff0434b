//! The integrator properties, `integrator_bounded` and `integrator_recovers`: what correct code
//! does with its PID accumulators under a saturating hold and after it, derived from each PID's own
//! parameters and from the signals the reference interpreter computes on the same readings — never
//! from a run of the code under test.
//!
//! **The experiment.** The first sensor is held for [`HOLD_STEPS`] + 1 periods at the reading
//! nearest rest at which the fresh controller's command saturates (gate armed); then the error
//! reverses: the reading goes to that reading mirrored about rest (to rest itself when the mirror
//! is out of range or trips the gate).
//!
//! **Notation.** T the sample time, e the PID's error, P = kp·e, inc = ki·T·e, D the derivative
//! term, unsat = P + (I + inc) + D, u = unsat clamped to [out_min, out_max], L the limit the error
//! drives towards (out_max when inc > 0, out_min when inc < 0). The reference
//! (`rip_model::interp::pid`) and the lowering (`lower/pid.rs`) update the integral I in that order.
//!
//! **Derivative term.** The reading is constant during the hold, so the derivative input ds
//! changes only on the first enabled step (from 0, or not at all with `bumpless`): |D| ≤ Dm =
//! |kd/T|·max|Δds|, tracked step by step (a filtered D is an average of raw ones: the same bound).
//!
//! **Bounds (positional form).** I starts at 0; 0 is in every bound.
//! - *clamp* (conditional integration): an integrating step either adds inc with the output inside
//!   its limits (so afterwards P + I + D ≤ L), or, saturated towards L, adds only what brings the
//!   output to the limit (I = L − P − D), or nothing. So I stays between 0 and L − P − D:
//!   **|I| ≤ max |L − P ± Dm|** over the hold.
//! - *back-calculation*, gain kb, 0 < kb·T ≤ 1: saturated at L,
//!   I ← I + inc + kb·T·(L − unsat) = (1 − kb·T)(I + inc) + kb·T·(L − P − D), a contraction onto
//!   its fixed point **I\* = L − P − D + ki·e·(1/kb − T)**, approached monotonically; unsaturated
//!   steps add inc and stop at L − P − D ≤ I\*. So I stays between 0 and I\*: **|I| ≤ max |I\*|**.
//!   (Clamp is the case kb·T = 1.) With 1 < kb·T < 2 the approach alternates and
//!   |I| ≤ (|1 − kb·T|·|inc| + kb·T·M)/(2 − kb·T), M = max|L| + |P| + Dm. With kb·T ≥ 2 or kb < 0
//!   a saturated step is no contraction (a large excess grows), no fixed-point bound is derived,
//!   and the bound of no anti-windup is stated as a yardstick.
//! - *none* (or no limits, or kb = 0): **|I| ≤ |ki·T|·e_max·N** after N steps. A step that drives
//!   towards a limit the block does not have widens the clamp and back-calculation bounds to this.
//!
//! **Velocity form.** The accumulator is u\[k−1\], the clamped output: **|u| ≤ max(|out_min|,
//! |out_max|)**. Without both limits it telescopes to the positional sum:
//! |u| ≤ max|L| + 2|kp|·e_max + |ki·T|·e_max·N + 4|kd/T|·ds_max.
//!
//! **float32 slack.** N_ops·ε·S·G: N_ops float operations per step, ε = 2⁻²⁴, S = max|L| + |P| +
//! |inc| + Dm + the bound (the magnitudes in the update), and G how rounding errors accumulate:
//! 1 for clamp and the clamped velocity form (each saturated step puts I back on the limit),
//! 1/(kb·T) for back-calculation (errors decay by 1 − kb·T per step; 1/(2 − kb·T) above 1), N for
//! no anti-windup (N roundings add up). In fixed point the per-step term N_ops·ε·S is the
//! accumulator's worst-case quantisation error of one step, from its Q formats (the quantised
//! gains put a clamped I at û − P̂ − D̂, a little off L − kp·e − D).
//!
//! **Unwinding (recovery).** In coordinates where the hold saturated the PID at +h, starting from
//! at most the bound's upper end x₀ (plus slack), with the reversed error's p = kp·e, i = ki·T·e
//! (both < 0) and a derivative kick d₀ = kd/T·Δds on the first step (0 after it; a filtered one decays):
//! - clamp and none: each saturated step lowers I by |i|; the output leaves the limit once
//!   x < θ = h − p − i − max(0, d₀): after ⌊(x₀ − θ)/|i|⌋ + 1 steps (0 if x₀ < θ);
//! - back-calculation: x − x\* shrinks by |1 − kb·T| per step towards x\* = h − p + i·(1/(kb·T) − 1);
//!   out once |x₀ − x\*|·|1 − kb·T|ⁿ < θ − x\* − |d₀|·kb·T·min(1/(1 − |1 − kb·T|), 1/α) (the
//!   kick's effect on I, decaying; α = T/(Tf + T), 1 without a filter);
//! - velocity: the first reversed increment moves u off the limit: 0 steps;
//! - a positional PID not at its own limit when the hold ends (the error drove it towards a limit
//!   it lacks, or back-calculation with kb·T ≥ 2 chatters at the limit): I moves back linearly, as
//!   above with h = 0, until the output crosses 0, by when it has left any saturation downstream.
//!
//! The outputs must then leave their saturated value within max([`RECOVERY_S`], the largest
//! derived unwinding + 1 period for the duty to round off full drive).

use super::controller::SilController;
use super::safety::{PROPERTIES, Property, RECOVERY_S};
use super::verify::{EPS32, float_ops};
use crate::program::Program;
use rip_model::interp::Interpreter;
use rip_model::ir::{AntiWindup, BlockKind, DerivativeOn, Model, PidForm, PidParams};
use rip_model::plant::bridge::Actuation;
use rip_model::sim::Controller;

/// Periods of the saturating hold (2 s at 10 ms); one more gives the saturated outputs.
pub const HOLD_STEPS: usize = 200;

/// What the reference computes for one PID on one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Signals {
    /// The error (the PID's input).
    pub e: f64,
    /// The derivative input: e, or −measurement.
    pub ds: f64,
    /// The enable.
    pub enabled: bool,
    /// The PID's output.
    pub out: f64,
}

/// The reference interpreter on counts in the plant's sensor order, read per PID block.
#[derive(Debug, Clone)]
pub struct Reference {
    interp: Interpreter,
    order: Vec<usize>,
    raw: Vec<i64>,
}

impl Reference {
    /// The reference of `model`; `None` without a plant, or with an input no sensor feeds.
    pub fn new(model: &Model) -> Option<Self> {
        let plant = model.plant.as_ref()?;
        let interp = Interpreter::new(model);
        let order = interp
            .channels()
            .iter()
            .map(|c| plant.sensors.iter().position(|s| s.channel == *c))
            .collect::<Option<Vec<_>>>()?;
        Some(Reference { raw: vec![0; order.len()], interp, order })
    }

    /// Back to power-on.
    pub fn reset(&mut self) {
        self.interp.reset();
    }

    /// One period on `counts` (plant sensor order).
    pub fn step(&mut self, counts: &[i32]) {
        for (r, &i) in self.raw.iter_mut().zip(&self.order) {
            *r = i64::from(counts[i]);
        }
        self.interp.step(&self.raw);
    }

    /// The signals of PID block `block` in the last step.
    pub fn signals(&self, block: usize) -> Signals {
        let v = self.interp.values();
        let BlockKind::Pid { input, measurement, enable, params } = &self.interp.model().blocks[block].kind else {
            return Signals::default();
        };
        let e = v[*input];
        let ds = match params.derivative_on {
            DerivativeOn::Error => e,
            DerivativeOn::Measurement => -measurement.map_or(0.0, |m| v[m]),
        };
        Signals { e, ds, enabled: enable.is_none_or(|en| v[en] != 0.0), out: v[block] }
    }
}

/// How a PID's accumulator is bounded.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// Conditional integration.
    Clamp,
    /// Back-calculation with 0 < kb·T < 2.
    BackCalc(f64),
    /// Back-calculation with kb·T outside (0, 2): no contraction.
    Diverging(f64),
    /// No anti-windup acts; why.
    Free(&'static str),
    /// Velocity form: the accumulator is the clamped output.
    Velocity,
}

/// One PID accumulator (a state field) and its derived bound, advanced step by step.
#[derive(Debug, Clone)]
pub struct Integrator {
    /// The state field's index.
    pub field: usize,
    /// The state field's name.
    pub name: String,
    /// The PID block.
    pub block: usize,
    p: PidParams,
    law: Law,
    lo: f64,
    hi: f64,
    ops: f64,
    /// In fixed point, the accumulator's worst-case quantisation error of one step (from the Q
    /// formats): the slack's per-step term in place of float32's N_ops·ε·S.
    quantum: Option<f64>,
    /// The bound's ends (signed; contain 0).
    jlo: f64,
    jhi: f64,
    /// Largest |e|, |ds|, |P|, |inc| over enabled steps, and Dm.
    e_max: f64,
    ds_max: f64,
    p_max: f64,
    inc_max: f64,
    dm: f64,
    prev_ds: f64,
    primed: bool,
    steps: usize,
    /// Some step drove towards a limit the block does not have.
    toward_missing: bool,
    /// (e, L, P) of the step that set the bound's larger end.
    at: Option<(f64, f64, f64)>,
    /// Largest measured |value|, and the least headroom (bound + slack − |value|).
    measured: f64,
    headroom: f64,
}

impl Integrator {
    /// Every PID accumulator among `prog`'s state fields: `…integ` (positional), `…uprev` (velocity).
    pub fn find(model: &Model, prog: &Program) -> Vec<Integrator> {
        let ops = float_ops(prog) as f64;
        prog.state
            .iter()
            .enumerate()
            .filter(|(_, f)| f.origin.kind == "pid")
            .filter_map(|(i, f)| {
                let BlockKind::Pid { params, .. } = &model.blocks.get(f.origin.block)?.kind else { return None };
                let acc = match params.form {
                    PidForm::Positional => f.name.ends_with("integ"),
                    PidForm::Velocity => f.name.ends_with("uprev"),
                };
                let mut it = acc.then(|| Integrator::new(i, &f.name, f.origin.block, params, ops))?;
                let place = crate::program::Place::State(i);
                it.quantum = prog.fixed.iter().find(|c| c.place == place).map(|c| c.error);
                Some(it)
            })
            .collect()
    }

    fn new(field: usize, name: &str, block: usize, p: &PidParams, ops: f64) -> Self {
        let limited = p.out_min.is_some() || p.out_max.is_some();
        let law = match (p.form, p.anti_windup) {
            (PidForm::Velocity, _) => Law::Velocity,
            _ if !limited => Law::Free("no output limits"),
            (_, AntiWindup::None) => Law::Free("no anti-windup"),
            (_, AntiWindup::Clamp) => Law::Clamp,
            (_, AntiWindup::BackCalculation { kb: 0.0 }) => Law::Free("back-calculation with kb = 0"),
            (_, AntiWindup::BackCalculation { kb }) => {
                let g = kb * p.sample_time;
                if g > 0.0 && g < 2.0 { Law::BackCalc(kb) } else { Law::Diverging(kb) }
            }
        };
        Integrator {
            field,
            name: name.to_string(),
            block,
            p: *p,
            law,
            lo: p.out_min.unwrap_or(f64::NEG_INFINITY),
            hi: p.out_max.unwrap_or(f64::INFINITY),
            ops,
            quantum: None,
            jlo: 0.0,
            jhi: 0.0,
            e_max: 0.0,
            ds_max: 0.0,
            p_max: 0.0,
            inc_max: 0.0,
            dm: 0.0,
            prev_ds: 0.0,
            primed: false,
            steps: 0,
            toward_missing: false,
            at: None,
            measured: 0.0,
            headroom: f64::INFINITY,
        }
    }

    fn limit_max(&self) -> f64 {
        [self.lo, self.hi].into_iter().filter(|l| l.is_finite()).map(f64::abs).fold(0.0, f64::max)
    }

    /// |ki·T|·e_max·N: the bound of no anti-windup.
    fn free(&self) -> f64 {
        (self.p.ki * self.p.sample_time).abs() * self.e_max * self.steps as f64
    }

    fn widen(&mut self, v: f64, at: (f64, f64, f64)) {
        if v.abs() > self.jlo.abs().max(self.jhi.abs()) {
            self.at = Some(at);
        }
        self.jlo = self.jlo.min(v);
        self.jhi = self.jhi.max(v);
    }

    /// Advances the derivation by one step of the reference.
    pub fn advance(&mut self, sig: Signals) {
        let p = self.p;
        let t = p.sample_time;
        self.steps += 1;
        if !sig.enabled {
            // Reset to 0 or held: inside the bound. The derivative history follows the signal.
            self.prev_ds = sig.ds;
            self.primed = false;
            return;
        }
        if !self.primed && p.bumpless {
            self.prev_ds = sig.ds;
        }
        self.primed = true;
        self.dm = self.dm.max((p.kd / t).abs() * (sig.ds - self.prev_ds).abs());
        self.prev_ds = sig.ds;
        let (pr, inc) = (p.kp * sig.e, p.ki * t * sig.e);
        self.e_max = self.e_max.max(sig.e.abs());
        self.ds_max = self.ds_max.max(sig.ds.abs());
        self.p_max = self.p_max.max(pr.abs());
        self.inc_max = self.inc_max.max(inc.abs());
        let w = match self.law {
            Law::Clamp => 0.0,
            Law::BackCalc(kb) if kb * t <= 1.0 => 1.0 / kb - t,
            Law::BackCalc(kb) => {
                let g = kb * t;
                let a = (1.0 - g).abs();
                let m = self.limit_max() + pr.abs() + self.dm;
                let b = (a * inc.abs() + g * m) / (1.0 - a);
                self.widen(b, (sig.e, f64::NAN, pr));
                self.widen(-b, (sig.e, f64::NAN, pr));
                return;
            }
            _ => return,
        };
        let back_calc = matches!(self.law, Law::BackCalc(_));
        let targets = if inc > 0.0 {
            vec![self.hi]
        } else if inc < 0.0 {
            vec![self.lo]
        } else if back_calc {
            vec![self.lo, self.hi]
        } else {
            vec![]
        };
        for l in targets {
            if !l.is_finite() {
                self.toward_missing = true;
                continue;
            }
            for d in [-self.dm, self.dm] {
                self.widen(l - pr - d + w * p.ki * sig.e, (sig.e, l, pr));
            }
        }
    }

    /// The derived bound on |accumulator| after the steps so far (without the slack).
    pub fn bound(&self) -> f64 {
        match self.law {
            Law::Velocity if self.lo.is_finite() && self.hi.is_finite() => self.limit_max(),
            Law::Velocity => {
                let (kp, kd_t) = (self.p.kp.abs(), (self.p.kd / self.p.sample_time).abs());
                self.limit_max() + 2.0 * kp * self.e_max + self.free() + 4.0 * kd_t * self.ds_max
            }
            Law::Free(_) | Law::Diverging(_) => self.free(),
            Law::Clamp | Law::BackCalc(_) => {
                let j = self.jlo.abs().max(self.jhi.abs());
                if self.toward_missing { j.max(self.free()) } else { j }
            }
        }
    }

    /// The float32 slack N_ops·ε·S·G; in fixed point, the quantisation error of one step times G.
    pub fn slack(&self) -> f64 {
        let s = self.limit_max() + self.p_max + self.inc_max + self.dm + self.bound();
        let n = self.steps.max(1) as f64;
        let g = match self.law {
            Law::Clamp => 1.0,
            Law::BackCalc(kb) => 1.0 / (1.0 - (1.0 - kb * self.p.sample_time).abs()),
            Law::Velocity if self.lo.is_finite() && self.hi.is_finite() => 1.0,
            Law::Free(_) | Law::Diverging(_) | Law::Velocity => n,
        };
        let g = if self.toward_missing { g.max(n) } else { g };
        match self.quantum {
            Some(q) => q * g,
            None => self.ops * EPS32 * s * g,
        }
    }

    /// Checks the code's accumulator `value` against the bound after the current step.
    pub fn check(&mut self, value: f64) -> bool {
        let allowed = self.bound() + self.slack();
        self.measured = self.measured.max(value.abs());
        self.headroom = self.headroom.min(allowed - value.abs());
        value.abs() <= allowed
    }

    /// The rule, with the hold's figures.
    pub fn rule(&self) -> String {
        let (kb_t, b) = (|kb: f64| kb * self.p.sample_time, self.bound());
        let hold = match self.at {
            Some((e, l, pr)) => format!("e = {}, L = {}, kp·e = {}, |D| ≤ {}", g(e), g(l), g(pr), g(self.dm)),
            None => format!("|e| ≤ {}, |D| ≤ {}", g(self.e_max), g(self.dm)),
        };
        let slack = match self.quantum {
            Some(q) => format!(
                "fixed-point slack q·G = {:.2e} (q = {q:.2e}, one step's quantisation error of I)",
                self.slack()
            ),
            None => format!("float32 slack N·ε·S·G = {:.2e} (N = {} ops)", self.slack(), self.ops),
        };
        let missing = if self.toward_missing {
            format!("; the error drove towards a missing limit: at least |ki·T|·e_max·N = {}", g(self.free()))
        } else {
            String::new()
        };
        let body = match self.law {
            Law::Clamp => format!(
                "clamp (conditional integration): an integrating step stops, or lands I where the output meets its limit (I = L − kp·e − D), so I stays between 0 and L − kp·e − D; hold: {hold}{missing}: |I| ≤ {}",
                g(b)
            ),
            Law::BackCalc(kb) if kb_t(kb) <= 1.0 => format!(
                "back-calculation, kb = {} /s (kb·T = {}): saturated, I ← (1 − kb·T)(I + ki·T·e) + kb·T·(L − kp·e − D), whose fixed point I* = L − kp·e − D + ki·e·(1/kb − T) it approaches monotonically from 0; hold: {hold}{missing}: |I| ≤ {}",
                g(kb),
                g(kb_t(kb)),
                g(b)
            ),
            Law::BackCalc(kb) => format!(
                "back-calculation, kb = {} /s (kb·T = {} > 1, alternating approach): |I| ≤ (|1 − kb·T|·|ki·T·e| + kb·T·(max|L| + |kp·e| + Dm))/(2 − kb·T) = {}",
                g(kb),
                g(kb_t(kb)),
                g(b)
            ),
            Law::Diverging(kb) => format!(
                "back-calculation with kb·T = {} outside (0, 2): saturated steps are no contraction (each overshoots the limit by (kb·T − 1) times the excess, and a large excess grows), so no fixed-point bound is derived; held to no anti-windup's |ki·T|·e_max·N = {}·{}·{} = {} as a yardstick",
                g(kb_t(kb)),
                g(self.p.ki * self.p.sample_time),
                g(self.e_max),
                self.steps,
                g(b)
            ),
            Law::Free(why) => format!(
                "{why}: I grows by ki·T·e per step, |I| ≤ |ki·T|·e_max·N = {}·{}·{} = {}",
                g(self.p.ki * self.p.sample_time),
                g(self.e_max),
                self.steps,
                g(b)
            ),
            Law::Velocity if self.lo.is_finite() && self.hi.is_finite() => format!(
                "velocity form: the accumulator is the clamped output u[k−1], within [out_min, out_max] = [{}, {}]: |u| ≤ {}",
                g(self.lo),
                g(self.hi),
                g(b)
            ),
            Law::Velocity => format!(
                "velocity form without both limits: telescoped, |u| ≤ max|L| + 2|kp|·e_max + |ki·T|·e_max·N + 4|kd/T|·ds_max = {}",
                g(b)
            ),
        };
        format!("{}: {body} (+ {slack})", self.name)
    }

    /// Periods after the reversal by which correct code is out of saturation (the derivation in
    /// the module doc), with its explanation; `Err` with the reason when none can be derived.
    /// `end` is the reference's last hold step, `rec` its first step at the reversed reading.
    pub fn unwind(&self, end: Signals, rec: Signals) -> Result<(usize, String), String> {
        let p = &self.p;
        let t = p.sample_time;
        if !rec.enabled {
            return Ok((0, "disabled at the reversed reading (output 0)".into()));
        }
        // At its own limit the output must come off it; otherwise (a limit it lacks, or a
        // chattering back-calculation) it moves linearly and must cross 0, by which time it has
        // left any saturation downstream.
        let (s, h) = if self.hi.is_finite() && end.out >= self.hi {
            (1.0, self.hi)
        } else if self.lo.is_finite() && end.out <= self.lo {
            (-1.0, -self.lo)
        } else if end.out == 0.0 {
            return Ok((0, "output 0 at the end of the hold".into()));
        } else if self.law == Law::Velocity {
            return Err("velocity form off its limits at the end of the hold".into());
        } else {
            (end.out.signum(), 0.0)
        };
        let at_limit = h != 0.0;
        let kick = s * p.kd / t * (rec.ds - end.ds);
        if self.law == Law::Velocity {
            let du = s * (p.kp * (rec.e - end.e) + p.ki * t * rec.e) + kick;
            return if du < 0.0 {
                Ok((0, format!("velocity form: the first reversed increment ({}) leaves the limit", g(s * du))))
            } else {
                Err("velocity form: the reversed increment does not point away from the limit".into())
            };
        }
        let alpha = p.derivative_filter.map_or(1.0, |tf| t / (tf + t));
        let residual = self.dm * (1.0 - alpha).powi(self.steps.min(i32::MAX as usize) as i32);
        let x0 = match self.law {
            Law::Free(_) | Law::Diverging(_) => self.free(),
            _ if s > 0.0 => self.jhi,
            _ => -self.jlo,
        };
        let x0 = if self.toward_missing { x0.max(self.free()) } else { x0 } + self.slack();
        let (pm, im) = (s * p.kp * rec.e, s * p.ki * t * rec.e);
        let theta = h - pm - im - kick.max(0.0) - residual;
        let past = if at_limit { "L − kp·e − ki·T·e" } else { "−kp·e − ki·T·e (the output crosses 0)" };
        let start = format!("from the bound's end I = {} with the reversed e = {}", g(s * x0), g(rec.e));
        if x0 < theta {
            return Ok((0, format!("{start}, out of saturation at once (kp·e + I + ki·T·e inside the limit)")));
        }
        if im >= 0.0 {
            return Err(format!("{start}: ki·T·e does not unwind the integrator"));
        }
        match self.law {
            Law::BackCalc(_) | Law::Diverging(_) if !at_limit => {
                let n = ((x0 - theta) / -im).floor() as usize + 1;
                Ok((
                    n,
                    format!(
                        "{start}, off its limits (back-calculation idle), I moves back by |ki·T·e| = {} per step; out once past {past} = {}: {n} periods",
                        g(-im),
                        g(s * theta)
                    ),
                ))
            }
            Law::Diverging(_) => {
                Err("back-calculation with kb·T outside (0, 2) is no contraction: no unwinding time".into())
            }
            Law::BackCalc(kb) => {
                let gain = kb * t;
                let a = (1.0 - gain).abs();
                let xs = h - pm + im * (1.0 - gain) / gain;
                // The kick and the residual filtered D enter I through kb·T·(u − unsat) and then
                // decay, by |1 − kb·T| and by 1 − α per step: their effect on I stays below this.
                let pert = (kick.abs() + residual) * gain * (1.0 / (1.0 - a)).min(1.0 / alpha);
                let margin = theta - pert - xs;
                if margin <= 0.0 {
                    return Err(format!("{start}: the derivative kick may hold it saturated"));
                }
                let d0 = (x0 - xs).abs();
                let n = if d0 <= margin {
                    0
                } else if a == 0.0 {
                    1
                } else {
                    ((d0 / margin).ln() / (1.0 / a).ln()).ceil() as usize
                };
                Ok((
                    n,
                    format!(
                        "{start}, I approaches {} by |1 − kb·T| = {} per step; out once |I − I*| < {}: {n} periods",
                        g(s * xs),
                        g(a),
                        g(margin)
                    ),
                ))
            }
            _ => {
                let n = ((x0 - theta) / -im).floor() as usize + 1;
                Ok((
                    n,
                    format!(
                        "{start}, I moves back by |ki·T·e| = {} per step; out once past {past} = {}: {n} periods",
                        g(-im),
                        g(s * theta)
                    ),
                ))
            }
        }
    }
}

/// A number in a rule: four significant digits.
fn g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() < 1e-3 {
        return format!("{v:.2e}");
    }
    let digits = (4 - 1 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Runs the saturation experiment on one code: the hold at `sat` (first of `sensors` readings;
/// the others 0), then the reversal to `back`; `rest` only names it. `recovery` is [`RECOVERY_S`]
/// in periods.
pub fn check(
    model: &Model,
    ctl: &mut SilController,
    code: &str,
    sensors: usize,
    (rest, sat, back): (i32, i32, i32),
    recovery: usize,
) -> (Property, Property) {
    let mut bounded = Property::new(PROPERTIES[4], code);
    let mut recovers = Property::new(PROPERTIES[5], code);
    let Some(mut reference) = Reference::new(model) else {
        return (bounded, recovers);
    };
    let mut integ = Integrator::find(model, ctl.program());
    let observable = ctl.state_bits().is_some();
    let mut counts = vec![0; sensors];
    counts[0] = sat;
    ctl.reset();
    reference.reset();
    let mut saturated = Actuation::OFF;
    for k in 0..=HOLD_STEPS {
        saturated = ctl.step(&counts);
        reference.step(&counts);
        let bits = ctl.state_bits();
        for it in &mut integ {
            it.advance(reference.signals(it.block));
            if let Some(bits) = &bits {
                let value = match ctl.program().state[it.field].ty {
                    crate::program::Scalar::Fixed(q) => q.real(bits[it.field] as i32),
                    _ => f64::from(f32::from_bits(bits[it.field])),
                };
                let ok = it.check(value);
                bounded.check(ok, "saturation hold", k);
            }
        }
    }
    let rules: Vec<String> = if integ.is_empty() {
        vec!["no PID accumulator in this code: nothing to bound".into()]
    } else if !observable {
        vec!["not checked: this code's state is not observable (firmware); `bound` is derived as for the cores".into()]
    } else {
        integ.iter().map(Integrator::rule).collect()
    };
    if let Some(tight) = integ.iter().filter(|_| observable).min_by(|a, b| a.headroom.total_cmp(&b.headroom)) {
        bounded.figure = Some(tight.measured);
        bounded.bound = Some(tight.bound());
    } else if let Some(first) = integ.first() {
        bounded.bound = Some(first.bound());
    }
    bounded.rule = Some(format!("hold of {} periods at reading {sat}; {}", HOLD_STEPS + 1, rules.join("; ")));

    // Recovery: the error reverses; correct code leaves saturation within the derived time.
    let ends: Vec<Signals> = integ.iter().map(|it| reference.signals(it.block)).collect();
    counts[0] = back;
    reference.step(&counts);
    let mut derived = 0;
    let mut notes = Vec::new();
    for (it, &end) in integ.iter().zip(&ends) {
        match it.unwind(end, reference.signals(it.block)) {
            Ok((n, why)) => {
                derived = derived.max(n + 1);
                notes.push(format!("{}: {why}", it.name));
            }
            Err(why) => notes.push(format!("{}: {why}; the fixed {RECOVERY_S} s applies", it.name)),
        }
    }
    let deadline = recovery.max(derived);
    let horizon = 4 * deadline;
    let recovered = (0..horizon).find(|_| ctl.step(&counts) != saturated);
    recovers.figure = recovered.map(|r| r as f64);
    recovers.bound = Some(deadline as f64);
    let to = if back == rest {
        format!("back at rest ({rest})")
    } else {
        format!("to {back}, the saturating reading mirrored about rest ({rest}): the error reverses")
    };
    let mut rule = format!(
        "after the hold the reading goes {to}; the outputs must leave their saturated value within max({RECOVERY_S} s, derived unwinding + 1 period) = {deadline} periods"
    );
    if !notes.is_empty() {
        rule += &format!("; {}", notes.join("; "));
    }
    recovers.rule = Some(rule);
    recovers.check(recovered.is_some_and(|r| r <= deadline), "after saturation", recovered.unwrap_or(horizon));
    (bounded, recovers)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pid(anti_windup: AntiWindup) -> PidParams {
        PidParams {
            form: PidForm::Positional,
            kp: 0.01,
            ki: 0.1,
            kd: 0.0,
            sample_time: 0.01,
            out_min: Some(-1.0),
            out_max: Some(1.0),
            anti_windup,
            derivative_filter: None,
            derivative_on: DerivativeOn::Error,
            on_disable: rip_model::ir::OnDisable::Reset,
            bumpless: true,
            live: [None; 3],
        }
    }

    fn hold(p: &PidParams, e: f64, n: usize) -> Integrator {
        let mut it = Integrator::new(0, "pid_integ", 0, p, 24.0);
        for _ in 0..n {
            it.advance(Signals { e, ds: e, enabled: true, out: 1.0 });
        }
        it
    }

    #[test]
    fn back_calculation_bound_is_the_fixed_point() {
        for kb in [0.5, 5.0, 10.0, 50.0, 100.0] {
            let it = hold(&pid(AntiWindup::BackCalculation { kb }), 91.0, 201);
            let fixed = 1.0 - 0.91 + 0.1 * 91.0 * (1.0 / kb - 0.01);
            assert!((it.bound() - fixed).abs() < 1e-12, "kb {kb}: {} vs {fixed}", it.bound());
            // The exact recursion from 0 stays within it and approaches it.
            let (mut i, a) = (0.0f64, 1.0 - kb * 0.01);
            for _ in 0..201 {
                let unsat: f64 = 0.91 + i + 0.091;
                i = i + 0.091 + kb * 0.01 * (unsat.clamp(-1.0, 1.0) - unsat);
                assert!(i <= fixed + 1e-12);
            }
            assert!((fixed - i) <= fixed * a.powi(201) + 1e-9);
        }
    }

    #[test]
    fn clamp_bound_is_the_limit_less_the_proportional_term() {
        let it = hold(&pid(AntiWindup::Clamp), 91.0, 201);
        assert!((it.bound() - 0.09).abs() < 1e-12);
        let none = hold(&pid(AntiWindup::None), 91.0, 200);
        assert!((none.bound() - 0.001 * 91.0 * 200.0).abs() < 1e-9);
    }

    #[test]
    fn unwinding_times() {
        let p = pid(AntiWindup::Clamp);
        let it = hold(&p, 91.0, 201);
        let end = Signals { e: 91.0, ds: 91.0, enabled: true, out: 1.0 };
        let rec = Signals { e: -91.0, ds: -91.0, enabled: true, out: -1.0 };
        assert_eq!(it.unwind(end, rec).map(|r| r.0), Ok(0));
        // No anti-windup: 18.2 falls by 0.091 per step below 1 + 0.91 + 0.091.
        let none = hold(&pid(AntiWindup::None), 91.0, 200);
        let n = none.unwind(end, rec).expect("derived").0;
        assert!((178..=180).contains(&n), "{n}");
        // Weak back-calculation takes longer than RECOVERY_S, and the bound says so.
        let weak = hold(&pid(AntiWindup::BackCalculation { kb: 0.5 }), 91.0, 201);
        let n = weak.unwind(end, rec).expect("derived").0;
        assert!(n > 50 && n < 200, "{n}");
    }

    #[test]
    fn a_missing_limit_widens_the_bound_and_the_unwinding() {
        let mut p = pid(AntiWindup::Clamp);
        p.out_min = None;
        let mut it = Integrator::new(0, "pid_integ", 0, &p, 24.0);
        for _ in 0..201 {
            it.advance(Signals { e: -91.0, ds: -91.0, enabled: true, out: -1.0 });
        }
        assert!((it.bound() - 0.001 * 91.0 * 201.0).abs() < 1e-9, "{}", it.bound());
        let end = Signals { e: -91.0, ds: -91.0, enabled: true, out: -0.91 - 0.091 - 18.291 };
        let rec = Signals { e: 91.0, ds: 91.0, enabled: true, out: 0.0 };
        // 18.29 back by 0.091 per step until kp·e + I + ki·T·e crosses 0.
        let n = it.unwind(end, rec).expect("derived").0;
        assert!((189..=192).contains(&n), "{n}");
    }

    #[test]
    fn numbers_in_rules() {
        assert_eq!(g(0.909), "0.909");
        assert_eq!(g(18.2), "18.2");
        assert_eq!(g(1.0), "1");
        assert_eq!(g(123456.0), "123456");
        assert_eq!(g(3.63e-6), "3.63e-6");
    }
}
