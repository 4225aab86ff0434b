//! The H-bridge driver: a signed command to direction pins and a duty (the paper's Table I).

use crate::ir::HBridgeParams;

/// What the driver asks of the bridge in one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeOutput {
    /// Duty on the enable pin, 0 … 1.
    pub duty: f64,
    /// Pin a, forward (the paper's PWM1).
    pub a: bool,
    /// Pin b, reverse (the paper's PWM2).
    pub b: bool,
}

impl BridgeOutput {
    /// Nothing driven.
    pub const OFF: BridgeOutput = BridgeOutput { duty: 0.0, a: false, b: false };

    /// The commanded drive as a signed fraction of the supply, −1 … 1, before bridge losses.
    pub fn signed_duty(&self) -> f64 {
        match (self.a, self.b) {
            (true, false) => self.duty,
            (false, true) => -self.duty,
            _ => 0.0,
        }
    }
}

/// One step of the driver for command `u` (dimensionless, +1 = full forward).
///
/// m = |u|; off if disabled or m ≤ deadband; otherwise duty = min_duty + (max_duty − min_duty)·min(m, 1)
/// with a = (u > 0), b = (u < 0), so a and b are never both set.
pub fn drive(p: &HBridgeParams, u: f64, enabled: bool) -> BridgeOutput {
    let m = u.abs();
    // A NaN command (a broken sensor upstream) never drives the motor.
    if !enabled || m.is_nan() || m <= p.deadband {
        return BridgeOutput::OFF;
    }
    BridgeOutput { duty: p.min_duty + (p.max_duty - p.min_duty) * m.min(1.0), a: u > 0.0, b: u < 0.0 }
}
