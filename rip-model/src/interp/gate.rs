//! The tolerance gate (the paper's ±10° window, Fig. 21).

use crate::ir::Rearm;

/// Whether the gate has tripped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GateState {
    tripped: bool,
}

impl GateState {
    /// One step with `e = u − center`; returns `armed`.
    ///
    /// Armed, it trips once |e| > limit. Tripped, `auto` re-arms once |e| < limit − hysteresis;
    /// `latch` stays tripped.
    pub fn step(&mut self, e: f64, limit: f64, hysteresis: f64, rearm: Rearm) -> bool {
        let m = e.abs();
        if !self.tripped {
            // A NaN trips the gate: a broken sensor never arms the drive.
            self.tripped = m.is_nan() || m > limit;
        } else if rearm == Rearm::Auto && m < limit - hysteresis {
            self.tripped = false;
        }
        !self.tripped
    }
}
