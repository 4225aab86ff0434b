//! Safety properties, checked on every step of every SIL run.
//!
//! | property | holds when |
//! |---|---|
//! | `directions_exclusive` | the two direction pins of a bridge are never driven at once |
//! | `off_when_tripped` | duty 0 and both pins low on every step where the tolerance gate is tripped (the gate as the reference interpreter computes it on the same counts: integer comparisons, exact in both) |
//! | `outputs_finite` | no float in the state or outputs is NaN or infinite (cores; the firmware's outputs are integer registers) |
//! | `compare_in_period` | every duty and every compare register lies within the PWM period |
//! | `integrator_bounded` | under a sustained saturating error (a 2 s hold), every PID accumulator stays, on every step, within the magnitude bound derived from its block's parameters and the hold's error e: clamp, that of L − kp·e − D (L the limit e drives towards, D the derivative term); back-calculation, that of the fixed point L − kp·e − D + ki·e·(1/kb − T); no anti-windup, ki·T·e_max·N after N steps; velocity form, the larger output limit; plus a stated float32 slack (derivations in [`super::windup`]) |
//! | `integrator_recovers` | after the hold the error reverses (the reading mirrored about rest), and the outputs leave their saturated value (full drive in the saturated direction) within max([`RECOVERY_S`], the unwinding time derived from the bound) |

use super::controller::BridgeState;
use serde::Serialize;

/// The recovery time after saturation, s: within it the outputs must leave their saturated value.
pub const RECOVERY_S: f64 = 0.5;

/// The property names, in report order.
pub const PROPERTIES: [&str; 6] = [
    "directions_exclusive",
    "off_when_tripped",
    "outputs_finite",
    "compare_in_period",
    "integrator_bounded",
    "integrator_recovers",
];

/// One property over a set of runs.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Property {
    /// Name, one of [`PROPERTIES`].
    pub name: &'static str,
    /// Which code.
    pub code: String,
    /// Steps checked.
    pub checked: usize,
    /// Steps where it failed.
    pub violations: usize,
    /// The first failure: `run @ step`.
    pub first: Option<String>,
    /// A measured figure (integrator: largest magnitude; recovery: periods).
    pub figure: Option<f64>,
    /// The derived bound the figure is held to (integrator: magnitude, without the float32 slack
    /// the rule states; recovery: periods allowed).
    pub bound: Option<f64>,
    /// How the bound was derived, with the figures it came from.
    pub rule: Option<String>,
    /// Verdict.
    pub pass: bool,
}

impl Property {
    /// An empty record.
    pub fn new(name: &'static str, code: &str) -> Self {
        Property {
            name,
            code: code.to_string(),
            checked: 0,
            violations: 0,
            first: None,
            figure: None,
            bound: None,
            rule: None,
            pass: true,
        }
    }

    /// Records one check.
    pub fn check(&mut self, ok: bool, run: &str, step: usize) {
        self.checked += 1;
        if !ok {
            self.violations += 1;
            self.pass = false;
            if self.first.is_none() {
                self.first = Some(format!("{run} @ step {step}"));
            }
        }
    }
}

/// The per-step properties of one code, accumulated over runs.
#[derive(Debug, Clone)]
pub struct StepChecks {
    /// `directions_exclusive`, `off_when_tripped`, `outputs_finite`, `compare_in_period`.
    pub props: [Property; 4],
}

impl StepChecks {
    /// Empty records for `code`.
    pub fn new(code: &str) -> Self {
        StepChecks { props: std::array::from_fn(|i| Property::new(PROPERTIES[i], code)) }
    }

    /// Checks one step: `tripped` is the reference's gate, `finite` whether every float is finite.
    pub fn step(&mut self, run: &str, k: usize, bridges: &[BridgeState], tripped: bool, finite: bool) {
        for b in bridges {
            self.props[0].check(!(b.a && b.b), run, k);
            self.props[1].check(!tripped || (b.duty == 0 && !b.a && !b.b), run, k);
            self.props[3].check(b.duty <= b.period && b.compares_in_range, run, k);
        }
        self.props[2].check(finite, run, k);
    }
}

/// True when no F32 field among `bits` (with their types) is NaN or infinite.
pub fn finite(bits: &[u32], fields: &[crate::program::Field]) -> bool {
    bits.iter().zip(fields).all(|(&b, f)| f.ty != crate::program::Scalar::F32 || f32::from_bits(b).is_finite())
}
