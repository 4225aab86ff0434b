//! The parts assembled into one ODE: Furuta mechanics + DC motor + bridge current limit +
//! stick–slip friction at the arm.
//!
//! State `x = [θ1, θ̇1, θ2, θ̇2, I]`. The motor current `I` is a true state only when the motor has
//! an inductance; otherwise it follows eq. 8 instantly, `x[4]` stays 0 and is ignored.

use crate::plant::furuta::{Eom, Furuta};
use crate::plant::motor::{Friction, MotorModel, STICK_VELOCITY};
use crate::plant::params::{Bridge, PlantParams};

/// Number of state variables.
pub const STATE_LEN: usize = 5;
/// The plant state `[θ1, θ̇1, θ2, θ̇2, I]` in rad, rad/s, A.
pub type State = [f64; STATE_LEN];
/// Human names of the state variables, by index, for error messages.
pub const STATE_NAMES: [&str; STATE_LEN] = [
    "theta1 (arm angle)",
    "theta1_dot (arm rate)",
    "theta2 (pendulum angle)",
    "theta2_dot (pendulum rate)",
    "motor current",
];

/// What acts on the plant during one integration substep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drive {
    /// Average bridge voltage (before the current limit), V; held over the control period.
    pub voltage: f64,
    /// Disturbance torque on the arm, N·m.
    pub arm_torque: f64,
    /// Disturbance torque on the pendulum, N·m.
    pub pendulum_torque: f64,
    /// The arm is mechanically locked (a stalled motor fault): θ̇1 = θ̈1 = 0.
    pub arm_locked: bool,
}

/// With the arm held: the friction torque that holding takes (given the motor torque and the
/// disturbances), and the accelerations `[0, θ̈2]`.
fn hold(e: &Eom, motor_torque: f64, d: &Drive) -> (f64, [f64; 2]) {
    let [acc2, tau_hold] = e.held_arm(d.pendulum_torque);
    (tau_hold - motor_torque - d.arm_torque, [0.0, acc2])
}

/// The assembled plant ODE.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    furuta: Furuta,
    motor: MotorModel,
    bridge: Bridge,
}

impl Plant {
    /// Builds the ODE from the parameters.
    pub fn new(p: &PlantParams) -> Self {
        Self { furuta: Furuta::new(p), motor: MotorModel::new(&p.motor), bridge: p.bridge.clone() }
    }

    /// The smooth part of the plant: no Coulomb/breakaway friction, no current limit, no
    /// inductance. This is what [`crate::plant::linearize`] linearises.
    pub fn smooth(p: &PlantParams) -> Self {
        let mut q = p.clone();
        q.motor.coulomb_friction = 0.0;
        q.motor.breakaway_torque = 0.0;
        q.motor.inductance = None;
        q.bridge.current_limit = f64::INFINITY;
        Self::new(&q)
    }

    /// The mechanical coefficients.
    pub fn furuta(&self) -> &Furuta {
        &self.furuta
    }

    /// The motor constants.
    pub fn motor(&self) -> &MotorModel {
        &self.motor
    }

    /// Motor current at state `x` under bridge voltage `voltage`, A: the state `x[4]` with
    /// inductance, else eq. 8 with the bridge's current limit applied.
    #[inline]
    pub fn current(&self, x: &State, voltage: f64) -> f64 {
        match self.motor.inductance {
            Some(_) => x[4],
            None => {
                let emf = self.motor.back_emf(x[1]);
                let v = self.bridge.limit_voltage(voltage, emf, self.motor.resistance);
                (v - emf) / self.motor.resistance
            }
        }
    }

    /// `dx/dt` at state `x` under drive `d`.
    #[inline]
    pub fn derivative(&self, x: &State, d: &Drive) -> State {
        let e = self.furuta.eom(&[x[0], x[1], x[2], x[3]]);
        let current = self.current(x, d.voltage);
        let tau_m = self.motor.torque(current);
        let solve = |friction: f64| e.accelerations([tau_m + d.arm_torque + friction, d.pendulum_torque]);
        let acc = if d.arm_locked {
            hold(&e, tau_m, d).1
        } else if self.motor.has_friction() {
            if x[1].abs() > STICK_VELOCITY {
                // Slipping: kinetic friction against the motion (what `friction` returns here,
                // without computing the holding torque it does not need).
                solve(-self.motor.coulomb.copysign(x[1]))
            } else {
                let (need, held) = hold(&e, tau_m, d);
                match self.motor.friction(x[1], need) {
                    Friction::Stick => held,
                    Friction::Torque(f) => solve(f),
                }
            }
        } else {
            solve(0.0)
        };
        let di = match self.motor.inductance {
            Some(l) => {
                let r = self.motor.current_rate(l, d.voltage, x[4], x[1]);
                // The bridge chops: at the limit, current cannot grow further.
                let lim = self.bridge.current_limit;
                if (x[4] >= lim && r > 0.0) || (x[4] <= -lim && r < 0.0) { 0.0 } else { r }
            }
            None => 0.0,
        };
        let arm_rate = if d.arm_locked { 0.0 } else { x[1] };
        [arm_rate, acc[0], x[3], acc[1], di]
    }

    /// Projections after an RK4 substep from `before` to `x`: arm lock, current clamp, and the
    /// stick capture of [`crate::plant::motor`] (θ̇1 → 0 when the arm would stick and its rate is
    /// inside the stick band or changed sign).
    pub fn settle(&self, before: &State, x: &mut State, d: &Drive) {
        if self.motor.inductance.is_some() {
            let lim = self.bridge.current_limit;
            x[4] = x[4].clamp(-lim, lim);
        }
        if d.arm_locked {
            x[1] = 0.0;
            return;
        }
        if !self.motor.has_friction() || x[1] == 0.0 {
            return;
        }
        let crossed = before[1] != 0.0 && before[1].signum() != x[1].signum();
        if x[1].abs() > STICK_VELOCITY && !crossed {
            return;
        }
        let mut rest = *x;
        rest[1] = 0.0;
        let e = self.furuta.eom(&[rest[0], 0.0, rest[2], rest[3]]);
        let tau_m = self.motor.torque(self.current(&rest, d.voltage));
        if hold(&e, tau_m, d).0.abs() <= self.motor.breakaway {
            x[1] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::integrate;

    fn stalled(inductance: Option<f64>) -> (Plant, PlantParams) {
        let mut p = crate::plant::fixtures::paper();
        p.motor.resistance = 2.0; // 24 V would drive 12 A: the 5 A limit must act
        p.motor.inductance = inductance;
        (Plant::new(&p), p)
    }

    #[test]
    fn current_limit_without_inductance() {
        let (plant, _) = stalled(None);
        let x = [0.0; STATE_LEN];
        assert_eq!(plant.current(&x, 24.0), 5.0);
        assert_eq!(plant.current(&x, -24.0), -5.0);
        assert_eq!(plant.current(&x, 4.0), 2.0);
    }

    #[test]
    fn current_limit_with_inductance() {
        let (plant, p) = stalled(Some(2e-3));
        let mut x = [0.0; STATE_LEN];
        let d = Drive { voltage: 24.0, arm_locked: true, ..Drive::default() };
        let mut peak: f64 = 0.0;
        for k in 0..200 {
            integrate::step(&plant, p.arm_stops, &mut x, k as f64 * 1e-4, 1e-4, &|_| d).unwrap();
            peak = peak.max(x[4]);
        }
        assert!(peak <= 5.0 && x[4] > 4.99, "peak {peak}, final {}", x[4]);
        // Below the limit it settles at V/R with time constant L/R = 1 ms.
        let d = Drive { voltage: 4.0, ..d };
        for k in 0..200 {
            integrate::step(&plant, p.arm_stops, &mut x, k as f64 * 1e-4, 1e-4, &|_| d).unwrap();
        }
        assert!((x[4] - 2.0).abs() < 1e-6, "{}", x[4]);
    }

    #[test]
    fn stuck_arm_sees_the_pendulum_reaction() {
        // Swinging hard enough, the pendulum's reaction breaks the arm loose with the motor off.
        let p = crate::plant::fixtures::paper();
        let plant = Plant::new(&p);
        let mut x = [0.0, 0.0, 0.0, 40.0, 0.0];
        let mut moved = false;
        for k in 0..500 {
            integrate::step(&plant, None, &mut x, k as f64 * 1e-3, 1e-3, &|_| Drive::default()).unwrap();
            moved |= x[0] != 0.0;
        }
        assert!(moved);
        // A gentle swing does not.
        let mut x = [0.0, 0.0, 0.0, 1.0, 0.0];
        for k in 0..500 {
            integrate::step(&plant, None, &mut x, k as f64 * 1e-3, 1e-3, &|_| Drive::default()).unwrap();
        }
        assert_eq!((x[0], x[1]), (0.0, 0.0));
    }
}
