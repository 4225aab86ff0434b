//! The DC motor of the paper's eq. 5–9, with a gear ratio, optional inductance, and Coulomb
//! friction with breakaway (stiction) at the arm.
//!
//! Electrical: `Ea = Kv·N·θ̇1`, `τ = N·Kt·I`; without inductance `I = (Va − Ea)/Ra` (eq. 8),
//! with inductance `dI/dt = (Va − Ra·I − Ea)/La`.
//!
//! Friction is a Karnopp-style stick–slip model, chosen because a fixed-step RK4 handles it
//! without event location:
//! - **slip** (`|θ̇1| > STICK_VELOCITY`): friction is `−sign(θ̇1)·coulomb_friction`;
//! - **near rest** (`|θ̇1| ≤ STICK_VELOCITY`): the caller computes the torque friction would have to
//!   supply to hold the arm (θ̈1 = 0, pendulum reaction included). If that is within
//!   `breakaway_torque`, the arm **sticks**: its acceleration is forced to 0. Otherwise it breaks
//!   away, with kinetic friction opposing the holding direction.
//!
//! Sticking alone would freeze a small residual velocity, so [`crate::plant::dynamics::Plant::settle`]
//! zeroes θ̇1 after each RK4 substep when the arm would stick and its velocity is inside the band or
//! changed sign during the substep (an inelastic capture). An arm exactly at rest under a
//! sub-breakaway torque therefore stays at exactly the same angle.

use crate::plant::params::Motor;
use crate::plant::real::Real;

/// Half-width of the velocity band in which the arm may stick, rad/s. Small against any motion
/// of interest (0.06 °/s); captures that jump across it are caught by the sign-change rule.
pub const STICK_VELOCITY: f64 = 1e-3;

/// What friction does at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Friction {
    /// The arm is held: its acceleration is zero and friction supplies whatever that takes.
    Stick,
    /// Friction applies this torque to the arm, N·m.
    Torque(f64),
}

/// Motor constants, flattened for the ODE's inner loop (one run's as `f64`, or one run's per
/// lane of a vector: see [`Real`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorModel<R: Real = f64> {
    /// Armature resistance, Ω.
    pub resistance: R,
    /// Whether the armature inductance is modelled (`[plant.motor] inductance`).
    pub has_inductance: R::Mask,
    /// Armature inductance, H, where [`MotorModel::has_inductance`]; 0 elsewhere.
    pub inductance: R,
    /// `N·Kt`, torque per ampere at the arm, N·m/A.
    pub torque_per_amp: R,
    /// `Kv·N`, back-EMF per arm rad/s, V·s/rad.
    pub emf_per_rad_s: R,
    /// Coulomb friction at the arm, N·m.
    pub coulomb: R,
    /// Breakaway friction at the arm, N·m.
    pub breakaway: R,
    /// Whether any Coulomb or breakaway friction is modelled (`coulomb > 0 || breakaway > 0`).
    pub has_friction: R::Mask,
}

impl MotorModel {
    /// Flattens the motor parameters (gear ratio folded into the constants).
    pub fn new(m: &Motor) -> Self {
        Self {
            resistance: m.resistance,
            has_inductance: m.inductance.is_some(),
            inductance: m.inductance.unwrap_or(0.0),
            torque_per_amp: m.gear_ratio * m.torque_constant,
            emf_per_rad_s: m.gear_ratio * m.back_emf_constant,
            coulomb: m.coulomb_friction,
            breakaway: m.breakaway_torque,
            has_friction: m.coulomb_friction > 0.0 || m.breakaway_torque > 0.0,
        }
    }

    /// Friction at arm rate `omega1`, given the torque `hold` that friction would have to supply
    /// to keep the arm's acceleration at zero (only consulted near rest).
    #[inline]
    pub fn friction(&self, omega1: f64, hold: f64) -> Friction {
        if omega1.abs() > STICK_VELOCITY {
            Friction::Torque(self.kinetic(omega1))
        } else {
            match self.near_rest(hold) {
                (true, _) => Friction::Stick,
                (false, f) => Friction::Torque(f),
            }
        }
    }
}

impl<R: Real> MotorModel<R> {
    /// One run's constants per lane: lane `i` is `lane(i)`'s.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a MotorModel) -> Self {
        let g = |f: fn(&MotorModel) -> f64| R::from_fn(|i| f(lane(i)));
        Self {
            resistance: g(|m| m.resistance),
            has_inductance: R::mask_from_fn(|i| lane(i).has_inductance),
            inductance: g(|m| m.inductance),
            torque_per_amp: g(|m| m.torque_per_amp),
            emf_per_rad_s: g(|m| m.emf_per_rad_s),
            coulomb: g(|m| m.coulomb),
            breakaway: g(|m| m.breakaway),
            has_friction: R::mask_from_fn(|i| lane(i).has_friction),
        }
    }

    /// Back-EMF at arm rate `omega1`, V.
    #[inline(always)]
    pub fn back_emf(&self, omega1: R) -> R {
        self.emf_per_rad_s * omega1
    }

    /// Steady-state armature current (eq. 8) under terminal voltage `va`, A.
    #[inline(always)]
    pub fn current(&self, va: R, omega1: R) -> R {
        (va - self.back_emf(omega1)) / self.resistance
    }

    /// `dI/dt` with the inductance, A/s.
    #[inline(always)]
    pub fn current_rate(&self, va: R, current: R, omega1: R) -> R {
        (va - self.resistance * current - self.back_emf(omega1)) / self.inductance
    }

    /// Torque at the arm from armature current `current`, N·m.
    #[inline(always)]
    pub fn torque(&self, current: R) -> R {
        self.torque_per_amp * current
    }

    /// Kinetic friction while slipping at arm rate `omega1`: against the motion, N·m.
    #[inline(always)]
    pub fn kinetic(&self, omega1: R) -> R {
        -self.coulomb.copysign(omega1)
    }

    /// Near rest, given the holding torque `hold`: whether the arm sticks, and otherwise the
    /// kinetic friction it breaks away against (opposing the holding direction), N·m.
    #[inline(always)]
    pub fn near_rest(&self, hold: R) -> (R::Mask, R) {
        (hold.abs().le(self.breakaway), self.coulomb.copysign(hold))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::dynamics::{Drive, Plant};
    use crate::plant::integrate;

    /// Holds `volts` on the paper motor for 2 s, arm and pendulum at rest (hanging), and returns
    /// the final arm angle.
    fn arm_angle_after(volts: f64) -> f64 {
        let p = crate::plant::fixtures::paper();
        let plant = Plant::new(&p);
        let mut x = [0.0; 5];
        let drive = Drive { voltage: volts, ..Drive::default() };
        for k in 0..2000 {
            integrate::step(&plant, None, &mut x, k as f64 * 1e-3, 1e-3, &|_| drive).unwrap();
        }
        x[0]
    }

    #[test]
    fn paper_motor_starts_turning_between_2v4_and_2v6() {
        // Paper §IV-B: "the motor turns from 2.5 V; below 2.5 V it does not".
        assert_eq!(arm_angle_after(2.4), 0.0, "2.4 V must not move the arm at all");
        assert_eq!(arm_angle_after(-2.4), 0.0);
        assert!(arm_angle_after(2.6) > 0.1, "2.6 V must turn the arm");
        assert!(arm_angle_after(-2.6) < -0.1);
    }

    #[test]
    fn a_coasting_arm_comes_to_rest_exactly() {
        // Spinning at 3 rad/s with the bridge braking (0 V): friction and back-EMF stop it, the
        // capture zeroes the residual rate, and it then stays put to the last bit.
        let p = crate::plant::fixtures::paper();
        let plant = Plant::new(&p);
        let mut x = [0.0, 3.0, 0.0, 0.0, 0.0];
        let step = |x: &mut [f64; 5], k: usize| {
            integrate::step(&plant, None, x, k as f64 * 1e-3, 1e-3, &|_| Drive::default()).unwrap()
        };
        for k in 0..1000 {
            step(&mut x, k);
        }
        assert_eq!(x[1], 0.0, "rate {}", x[1]);
        let rest = x[0];
        assert!(rest > 0.01);
        for k in 1000..3000 {
            step(&mut x, k);
        }
        assert_eq!((x[0], x[1]), (rest, 0.0));
    }

    #[test]
    fn friction_modes() {
        let m = MotorModel::new(&crate::plant::fixtures::paper().motor);
        assert_eq!(m.friction(0.0, 0.5 * m.breakaway), Friction::Stick);
        assert_eq!(m.friction(0.0, 2.0 * m.breakaway), Friction::Torque(m.coulomb));
        assert_eq!(m.friction(1.0, 0.0), Friction::Torque(-m.coulomb));
        assert_eq!(m.friction(-1.0, 0.0), Friction::Torque(m.coulomb));
    }
}
