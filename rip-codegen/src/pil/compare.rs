//! PIL against SIL and MIL on the recorded inputs.
//!
//! - **SIL**: [`crate::eval::Machine`] runs the step program in f32 exactly as the compiled C;
//!   its outputs must equal the chip's, step for step (the Cortex-M4F's verdict).
//! - **MIL**: the f64 interpreter ([`rip_model::sim::ModelController`]) on the same counts. The
//!   chip's duty may differ by one PWM count (rounding to counts) plus 1e-4 (float32 against
//!   f64, the slack of the semantics tests); the direction may differ only where the
//!   interpreter's command is within 1e-4 of zero (f64 may cancel to exactly 0 where f32 leaves
//!   a residue, or the other way round), where float32 rounding can flip its sign; those steps
//!   are counted, and their duty is not compared. While MIL's gate is off, the chip must be off. This is the ATmega328P's verdict.

use super::{Record, actuation};
use crate::eval::Machine;
use crate::program::{Program, Value};
use rip_model::ir::Model;
use rip_model::sim::{Controller, ModelController};

/// Command magnitude below which float32 may flip the direction.
pub const NEAR_ZERO: f64 = 1e-4;
/// Float32 slack on the duty, beside one PWM count.
pub const DUTY_SLACK: f64 = 1e-4;

/// How far the chip's outputs are from SIL and MIL.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Deviation {
    /// Steps whose outputs differ from SIL in any field.
    pub sil_steps_differing: usize,
    /// The first such step.
    pub sil_first_step: Option<usize>,
    /// Largest difference of any output from SIL (duty in counts; pins 0/1).
    pub sil_max_output: i64,
    /// Largest |duty − MIL duty| (fraction of the period), outside near-zero steps.
    pub mil_max_duty: f64,
    /// The duty tolerance: one count plus [`DUTY_SLACK`].
    pub mil_duty_tolerance: f64,
    /// Steps whose direction differs from MIL though the command is not near zero.
    pub mil_direction_steps: usize,
    /// Steps where the gate is on and the command within [`NEAR_ZERO`] of zero (not compared).
    pub mil_near_zero_steps: usize,
    /// The first step outside the tolerance.
    pub mil_first_step: Option<usize>,
}

impl Deviation {
    /// True when every step is within the MIL tolerance.
    pub fn mil_within_tolerance(&self) -> bool {
        self.mil_first_step.is_none()
    }
}

fn as_i64(v: Value) -> i64 {
    match v {
        Value::Bool(b) => i64::from(b),
        Value::U16(n) => i64::from(n),
        Value::I32(n) | Value::Fixed(n, _) => i64::from(n),
        Value::F32(x) => x as i64,
    }
}

/// Replays `records` through SIL and MIL.
pub fn compare(model: &Model, prog: &Program, records: &[Record]) -> Result<Deviation, String> {
    let mut d = Deviation::default();
    let mut sil = Machine::new(prog);
    let mut mil = ModelController::new(model)?;
    mil.reset();
    let counts = prog.bridges.first().map_or(1.0, |b| match prog.params[b.period].value {
        Value::U16(n) => f64::from(n),
        _ => 1.0,
    });
    d.mil_duty_tolerance = 1.0 / counts + DUTY_SLACK;
    for (k, r) in records.iter().enumerate() {
        let expected: Vec<i64> = sil.step(&r.raw).iter().map(|&v| as_i64(v)).collect();
        let worst = expected.iter().zip(&r.outputs).map(|(a, b)| (a - b).abs()).max().unwrap_or(0);
        if worst != 0 {
            d.sil_steps_differing += 1;
            d.sil_first_step.get_or_insert(k);
        }
        d.sil_max_output = d.sil_max_output.max(worst);

        let m = mil.step(&r.counts);
        let probe = mil.probe();
        let command = probe.command.unwrap_or(0.0);
        let ours = actuation(prog, &r.outputs);
        let gated_off = probe.gate == Some(false);
        if !gated_off && command.abs() <= NEAR_ZERO {
            d.mil_near_zero_steps += 1;
            continue;
        }
        let mut bad = false;
        if (m.in1, m.in2) != (ours.in1, ours.in2) {
            d.mil_direction_steps += 1;
            bad = true;
        }
        let dev = (m.duty - ours.duty).abs();
        d.mil_max_duty = d.mil_max_duty.max(dev);
        if bad || dev > d.mil_duty_tolerance {
            d.mil_first_step.get_or_insert(k);
        }
    }
    Ok(d)
}
