//! Four `f64` lanes as a plain array, operated on lane by lane in loops that the compiler turns
//! into the widest vector instructions the *enclosing function* enables.
//!
//! `wide` chooses its instructions when it is compiled: in a portable x86-64 build its `f64x4` is
//! two SSE2 halves on every CPU. This type has no opinion, so the batch simulator compiles its
//! substep once more inside a function with AVX2 enabled, and calls that copy only on a CPU that
//! has it (see [`crate::sim::batch::Kernel`]). Each lane performs the scalar operation, so the
//! results are the same bits either way. (At eight lanes the compiler no longer finds the
//! vectors cleanly in such arrays: the AVX-512 kernel's `X8` is written in intrinsics.)

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::plant::real::Real;

/// Four `f64` lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct X4(pub [f64; 4]);

/// A mask of four lanes: all ones (true) or all zeros (false) per lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct M4(pub [u64; 4]);

#[inline(always)]
fn map(a: X4, f: impl Fn(f64) -> f64) -> X4 {
    X4([f(a.0[0]), f(a.0[1]), f(a.0[2]), f(a.0[3])])
}

#[inline(always)]
fn zip(a: X4, b: X4, f: impl Fn(f64, f64) -> f64) -> X4 {
    X4([f(a.0[0], b.0[0]), f(a.0[1], b.0[1]), f(a.0[2], b.0[2]), f(a.0[3], b.0[3])])
}

#[inline(always)]
fn test(a: X4, b: X4, f: impl Fn(f64, f64) -> bool) -> M4 {
    let m = |i: usize| if f(a.0[i], b.0[i]) { u64::MAX } else { 0 };
    M4([m(0), m(1), m(2), m(3)])
}

macro_rules! binary {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for X4 {
            type Output = X4;
            #[inline(always)]
            fn $f(self, o: X4) -> X4 {
                zip(self, o, |a, b| a $op b)
            }
        }
        impl $tr<f64> for X4 {
            type Output = X4;
            #[inline(always)]
            fn $f(self, o: f64) -> X4 {
                map(self, |a| a $op o)
            }
        }
    };
}

binary!(Add, add, +);
binary!(Sub, sub, -);
binary!(Mul, mul, *);
binary!(Div, div, /);

impl Neg for X4 {
    type Output = X4;
    #[inline(always)]
    fn neg(self) -> X4 {
        map(self, |a| -a)
    }
}

macro_rules! bits {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for M4 {
            type Output = M4;
            #[inline(always)]
            fn $f(self, o: M4) -> M4 {
                M4([self.0[0] $op o.0[0], self.0[1] $op o.0[1], self.0[2] $op o.0[2], self.0[3] $op o.0[3]])
            }
        }
    };
}

bits!(BitAnd, bitand, &);
bits!(BitOr, bitor, |);

impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4([!self.0[0], !self.0[1], !self.0[2], !self.0[3]])
    }
}

impl Real for X4 {
    type Mask = M4;
    const LANES: usize = 4;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        X4([v; 4])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        X4(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> M4 {
        M4(std::array::from_fn(|i| if f(i) { u64::MAX } else { 0 }))
    }
    #[inline(always)]
    fn mask_lane(m: M4, i: usize) -> bool {
        m.0[i] != 0
    }
    #[inline(always)]
    fn bitmask(m: M4) -> u32 {
        // The sign bits, packed: one `vmovmskpd` where AVX is on.
        let b = |i: usize| ((m.0[i] >> 63) as u32) << i;
        b(0) | b(1) | b(2) | b(3)
    }
    #[inline(always)]
    fn select(m: M4, t: X4, f: X4) -> X4 {
        let s = |i: usize| f64::from_bits((t.0[i].to_bits() & m.0[i]) | (f.0[i].to_bits() & !m.0[i]));
        X4([s(0), s(1), s(2), s(3)])
    }
    #[inline(always)]
    fn lt(self, o: X4) -> M4 {
        test(self, o, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(self, o: X4) -> M4 {
        test(self, o, |a, b| a > b)
    }
    #[inline(always)]
    fn le(self, o: X4) -> M4 {
        test(self, o, |a, b| a <= b)
    }
    #[inline(always)]
    fn ge(self, o: X4) -> M4 {
        test(self, o, |a, b| a >= b)
    }
    #[inline(always)]
    fn eq(self, o: X4) -> M4 {
        test(self, o, |a, b| a == b)
    }
    #[inline(always)]
    fn ne(self, o: X4) -> M4 {
        test(self, o, |a, b| a != b)
    }
    #[inline(always)]
    fn abs(self) -> X4 {
        map(self, f64::abs)
    }
    #[inline(always)]
    fn copysign(self, sign: X4) -> X4 {
        zip(self, sign, f64::copysign)
    }
    #[inline(always)]
    fn is_nan(self) -> M4 {
        test(self, self, |a, b| a != b)
    }
    #[inline(always)]
    #[allow(clippy::eq_op)] // x − x on purpose
    fn is_finite(self) -> M4 {
        // As for `wide`'s vectors: x − x is 0 exactly when x is finite.
        test(self - self, X4::splat(0.0), |a, b| a == b)
    }
}
