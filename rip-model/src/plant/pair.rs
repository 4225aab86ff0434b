//! Two vectors operated on as one of twice the lanes ([`Pair`]), for the batch simulator's AVX2
//! kernel: eight runs in flight in two AVX registers per value.
//!
//! An RK4 substep is one long chain of dependent operations (the stages follow each other; the
//! sine polynomial, the divisions): one vector of four lanes leaves the CPU waiting on latencies.
//! A pair issues the same operation on two independent vectors back to back, so each waits while
//! the other computes. Lane by lane nothing changes: each is the scalar operation, so the bits
//! are those of `f64`.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::plant::real::Real;

/// Lanes `0..n` in the first vector, `n..2n` in the second (`n = V::LANES`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pair<V>(pub V, pub V);

/// A mask of a [`Pair`]: one mask per half.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PairMask<M>(M, M);

macro_rules! binary {
    ($tr:ident, $f:ident) => {
        impl<V: Real> $tr for Pair<V> {
            type Output = Pair<V>;
            #[inline(always)]
            fn $f(self, o: Pair<V>) -> Pair<V> {
                Pair(self.0.$f(o.0), self.1.$f(o.1))
            }
        }
        impl<V: Real> $tr<f64> for Pair<V> {
            type Output = Pair<V>;
            #[inline(always)]
            fn $f(self, o: f64) -> Pair<V> {
                Pair(self.0.$f(o), self.1.$f(o))
            }
        }
    };
}

binary!(Add, add);
binary!(Sub, sub);
binary!(Mul, mul);
binary!(Div, div);

impl<V: Real> Neg for Pair<V> {
    type Output = Pair<V>;
    #[inline(always)]
    fn neg(self) -> Pair<V> {
        Pair(-self.0, -self.1)
    }
}

impl<M: BitAnd<Output = M>> BitAnd for PairMask<M> {
    type Output = PairMask<M>;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        PairMask(self.0 & o.0, self.1 & o.1)
    }
}

impl<M: BitOr<Output = M>> BitOr for PairMask<M> {
    type Output = PairMask<M>;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        PairMask(self.0 | o.0, self.1 | o.1)
    }
}

impl<M: Not<Output = M>> Not for PairMask<M> {
    type Output = PairMask<M>;
    #[inline(always)]
    fn not(self) -> Self {
        PairMask(!self.0, !self.1)
    }
}

/// A comparison or test of both halves.
macro_rules! test {
    ($f:ident) => {
        #[inline(always)]
        fn $f(self, o: Self) -> Self::Mask {
            PairMask(self.0.$f(o.0), self.1.$f(o.1))
        }
    };
}

impl<V: Real> Real for Pair<V> {
    type Mask = PairMask<V::Mask>;
    const LANES: usize = 2 * V::LANES;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Pair(V::splat(v), V::splat(v))
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let lo = V::from_fn(&mut f);
        Pair(lo, V::from_fn(|i| f(i + V::LANES)))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        if i < V::LANES { self.0.lane(i) } else { self.1.lane(i - V::LANES) }
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        if i < V::LANES { self.0.set_lane(i, v) } else { self.1.set_lane(i - V::LANES, v) }
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> Self::Mask {
        let lo = V::mask_from_fn(&mut f);
        PairMask(lo, V::mask_from_fn(|i| f(i + V::LANES)))
    }
    #[inline(always)]
    fn mask_lane(m: Self::Mask, i: usize) -> bool {
        if i < V::LANES { V::mask_lane(m.0, i) } else { V::mask_lane(m.1, i - V::LANES) }
    }
    #[inline(always)]
    fn bitmask(m: Self::Mask) -> u32 {
        V::bitmask(m.0) | V::bitmask(m.1) << V::LANES
    }
    #[inline(always)]
    fn select(m: Self::Mask, t: Self, f: Self) -> Self {
        Pair(V::select(m.0, t.0, f.0), V::select(m.1, t.1, f.1))
    }
    test!(lt);
    test!(gt);
    test!(le);
    test!(ge);
    test!(eq);
    test!(ne);
    #[inline(always)]
    fn abs(self) -> Self {
        Pair(self.0.abs(), self.1.abs())
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Pair(self.0.copysign(sign.0), self.1.copysign(sign.1))
    }
    #[inline(always)]
    fn is_nan(self) -> Self::Mask {
        PairMask(self.0.is_nan(), self.1.is_nan())
    }
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        PairMask(self.0.is_finite(), self.1.is_finite())
    }
    #[inline(always)]
    fn round_small(self) -> Self {
        // The halves' own, which may be faster than the generic one.
        Pair(self.0.round_small(), self.1.round_small())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wide::f64x4;

    #[test]
    fn lanes_agree_with_the_scalar_helpers() {
        crate::plant::real::tests::agrees_with_the_scalar_helpers::<Pair<f64x4>>();
        crate::plant::real::tests::agrees_with_the_scalar_helpers::<Pair<f64>>();
        if std::arch::is_x86_feature_detected!("avx2") {
            crate::plant::real::tests::agrees_with_the_scalar_helpers::<Pair<crate::plant::x4::X4>>();
        }
    }

    #[test]
    fn lanes_and_masks_are_numbered_across_the_halves() {
        type P = Pair<f64x4>;
        let mut v = P::from_fn(|i| i as f64);
        assert_eq!((v.0.to_array(), v.1.to_array()), ([0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 7.0]));
        v.set_lane(5, -1.0);
        v.set_lane(1, -2.0);
        assert_eq!((v.lane(5), v.lane(1), v.lane(6)), (-1.0, -2.0, 6.0));
        let m = P::mask_from_fn(|i| i % 3 == 0);
        assert_eq!(P::bitmask(m), 0b0100_1001);
        assert!((0..8).all(|i| P::mask_lane(m, i) == (i % 3 == 0)));
        assert!(!P::all(m) && P::any(m) && P::all(m | !m));
    }
}
