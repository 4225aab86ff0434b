//! The parts assembled into one ODE: Furuta mechanics + DC motor + bridge current limit +
//! stick–slip friction at the arm.
//!
//! State `x = [θ1, θ̇1, θ2, θ̇2, I]`. The motor current `I` is a true state only when the motor has
//! an inductance; otherwise it follows eq. 8 instantly, `x[4]` stays 0 and is ignored.

use crate::plant::bridge::limit_voltage;
use crate::plant::furuta::{Eom, Furuta};
use crate::plant::motor::{MotorModel, STICK_VELOCITY};
use crate::plant::params::PlantParams;
use crate::plant::real::{Real, branch};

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

/// What acts on the plant during one integration substep (one run's as `f64`, or one run's per
/// lane of a vector: see [`Real`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive<R: Real = f64> {
    /// Average bridge voltage (before the current limit), V; held over the control period.
    pub voltage: R,
    /// Disturbance torque on the arm, N·m.
    pub arm_torque: R,
    /// Disturbance torque on the pendulum, N·m.
    pub pendulum_torque: R,
    /// The arm is mechanically locked (a stalled motor fault): θ̇1 = θ̈1 = 0.
    pub arm_locked: R::Mask,
}

impl Default for Drive {
    fn default() -> Self {
        Self { voltage: 0.0, arm_torque: 0.0, pendulum_torque: 0.0, arm_locked: false }
    }
}

impl<R: Real> Drive<R> {
    /// One run's drive per lane: lane `i` is `lane(i)`.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a Drive) -> Self {
        Self {
            voltage: R::from_fn(|i| lane(i).voltage),
            arm_torque: R::from_fn(|i| lane(i).arm_torque),
            pendulum_torque: R::from_fn(|i| lane(i).pendulum_torque),
            arm_locked: R::mask_from_fn(|i| lane(i).arm_locked),
        }
    }
}

/// With the arm held: the friction torque that holding takes (given the motor torque and the
/// disturbances), and the accelerations `[0, θ̈2]`.
#[inline(always)]
fn hold<R: Real>(e: &Eom<R>, motor_torque: R, d: &Drive<R>) -> (R, [R; 2]) {
    let [acc2, tau_hold] = e.held_arm(d.pendulum_torque);
    (tau_hold - motor_torque - d.arm_torque, [R::splat(0.0), acc2])
}

/// The accelerations with friction torque `friction` on the arm.
#[inline(always)]
fn solve<R: Real>(e: &Eom<R>, tau_m: R, friction: R, d: &Drive<R>) -> [R; 2] {
    e.accelerations([tau_m + d.arm_torque + friction, d.pendulum_torque])
}

/// Near rest: held if friction can hold the arm, else breaking away against kinetic friction.
#[inline(always)]
fn near_rest<R: Real>(e: &Eom<R>, m: &MotorModel<R>, tau_m: R, d: &Drive<R>) -> [R; 2] {
    let (need, held) = hold(e, tau_m, d);
    let (stick, f) = m.near_rest(need);
    branch!(R, stick, held, solve(e, tau_m, f, d))
}

/// The assembled plant ODE (one run's as `f64`, or one run's per lane of a vector: see [`Real`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Plant<R: Real = f64> {
    furuta: Furuta<R>,
    motor: MotorModel<R>,
    /// The bridge's current limit, A.
    current_limit: R,
}

impl Plant {
    /// Builds the ODE from the parameters.
    pub fn new(p: &PlantParams) -> Self {
        Self { furuta: Furuta::new(p), motor: MotorModel::new(&p.motor), current_limit: p.bridge.current_limit }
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
}

impl<R: Real> Plant<R> {
    /// One run's plant per lane: lane `i` is `lane(i)`'s.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a Plant) -> Self {
        Self {
            furuta: Furuta::gather(|i| &lane(i).furuta),
            motor: MotorModel::gather(|i| &lane(i).motor),
            current_limit: R::from_fn(|i| lane(i).current_limit),
        }
    }

    /// The mechanical coefficients.
    pub fn furuta(&self) -> &Furuta<R> {
        &self.furuta
    }

    /// The motor constants.
    pub fn motor(&self) -> &MotorModel<R> {
        &self.motor
    }

    /// Motor current at state `x` under bridge voltage `voltage`, A: the state `x[4]` with
    /// inductance, else eq. 8 with the bridge's current limit applied.
    #[inline(always)]
    pub fn current(&self, x: &[R; STATE_LEN], voltage: R) -> R {
        let m = &self.motor;
        branch!(R, m.has_inductance, x[4], {
            let emf = m.back_emf(x[1]);
            let v = limit_voltage(self.current_limit, voltage, emf, m.resistance);
            (v - emf) / m.resistance
        })
    }

    /// `dx/dt` at state `x` under drive `d`.
    #[inline(always)]
    pub fn derivative(&self, x: &[R; STATE_LEN], d: &Drive<R>) -> [R; STATE_LEN] {
        let zero = R::splat(0.0);
        let m = &self.motor;
        let e = self.furuta.eom(&[x[0], x[1], x[2], x[3]]);
        let current = self.current(x, d.voltage);
        let tau_m = m.torque(current);
        let acc = branch!(R, d.arm_locked, hold(&e, tau_m, d).1, self.free_arm(&e, tau_m, x[1], d));
        let di = branch!(R, m.has_inductance, self.current_rate(x, d.voltage), zero);
        let arm_rate = R::select(d.arm_locked, zero, x[1]);
        [arm_rate, acc[0], x[3], acc[1], di]
    }

    /// Accelerations with the arm free to turn at rate `w1`: friction as the motor model says.
    #[inline(always)]
    fn free_arm(&self, e: &Eom<R>, tau_m: R, w1: R, d: &Drive<R>) -> [R; 2] {
        let m = &self.motor;
        branch!(
            R,
            m.has_friction,
            branch!(
                R,
                w1.abs().gt(R::splat(STICK_VELOCITY)),
                // Slipping: kinetic friction against the motion (without computing the holding
                // torque it does not need).
                solve(e, tau_m, m.kinetic(w1), d),
                near_rest(e, m, tau_m, d)
            ),
            solve(e, tau_m, R::splat(0.0), d)
        )
    }

    /// `dI/dt` with the inductance; at the bridge's limit, the current cannot grow further.
    #[inline(always)]
    fn current_rate(&self, x: &[R; STATE_LEN], voltage: R) -> R {
        let zero = R::splat(0.0);
        let r = self.motor.current_rate(voltage, x[4], x[1]);
        let lim = self.current_limit;
        let chopped = (x[4].ge(lim) & r.gt(zero)) | (x[4].le(-lim) & r.lt(zero));
        R::select(chopped, zero, r)
    }

    /// Projections after an RK4 substep from `before` to `x`: arm lock, current clamp, and the
    /// stick capture of [`crate::plant::motor`] (θ̇1 → 0 when the arm would stick and its rate is
    /// inside the stick band or changed sign).
    #[inline(always)]
    pub fn settle(&self, before: &[R; STATE_LEN], x: &mut [R; STATE_LEN], d: &Drive<R>) {
        let zero = R::splat(0.0);
        let m = &self.motor;
        let lim = self.current_limit;
        x[4] = R::select(m.has_inductance, x[4].clamp(-lim, lim), x[4]);
        let crossed = before[1].ne(zero) & before[1].signum().ne(x[1].signum());
        let inside = !(x[1].abs().gt(R::splat(STICK_VELOCITY)) & !crossed);
        let candidate = !d.arm_locked & m.has_friction & x[1].ne(zero) & inside;
        if R::any(candidate) {
            let mut rest = *x;
            rest[1] = zero;
            let e = self.furuta.eom(&[rest[0], zero, rest[2], rest[3]]);
            let tau_m = m.torque(self.current(&rest, d.voltage));
            let capture = candidate & hold(&e, tau_m, d).0.abs().le(m.breakaway);
            x[1] = R::select(capture, zero, x[1]);
        }
        x[1] = R::select(d.arm_locked, zero, x[1]);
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
