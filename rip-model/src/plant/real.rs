//! The numbers the plant is written in: `f64` for one run, or a SIMD vector of `f64` holding one
//! run per lane ([`crate::sim::batch`]).
//!
//! The plant's formulas ([`super::trig`], [`super::furuta`], [`super::motor`], [`super::bridge`],
//! [`super::dynamics`], [`super::integrate`]) are written once, generic over [`Real`], so a lane
//! of the batch performs exactly the floating-point operations of the single run, in the same
//! order: plain `+ − × ÷` (no fused multiply–add, which Rust never forms on its own), and the few
//! helpers below, whose results are defined bit for bit (no "either zero" or "either NaN"
//! latitude). Branches become masks: `branch!` evaluates only the side that some lane needs, and
//! blends when lanes disagree, so a scalar `Real` still branches as before.

use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// 1.5·2⁵²: adding and subtracting it rounds an `f64` of magnitude below 2⁵¹ to an integer
/// (ties to even), exactly, with plain additions.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// A real number, or a vector of them operated on lane by lane.
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A per-lane boolean (`bool` for `f64`).
    type Mask: Copy
        + Debug
        + PartialEq
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Number of lanes.
    const LANES: usize;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane `i` is `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> f64;
    /// Sets lane `i` to `v`.
    fn set_lane(&mut self, i: usize, v: f64);
    /// Mask lane `i` is `f(i)`.
    fn mask_from_fn(f: impl FnMut(usize) -> bool) -> Self::Mask;
    /// Mask lane `i`.
    fn mask_lane(m: Self::Mask, i: usize) -> bool;
    /// Bit `i` set where lane `i` of `m` is true.
    fn bitmask(m: Self::Mask) -> u32;
    /// Every lane of `m` is true.
    #[inline(always)]
    fn all(m: Self::Mask) -> bool {
        Self::bitmask(m) == (1 << Self::LANES) - 1
    }
    /// Some lane of `m` is true.
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        Self::bitmask(m) != 0
    }
    /// Per lane: `t` where `m`, else `f`.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;

    /// `self < o` (false with NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self > o` (false with NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// `self <= o` (false with NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// `self >= o` (false with NaN).
    fn ge(self, o: Self) -> Self::Mask;
    /// `self == o` (false with NaN).
    fn eq(self, o: Self) -> Self::Mask;
    /// `self != o` (true with NaN).
    fn ne(self, o: Self) -> Self::Mask;
    /// `|self|`: the sign bit cleared.
    fn abs(self) -> Self;
    /// The magnitude of `self` with the sign bit of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// NaN lanes.
    fn is_nan(self) -> Self::Mask;
    /// Lanes neither NaN nor infinite.
    fn is_finite(self) -> Self::Mask;

    /// `f64::signum`: ±1 by the sign bit, NaN for NaN.
    #[inline(always)]
    fn signum(self) -> Self {
        Self::select(self.is_nan(), self, Self::splat(1.0).copysign(self))
    }

    /// The larger of `self` and `o`; `o` if `self` is NaN; `self` on a tie (so `max(−0, +0)`
    /// is −0). `f64::max` leaves the tie of signed zeros open; this does not.
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.lt(o) | self.is_nan(), o, self)
    }

    /// The smaller of `self` and `o`; `o` if `self` is NaN; `self` on a tie.
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self::select(o.lt(self) | self.is_nan(), o, self)
    }

    /// `f64::clamp` without its panic: below `lo` gives `lo`, then above `hi` gives `hi`; NaN
    /// stays NaN.
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let x = Self::select(self.lt(lo), lo, self);
        Self::select(x.gt(hi), hi, x)
    }

    /// `f64::round` (half away from zero, the sign kept, −0.3 → −0) for |self| < 2⁵¹, with
    /// additions only: round to nearest even by adding and subtracting 1.5·2⁵², then move the ties that went
    /// towards zero one further out. Larger magnitudes give an unspecified value. A vector type
    /// may replace this with its own instructions if they give these bits below 2⁵¹.
    #[inline(always)]
    fn round_small(self) -> Self {
        let even = (self + ROUNDER) - ROUNDER;
        let d = self - even; // exact: |d| ≤ 0.5
        let towards_zero = d.abs().eq(Self::splat(0.5)) & (d * self).gt(Self::splat(0.0));
        Self::select(towards_zero, even + d * 2.0, even).copysign(self)
    }
}

/// Values that can be chosen between lane by lane.
pub trait Blend<R: Real>: Sized {
    /// Per lane: `t` where `m`, else `f`.
    fn blend(m: R::Mask, t: Self, f: Self) -> Self;
}

impl<R: Real> Blend<R> for R {
    #[inline(always)]
    fn blend(m: R::Mask, t: Self, f: Self) -> Self {
        R::select(m, t, f)
    }
}

impl<R: Real, const N: usize> Blend<R> for [R; N] {
    #[inline(always)]
    fn blend(m: R::Mask, t: Self, f: Self) -> Self {
        std::array::from_fn(|i| R::select(m, t[i], f[i]))
    }
}

impl<R: Real, A: Blend<R>, B: Blend<R>> Blend<R> for (A, B) {
    #[inline(always)]
    fn blend(m: R::Mask, t: Self, f: Self) -> Self {
        (A::blend(m, t.0, f.0), B::blend(m, t.1, f.1))
    }
}

/// `if m { t } else { f }` per lane, for vectors of [`Real`] `R`: only the side that some lane
/// takes is evaluated, and the two are blended where lanes disagree. For `R = f64` it is a plain
/// `if`. A macro rather than a function taking closures, so that both sides are always compiled
/// in place (a closure called from several inlined copies of the plant stays a call).
macro_rules! branch {
    ($R:ty, $m:expr, $t:expr, $f:expr $(,)?) => {{
        let m = $m;
        let bits = <$R as $crate::plant::real::Real>::bitmask(m);
        let t = if bits != 0 { Some($t) } else { None };
        let f = if bits == (1 << <$R as $crate::plant::real::Real>::LANES) - 1 { None } else { Some($f) };
        match (t, f) {
            (Some(t), Some(f)) => $crate::plant::real::Blend::<$R>::blend(m, t, f),
            (Some(v), None) | (None, Some(v)) => v,
            (None, None) => unreachable!("a mask is all true, or some lane is false"),
        }
    }};
}
pub(crate) use branch;

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _i: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> bool {
        f(0)
    }
    #[inline(always)]
    fn mask_lane(m: bool, _i: usize) -> bool {
        m
    }
    #[inline(always)]
    fn bitmask(m: bool) -> u32 {
        u32::from(m)
    }
    #[inline(always)]
    fn select(m: bool, t: f64, f: f64) -> f64 {
        if m { t } else { f }
    }
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: f64) -> bool {
        self > o
    }
    #[inline(always)]
    fn le(self, o: f64) -> bool {
        self <= o
    }
    #[inline(always)]
    fn ge(self, o: f64) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq(self, o: f64) -> bool {
        self == o
    }
    #[inline(always)]
    fn ne(self, o: f64) -> bool {
        self != o
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: f64) -> f64 {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

/// [`Real`] for a `wide` vector of `f64`, whose masks are vectors of all-ones / all-zeros lanes.
macro_rules! wide_real {
    ($t:ty, $n:expr) => {
        impl Real for $t {
            type Mask = $t;
            const LANES: usize = $n;

            #[inline(always)]
            fn splat(v: f64) -> Self {
                <$t>::splat(v)
            }
            #[inline(always)]
            fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
                <$t>::new(std::array::from_fn(f))
            }
            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.as_array()[i]
            }
            #[inline(always)]
            fn set_lane(&mut self, i: usize, v: f64) {
                self.as_mut_array()[i] = v;
            }
            #[inline(always)]
            fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
                let on = f64::from_bits(u64::MAX);
                <$t>::new(std::array::from_fn(|i| if f(i) { on } else { 0.0 }))
            }
            #[inline(always)]
            fn mask_lane(m: Self, i: usize) -> bool {
                m.as_array()[i].to_bits() != 0
            }
            #[inline(always)]
            fn bitmask(m: Self) -> u32 {
                m.to_bitmask()
            }
            #[inline(always)]
            fn select(m: Self, t: Self, f: Self) -> Self {
                m.select(t, f)
            }
            #[inline(always)]
            fn lt(self, o: Self) -> Self {
                self.simd_lt(o)
            }
            #[inline(always)]
            fn gt(self, o: Self) -> Self {
                self.simd_gt(o)
            }
            #[inline(always)]
            fn le(self, o: Self) -> Self {
                self.simd_le(o)
            }
            #[inline(always)]
            fn ge(self, o: Self) -> Self {
                self.simd_ge(o)
            }
            #[inline(always)]
            fn eq(self, o: Self) -> Self {
                self.simd_eq(o)
            }
            #[inline(always)]
            fn ne(self, o: Self) -> Self {
                self.simd_ne(o)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                <$t>::copysign(self, sign)
            }
            #[inline(always)]
            fn is_nan(self) -> Self {
                <$t>::is_nan(self)
            }
            #[inline(always)]
            #[allow(clippy::eq_op)] // x − x on purpose
            fn is_finite(self) -> Self {
                // x − x is 0 exactly when x is finite (∞ − ∞ and NaN give NaN); two float
                // operations where `wide`'s integer test is slow without SSE4.1.
                (self - self).simd_eq(<$t>::splat(0.0))
            }
        }
    };
}

wide_real!(wide::f64x2, 2);
wide_real!(wide::f64x4, 4);
wide_real!(wide::f64x8, 8);

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use wide::f64x4;

    /// Awkward values: signed zeros, ties, the edges of the rounder, NaN, infinities.
    const SAMPLES: [f64; 22] = [
        0.0,
        -0.0,
        0.3,
        -0.3,
        0.5,
        -0.5,
        1.5,
        -1.5,
        2.5,
        -2.5,
        0.499_999_999_999_999_94,
        -0.499_999_999_999_999_94,
        1e-300,
        -5e-324,
        123_456.5,
        -123_456.5,
        1_048_575.7,
        2_251_799_813_685_247.5,
        -2_251_799_813_685_247.5,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn round_small_is_f64_round_below_2_pow_51() {
        for &v in SAMPLES.iter().filter(|v| v.abs() < 2f64.powi(51)) {
            assert!(same(v.round_small(), v.round()), "{v}: {} vs {}", v.round_small(), v.round());
        }
    }

    /// Every helper of lanes `V` gives, in every lane, the bits of the scalar helper; so does
    /// `V`'s arithmetic.
    pub(crate) fn agrees_with_the_scalar_helpers<V: Real>() {
        for &a in &SAMPLES {
            for &b in &SAMPLES {
                let (va, vb) = (V::splat(a), V::splat(b));
                // One lane of interest, the others holding other values.
                let k = V::LANES - 1;
                let (va, vb) =
                    (V::select(V::mask_from_fn(|i| i == k), va, vb), V::select(V::mask_from_fn(|i| i == k), vb, va));
                let lane = |v: V| v.lane(k);
                assert!(same(lane(Real::max(va, vb)), Real::max(a, b)), "max {a} {b}");
                assert!(same(lane(Real::min(va, vb)), Real::min(a, b)), "min {a} {b}");
                assert!(same(lane(va.copysign(vb)), a.copysign(b)), "copysign {a} {b}");
                assert!(same(lane(Real::signum(va)), a.signum()), "signum {a}");
                assert!(same(lane(va.abs()), a.abs()), "abs {a}");
                assert!(same(lane(-va), -a), "neg {a}");
                assert!(same(lane(va + vb), a + b) && same(lane(va - vb), a - b), "+- {a} {b}");
                assert!(same(lane(va * vb), a * b) && same(lane(va / vb), a / b), "*/ {a} {b}");
                assert!(same(lane(va * b), a * b) && same(lane(va / b), a / b), "*/ f64 {a} {b}");
                assert!(same(lane(Real::clamp(va, vb, V::splat(1.0))), Real::clamp(a, b, 1.0)), "clamp {a} {b}");
                let m = |m: V::Mask| V::mask_lane(m, k);
                assert_eq!(m(va.ne(vb)), a != b, "ne {a} {b}");
                assert_eq!(m(Real::eq(va, vb)), a == b, "eq {a} {b}");
                assert_eq!(m(va.le(vb)), a <= b, "le {a} {b}");
                assert_eq!(m(va.lt(vb)), a < b, "lt {a} {b}");
                assert_eq!(m(va.ge(vb)), a >= b, "ge {a} {b}");
                assert_eq!(m(va.gt(vb)), a > b, "gt {a} {b}");
                assert_eq!(m(va.lt(vb) | va.is_nan()), a < b || a.is_nan(), "| {a} {b}");
                assert_eq!(m(va.le(vb) & !va.is_nan()), a <= b, "& ! {a} {b}");
                assert_eq!(m(Real::is_finite(va)), a.is_finite(), "finite {a}");
                assert_eq!(V::bitmask(va.is_nan()) >> k & 1 == 1, a.is_nan(), "bitmask {a}");
                if a.abs() < 2f64.powi(51) || a.is_nan() {
                    assert!(same(lane(va.round_small()), a.round_small()), "round {a}");
                }
            }
        }
    }

    #[test]
    fn lanes_agree_with_the_scalar_helpers() {
        agrees_with_the_scalar_helpers::<f64x4>();
        agrees_with_the_scalar_helpers::<wide::f64x2>();
        // The tie of signed zeros is settled: the first argument.
        assert!(same(Real::max(-0.0, 0.0), -0.0) && same(Real::max(0.0, -0.0), 0.0));
        assert!(same(Real::max(f64::NAN, 1.0), 1.0) && same(Real::max(1.0, f64::NAN), 1.0));
    }

    #[test]
    fn branch_blends_only_when_lanes_disagree() {
        let m = f64x4::mask_from_fn(|i| i % 2 == 0);
        let mut calls = 0;
        let v: f64x4 = branch!(
            f64x4,
            m,
            {
                calls += 1;
                f64x4::splat(1.0)
            },
            f64x4::splat(2.0)
        );
        assert_eq!(v.to_array(), [1.0, 2.0, 1.0, 2.0]);
        assert_eq!(calls, 1);
        // A side no lane takes is not evaluated.
        let mut untaken = 0;
        let all = f64x4::mask_from_fn(|_| true);
        let w: f64x4 = branch!(f64x4, all, f64x4::splat(3.0), {
            untaken += 1;
            f64x4::splat(4.0)
        });
        assert_eq!(w.to_array(), [3.0; 4]);
        let (a, b): (f64, [f64; 2]) = branch!(
            f64,
            false,
            {
                untaken += 1;
                (0.0, [0.0; 2])
            },
            (1.0, [2.0, 3.0])
        );
        assert_eq!((a, b, untaken), (1.0, [2.0, 3.0], 0));
    }
}
