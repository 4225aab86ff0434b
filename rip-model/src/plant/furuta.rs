//! The nonlinear Furuta pendulum of Cazzolato & Prime, "On the Dynamics of the Furuta Pendulum"
//! (J. Control Sci. Eng., 2011), with full inertia tensors and viscous joint damping.
//!
//! Mechanical state `[θ1, θ̇1, θ2, θ̇2]`, θ2 = 0 hanging down. The equations of motion are written
//! as `M(θ2)·[θ̈1, θ̈2]ᵀ + h(θ2, θ̇1, θ̇2) = [τ1, τ2]ᵀ` with
//!
//! ```text
//! M11 = J1zz + Jrotor + m1 l1² + m2 L1² + (J2yy + m2 l2²) sin²θ2 + J2xx cos²θ2
//! M12 = M21 = m2 L1 l2 cosθ2
//! M22 = J2zz + m2 l2²
//! h1  = −m2 L1 l2 sinθ2 θ̇2² + θ̇1 θ̇2 sin2θ2 (m2 l2² + J2yy − J2xx) + b1 θ̇1
//! h2  = −½ θ̇1² sin2θ2 (m2 l2² + J2yy − J2xx) + b2 θ̇2 + g m2 l2 sinθ2
//! ```

use crate::plant::params::PlantParams;
use crate::plant::real::Real;

/// The constant coefficients of the equations of motion, computed once from [`PlantParams`]
/// (one run's as `f64`, or one run's per lane of a vector: see [`Real`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Furuta<R: Real = f64> {
    /// `J1zz + Jrotor + m1 l1² + m2 L1²`: the arm's inertia about the motor axis, rotor included, kg·m².
    pub arm_inertia: R,
    /// `J2yy + m2 l2²`, kg·m² (multiplies sin²θ2 in M11).
    pub pend_yy: R,
    /// `J2xx`, kg·m² (multiplies cos²θ2 in M11).
    pub pend_xx: R,
    /// `m2 L1 l2`, kg·m²: the arm–pendulum coupling.
    pub coupling: R,
    /// `J2zz + m2 l2²`, kg·m²: the pendulum's inertia about its pivot.
    pub pend_inertia: R,
    /// `m2 l2² + J2yy − J2xx`, kg·m²: the gyroscopic/centrifugal coefficient.
    pub pend_diff: R,
    /// `g m2 l2`, N·m: the gravity torque amplitude.
    pub gravity_torque: R,
    /// Arm viscous damping b1, N·m·s/rad.
    pub b1: R,
    /// Pendulum viscous damping b2, N·m·s/rad.
    pub b2: R,
}

/// The equations of motion evaluated at one state: `M·q̈ + h = τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eom<R: Real = f64> {
    /// Mass matrix entry M11, kg·m².
    pub m11: R,
    /// Mass matrix entry M12 = M21, kg·m².
    pub m12: R,
    /// Mass matrix entry M22, kg·m².
    pub m22: R,
    /// Velocity, damping and gravity terms of the arm equation, N·m.
    pub h1: R,
    /// Velocity, damping and gravity terms of the pendulum equation, N·m.
    pub h2: R,
}

impl<R: Real> Eom<R> {
    /// Accelerations `[θ̈1, θ̈2]` under joint torques `tau = [τ1, τ2]`, by Cramer's rule on the
    /// 2×2 mass matrix (positive definite for physical parameters, so `det > 0`).
    #[inline(always)]
    pub fn accelerations(&self, tau: [R; 2]) -> [R; 2] {
        let r1 = tau[0] - self.h1;
        let r2 = tau[1] - self.h2;
        let inv_det = R::splat(1.0) / (self.m11 * self.m22 - self.m12 * self.m12);
        [(self.m22 * r1 - self.m12 * r2) * inv_det, (self.m11 * r2 - self.m12 * r1) * inv_det]
    }

    /// With the arm held (θ̈1 = 0): the pendulum's acceleration and the arm torque that holding
    /// takes, `[θ̈2, τ1_hold]`, given the pendulum torque `tau2`.
    #[inline(always)]
    pub fn held_arm(&self, tau2: R) -> [R; 2] {
        let acc2 = (tau2 - self.h2) / self.m22;
        [acc2, self.m12 * acc2 + self.h1]
    }
}

impl<R: Real> Furuta<R> {
    /// Mass matrix and bias terms at mechanical state `x = [θ1, θ̇1, θ2, θ̇2]`.
    #[inline(always)]
    pub fn eom(&self, x: &[R; 4]) -> Eom<R> {
        let (w1, th2, w2) = (x[1], x[2], x[3]);
        let (s, c) = crate::plant::trig::sin_cos(th2);
        let s2 = R::splat(2.0) * s * c; // sin 2θ2 without a second transcendental
        Eom {
            m11: self.arm_inertia + self.pend_yy * s * s + self.pend_xx * c * c,
            m12: self.coupling * c,
            m22: self.pend_inertia,
            h1: -self.coupling * s * w2 * w2 + w1 * w2 * s2 * self.pend_diff + self.b1 * w1,
            h2: R::splat(-0.5) * w1 * w1 * s2 * self.pend_diff + self.b2 * w2 + self.gravity_torque * s,
        }
    }

    /// One run's coefficients per lane: lane `i` is `lane(i)`'s.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a Furuta) -> Self {
        let g = |f: fn(&Furuta) -> f64| R::from_fn(|i| f(lane(i)));
        Self {
            arm_inertia: g(|f| f.arm_inertia),
            pend_yy: g(|f| f.pend_yy),
            pend_xx: g(|f| f.pend_xx),
            coupling: g(|f| f.coupling),
            pend_inertia: g(|f| f.pend_inertia),
            pend_diff: g(|f| f.pend_diff),
            gravity_torque: g(|f| f.gravity_torque),
            b1: g(|f| f.b1),
            b2: g(|f| f.b2),
        }
    }
}

impl Furuta {
    /// Coefficients from the plant parameters; the motor's rotor inertia adds to the arm's Jzz.
    pub fn new(p: &PlantParams) -> Self {
        let (a, b) = (&p.arm, &p.pendulum);
        let m2l2sq = b.mass * b.com * b.com;
        Self {
            arm_inertia: a.inertia[2] + p.motor.rotor_inertia + a.mass * a.com * a.com + b.mass * a.length * a.length,
            pend_yy: b.inertia[1] + m2l2sq,
            pend_xx: b.inertia[0],
            coupling: b.mass * a.length * b.com,
            pend_inertia: b.inertia[2] + m2l2sq,
            pend_diff: m2l2sq + b.inertia[1] - b.inertia[0],
            gravity_torque: p.gravity * b.mass * b.com,
            b1: a.damping,
            b2: b.damping,
        }
    }

    /// Time derivative of the mechanical state under arm torque `tau1` (from the motor) and
    /// disturbance torques `disturbance = [on the arm, on the pendulum]`.
    pub fn derivatives(&self, x: &[f64; 4], tau1: f64, disturbance: [f64; 2]) -> [f64; 4] {
        let acc = self.eom(x).accelerations([tau1 + disturbance[0], disturbance[1]]);
        [x[1], acc[0], x[3], acc[1]]
    }

    /// Total mechanical energy (kinetic + potential, zero hanging at rest), J.
    /// Constant in time when damping and applied torques are zero.
    pub fn energy(&self, x: &[f64; 4]) -> f64 {
        let (w1, th2, w2) = (x[1], x[2], x[3]);
        let (s, c) = crate::plant::trig::sin_cos(th2);
        let m11 = self.arm_inertia + self.pend_yy * s * s + self.pend_xx * c * c;
        0.5 * w1 * w1 * m11
            + 0.5 * w2 * w2 * self.pend_inertia
            + self.coupling * c * w1 * w2
            + self.gravity_torque * (1.0 - c)
    }

    /// Angular velocity change `[Δθ̇1, Δθ̇2]` caused by angular impulses `[on arm, on pendulum]`
    /// (N·m·s), applied instantaneously: `M·Δq̇ = impulse`.
    pub fn impulse_response(&self, theta2: f64, impulse: [f64; 2]) -> [f64; 2] {
        let mut e = self.eom(&[0.0, 0.0, theta2, 0.0]);
        (e.h1, e.h2) = (0.0, 0.0);
        e.accelerations(impulse)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanging_at_rest_is_an_equilibrium_and_upright_accelerates_away() {
        let f = Furuta::new(&crate::plant::fixtures::paper());
        assert_eq!(f.derivatives(&[0.0; 4], 0.0, [0.0; 2]), [0.0; 4]);
        // Tilted a little past upright towards +θ2, gravity pushes it further (+θ̈2).
        let d = f.derivatives(&[0.0, 0.0, std::f64::consts::PI + 0.01, 0.0], 0.0, [0.0; 2]);
        assert!(d[3] > 0.0, "{d:?}");
    }

    #[test]
    fn held_arm_torque_reproduces_zero_arm_acceleration() {
        let f = Furuta::new(&crate::plant::fixtures::paper());
        let e = f.eom(&[0.0, 0.3, 2.0, -1.5]);
        let [acc2, hold] = e.held_arm(0.01);
        let acc = e.accelerations([hold, 0.01]);
        assert!(acc[0].abs() < 1e-12 && (acc[1] - acc2).abs() < 1e-12, "{acc:?}");
    }
}
