//! The discrete PID: positional (paper eq. 31/34) and velocity form (eq. 36, corrected).

use super::saturate;
use crate::ir::{AntiWindup, DerivativeOn, OnDisable, PidForm, PidGain, PidParams};

/// What a PID remembers between steps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PidState {
    /// Positional: the integral term I. Velocity: the previous output u_{k−1}.
    acc: f64,
    /// The derivative signal one and two steps back (error, or −measurement).
    d1: f64,
    d2: f64,
    /// The error one step back (velocity form).
    e1: f64,
    /// The filtered derivative term (positional, with `derivative_filter`).
    dfilt: f64,
    /// False until the first enabled step after start or after a disable.
    primed: bool,
    /// The live gains in use, as the model file writes them, by [`PidGain`] index.
    pub(super) live: [Option<f64>; 3],
}

impl PidState {
    /// Power-on: empty histories, the live gains at their defaults.
    pub fn new(p: &PidParams) -> Self {
        PidState { live: p.live.map(|l| l.map(|l| l.default)), ..PidState::default() }
    }

    /// `p` with the live gains in use (SI: the value times its unit's scale).
    fn in_use(&self, p: &PidParams) -> PidParams {
        let mut q = *p;
        for g in PidGain::ALL {
            if let (Some(v), Some(l)) = (self.live[g as usize], p.live[g as usize]) {
                let si = v * l.scale;
                match g {
                    PidGain::Kp => q.kp = si,
                    PidGain::Ki => q.ki = si,
                    PidGain::Kd => q.kd = si,
                }
            }
        }
        q
    }

    /// One step with error `e`; `meas` is the measurement for derivative-on-measurement.
    pub fn step(&mut self, p: &PidParams, e: f64, meas: Option<f64>, enabled: bool) -> f64 {
        // Most PIDs have no live gain: then the compiled-in gains, without a copy.
        let q;
        let p = if self.live == [None; 3] {
            p
        } else {
            q = self.in_use(p);
            &q
        };
        let ds = match p.derivative_on {
            DerivativeOn::Error => e,
            DerivativeOn::Measurement => -meas.unwrap_or(0.0),
        };
        if !enabled {
            if p.on_disable == OnDisable::Reset {
                self.acc = 0.0;
            }
            self.dfilt = 0.0;
            self.primed = false;
            // The histories keep following the signal, so without bumpless transfer the first
            // enabled step differentiates from the last disabled sample.
            self.shift(e, ds);
            return 0.0;
        }
        if !self.primed && p.bumpless {
            // Start as if the signal had always been where it is now: no derivative kick.
            self.e1 = e;
            self.d1 = ds;
            self.d2 = ds;
        }
        self.primed = true;
        let t = p.sample_time;
        let u = match p.form {
            PidForm::Positional => {
                let prop = p.kp * e;
                let raw_d = p.kd * (ds - self.d1) / t;
                let deriv = match p.derivative_filter {
                    Some(tf) => self.dfilt + t / (tf + t) * (raw_d - self.dfilt),
                    None => raw_d,
                };
                let inc = p.ki * t * e;
                let unsat = prop + (self.acc + inc) + deriv;
                let u = saturate(unsat, p.out_min, p.out_max);
                match p.anti_windup {
                    AntiWindup::None => self.acc += inc,
                    AntiWindup::Clamp => {
                        let excess = unsat - u;
                        if excess * inc > 0.0 {
                            // Saturated, and integrating pushes further in: integrate only up to the
                            // limit, and never back past where the integral was.
                            if excess.abs() < inc.abs() {
                                self.acc += inc - excess;
                            }
                        } else {
                            self.acc += inc;
                        }
                    }
                    AntiWindup::BackCalculation { kb } => self.acc = self.acc + inc + kb * t * (u - unsat),
                }
                self.dfilt = deriv;
                u
            }
            PidForm::Velocity => {
                let du = p.kp * (e - self.e1) + p.ki * t * e + p.kd / t * (ds - 2.0 * self.d1 + self.d2);
                let u = saturate(self.acc + du, p.out_min, p.out_max);
                self.acc = u;
                u
            }
        };
        self.shift(e, ds);
        u
    }

    fn shift(&mut self, e: f64, ds: f64) {
        self.e1 = e;
        self.d2 = self.d1;
        self.d1 = ds;
    }
}
