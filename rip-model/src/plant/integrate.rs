//! Fixed-step classical RK4, with the projections of [`Plant::settle`], optional inelastic arm
//! stops, and a check for non-finite state after every substep.
//!
//! Drives are functions of time so disturbances can switch inside a period; the bridge voltage is
//! held (zero-order hold) by the caller over each control period.

use std::fmt;

use crate::plant::dynamics::{Drive, Plant, STATE_LEN, STATE_NAMES, State};
use crate::plant::real::Real;

/// The state stopped being finite: where and when.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    /// Time at the end of the failing substep, s.
    pub time: f64,
    /// Index of the first non-finite state variable.
    pub index: usize,
    /// Its name (from [`STATE_NAMES`]).
    pub variable: &'static str,
    /// Its value (NaN or ±∞).
    pub value: f64,
}

impl fmt::Display for NonFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "plant state `{}` became {} at t = {:.6} s (the simulation blew up; check the plant \
             parameters for zero or negative masses, inertias, resistance or inductance)",
            self.variable, self.value, self.time
        )
    }
}

impl std::error::Error for NonFinite {}

#[inline(always)]
fn axpy<R: Real>(x: &[R; STATE_LEN], h: R, k: &[R; STATE_LEN]) -> [R; STATE_LEN] {
    let mut y = *x;
    for i in 0..STATE_LEN {
        y[i] = y[i] + h * k[i];
    }
    y
}

/// The drives of one RK4 step of length `h` from `t`: at its start, middle and end.
#[inline(always)]
pub fn stage_drives(t: f64, h: f64, drive: &impl Fn(f64) -> Drive) -> [Drive; 3] {
    [drive(t), drive(t + 0.5 * h), drive(t + h)]
}

/// One classical RK4 step of length `h` from `(t, x)`, without projections.
#[inline]
pub fn rk4(plant: &Plant, x: &State, t: f64, h: f64, drive: &impl Fn(f64) -> Drive) -> State {
    rk4_staged(plant, x, h, &stage_drives(t, h, drive))
}

/// One classical RK4 step of length `h` from `x` under the drives `d` of [`stage_drives`],
/// without projections; lane by lane.
#[inline(always)]
pub fn rk4_staged<R: Real>(plant: &Plant<R>, x: &[R; STATE_LEN], h: R, d: &[Drive<R>; 3]) -> [R; STATE_LEN] {
    let half = R::splat(0.5) * h;
    let k1 = plant.derivative(x, &d[0]);
    let k2 = plant.derivative(&axpy(x, half, &k1), &d[1]);
    let k3 = plant.derivative(&axpy(x, half, &k2), &d[1]);
    let k4 = plant.derivative(&axpy(x, h, &k3), &d[2]);
    let mut y = *x;
    for i in 0..STATE_LEN {
        y[i] = y[i] + h / 6.0 * (k1[i] + R::splat(2.0) * (k2[i] + k3[i]) + k4[i]);
    }
    y
}

/// One substep without the finiteness check, lane by lane: RK4, then stick capture / current
/// clamp / arm lock, then the arm stops `(min, max)` (inelastic: the angle is clamped and
/// velocity into the stop is zeroed). A lane without stops has `(−∞, +∞)`, which never acts.
#[inline(always)]
pub fn substep<R: Real>(plant: &Plant<R>, stops: Option<(R, R)>, x: &mut [R; STATE_LEN], h: R, d: &[Drive<R>; 3]) {
    let before = *x;
    *x = rk4_staged(plant, x, h, d);
    plant.settle(&before, x, &d[2]);
    if let Some((lo, hi)) = stops {
        let zero = R::splat(0.0);
        let below = x[0].lt(lo);
        let above = !below & x[0].gt(hi);
        x[0] = R::select(below, lo, R::select(above, hi, x[0]));
        x[1] = R::select(below, x[1].max(zero), R::select(above, x[1].min(zero), x[1]));
    }
}

/// [`NonFinite`] for the first state variable of `x` that is NaN or infinite at `time`.
///
/// # Errors
/// That [`NonFinite`].
#[inline]
pub fn check_finite(x: &State, time: f64) -> Result<(), NonFinite> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(NonFinite { time, index, variable: STATE_NAMES[index], value: x[index] }),
    }
}

/// One substep: RK4, then stick capture / current clamp / arm lock, then the arm stops
/// `(min, max)` (inelastic: the angle is clamped and velocity into the stop is zeroed), then the
/// finiteness check.
///
/// # Errors
/// [`NonFinite`] if any state variable is NaN or infinite after the substep.
pub fn step(
    plant: &Plant,
    stops: Option<(f64, f64)>,
    x: &mut State,
    t: f64,
    h: f64,
    drive: &impl Fn(f64) -> Drive,
) -> Result<(), NonFinite> {
    substep(plant, stops, x, h, &stage_drives(t, h, drive));
    check_finite(x, t + h)
}

/// RK4 over control periods: a plant, its arm stops, and the substep count.
#[derive(Debug, Clone, Copy)]
pub struct Integrator<'a> {
    /// The plant ODE.
    pub plant: &'a Plant,
    /// Inelastic arm stops `(min, max)`, rad, if any.
    pub stops: Option<(f64, f64)>,
    /// RK4 substeps per control period (at least 1).
    pub substeps: u32,
}

impl Integrator<'_> {
    /// Advances one control period `[t0, t0 + period)` with the bridge voltage `voltage` held
    /// (zero-order hold) and disturbance torques `disturbance(t) = [arm, pendulum]`.
    ///
    /// # Errors
    /// [`NonFinite`] from the first substep that blows up.
    pub fn advance(
        &self,
        x: &mut State,
        t0: f64,
        period: f64,
        voltage: f64,
        disturbance: &impl Fn(f64) -> [f64; 2],
    ) -> Result<(), NonFinite> {
        let n = self.substeps.max(1);
        let h = period / f64::from(n);
        let drive = |t: f64| {
            let [arm_torque, pendulum_torque] = disturbance(t);
            Drive { voltage, arm_torque, pendulum_torque, arm_locked: false }
        };
        for j in 0..n {
            step(self.plant, self.stops, x, t0 + f64::from(j) * h, h, &drive)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::params::PlantParams;
    use std::f64::consts::PI;

    /// The paper plant with every energy sink and source removed: no damping, no friction, no
    /// motor coupling (Kt = Kv = 0), and J2xx ≠ 0, l1 ≠ 0 so every inertia term is exercised.
    fn conservative() -> PlantParams {
        let mut p = crate::plant::fixtures::paper();
        p.arm.damping = 0.0;
        p.pendulum.damping = 0.0;
        p.arm.com = 0.04;
        p.pendulum.inertia[0] = 2e-4;
        p.motor.torque_constant = 0.0;
        p.motor.back_emf_constant = 0.0;
        p.motor.coulomb_friction = 0.0;
        p.motor.breakaway_torque = 0.0;
        p
    }

    /// Largest relative energy error over 10 s from a 30° tilt, integrating with step `h`.
    fn energy_drift(h: f64) -> f64 {
        let p = conservative();
        let plant = Plant::new(&p);
        let f = plant.furuta();
        let mut x: State = [0.0, 0.0, PI + 30f64.to_radians(), 0.0, 0.0];
        let e0 = f.energy(&[x[0], x[1], x[2], x[3]]);
        let n = (10.0 / h).round() as usize;
        let mut worst: f64 = 0.0;
        for k in 0..n {
            step(&plant, None, &mut x, k as f64 * h, h, &|_| Drive::default()).unwrap();
            let e = f.energy(&[x[0], x[1], x[2], x[3]]);
            worst = worst.max(((e - e0) / e0).abs());
        }
        worst
    }

    #[test]
    fn energy_is_conserved_to_fourth_order() {
        // Measured (max |ΔE/E0| over 10 s): h = 1e-4 s → 1.2e-13; 1 ms → 9.9e-10,
        // 0.5 ms → 6.2e-11, ratio 15.9. (At 4 ms vs 2 ms the ratio is 28: not yet asymptotic.)
        let fine = energy_drift(1e-4);
        assert!(fine < 1e-8, "relative energy drift {fine:e}");
        let coarse = energy_drift(1e-3);
        let half = energy_drift(5e-4);
        let ratio = coarse / half;
        assert!((10.0..22.0).contains(&ratio), "{coarse:e} / {half:e} = {ratio}");
        eprintln!(
            "energy drift over 10 s from 30°: h = 0.1 ms {fine:.2e}; 1 ms {coarse:.2e}; 0.5 ms {half:.2e}; ratio {ratio:.2}"
        );
    }

    #[test]
    fn arm_stops_are_inelastic() {
        let mut p = crate::plant::fixtures::paper();
        p.arm_stops = Some((-0.5, 0.5));
        let plant = Plant::new(&p);
        let it = Integrator { plant: &plant, stops: p.arm_stops, substeps: 10 };
        let mut x = [0.0; 5];
        for k in 0..1000 {
            it.advance(&mut x, k as f64 * 0.01, 0.01, 12.0, &|_| [0.0; 2]).unwrap();
            assert!(x[0] <= 0.5);
        }
        assert_eq!((x[0], x[1]), (0.5, 0.0));
    }

    #[test]
    fn blow_up_names_time_and_variable() {
        let mut p = crate::plant::fixtures::paper();
        p.motor.inductance = Some(0.0); // dI/dt = 0/0 on the first evaluation
        let plant = Plant::new(&p);
        let mut x = [0.0, 0.0, PI + 0.1, 0.0, 0.0];
        let it = Integrator { plant: &plant, stops: None, substeps: 10 };
        let err = it.advance(&mut x, 0.0, 0.01, 0.0, &|_| [0.0; 2]).unwrap_err();
        assert_eq!(err.time, 0.001);
        assert_eq!(err.variable, STATE_NAMES[err.index]);
        assert!(err.value.is_nan(), "{err}");
        assert!(err.to_string().contains("t = 0.001000 s"), "{err}");
    }
}
