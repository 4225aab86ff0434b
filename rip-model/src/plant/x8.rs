//! Eight `f64` lanes in one AVX-512 register ([`X8`]), for the batch simulator's AVX-512 kernel.
//!
//! Unlike [`super::x4`]'s plain arrays, whose lanes the compiler must find again (and, at eight
//! lanes, shuffles between registers to do so), every operation here is one AVX-512 instruction
//! on the whole register, and masks are mask registers. Each lane still performs exactly the
//! scalar operation (IEEE add, subtract, multiply, divide, compare; sign-bit logic), so the
//! results are the same bits as `f64`.
//!
//! The instructions need a CPU with AVX-512F: the type is private to the crate, and
//! [`crate::sim::batch::Kernel::Avx512`] only creates one after
//! `is_x86_feature_detected!("avx512f")`. Its operations are `#[inline(always)]` so that they
//! compile into that kernel, which enables the feature: they are single instructions there.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::plant::real::Real;

/// Eight `f64` lanes: one AVX-512 register.
#[derive(Clone, Copy)]
pub(crate) struct X8(__m512d);

/// A mask of eight lanes: bit `i` is lane `i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct M8(u8);

impl X8 {
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        // SAFETY: `__m512d` is eight `f64`, bit for bit.
        unsafe { std::mem::transmute(self.0) }
    }

    #[inline(always)]
    fn from_array(a: [f64; 8]) -> Self {
        // SAFETY: as `to_array`.
        X8(unsafe { std::mem::transmute::<[f64; 8], __m512d>(a) })
    }

    #[inline(always)]
    fn bits(self) -> __m512i {
        // SAFETY: a cast between register types (no instruction); the CPU has AVX-512F (see the
        // module's documentation), as for every operation below.
        unsafe { _mm512_castpd_si512(self.0) }
    }

    #[inline(always)]
    fn of_bits(b: __m512i) -> Self {
        // SAFETY: as `bits`.
        X8(unsafe { _mm512_castsi512_pd(b) })
    }

    #[inline(always)]
    fn cmp<const P: i32>(self, o: X8) -> M8 {
        // SAFETY: as `bits`.
        M8(unsafe { _mm512_cmp_pd_mask::<P>(self.0, o.0) })
    }
}

impl std::fmt::Debug for X8 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("X8").field(&self.to_array()).finish()
    }
}

impl PartialEq for X8 {
    fn eq(&self, o: &X8) -> bool {
        self.to_array() == o.to_array()
    }
}

macro_rules! binary {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for X8 {
            type Output = X8;
            #[inline(always)]
            fn $f(self, o: X8) -> X8 {
                // SAFETY: see the module's documentation.
                X8(unsafe { $intr(self.0, o.0) })
            }
        }
        impl $tr<f64> for X8 {
            type Output = X8;
            #[inline(always)]
            fn $f(self, o: f64) -> X8 {
                self.$f(X8::splat(o))
            }
        }
    };
}

binary!(Add, add, _mm512_add_pd);
binary!(Sub, sub, _mm512_sub_pd);
binary!(Mul, mul, _mm512_mul_pd);
binary!(Div, div, _mm512_div_pd);

const SIGN: i64 = i64::MIN;

impl Neg for X8 {
    type Output = X8;
    #[inline(always)]
    fn neg(self) -> X8 {
        // SAFETY: see the module's documentation.
        X8::of_bits(unsafe { _mm512_xor_si512(self.bits(), _mm512_set1_epi64(SIGN)) })
    }
}

impl BitAnd for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitand(self, o: M8) -> M8 {
        M8(self.0 & o.0)
    }
}

impl BitOr for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitor(self, o: M8) -> M8 {
        M8(self.0 | o.0)
    }
}

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(!self.0)
    }
}

impl Real for X8 {
    type Mask = M8;
    const LANES: usize = 8;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY: see the module's documentation.
        X8(unsafe { _mm512_set1_pd(v) })
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        X8::from_array(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.to_array()[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        let mut a = self.to_array();
        a[i] = v;
        *self = X8::from_array(a);
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> M8 {
        M8((0..8).fold(0, |m, i| m | (u8::from(f(i)) << i)))
    }
    #[inline(always)]
    fn mask_lane(m: M8, i: usize) -> bool {
        m.0 >> i & 1 != 0
    }
    #[inline(always)]
    fn bitmask(m: M8) -> u32 {
        u32::from(m.0)
    }
    #[inline(always)]
    fn select(m: M8, t: X8, f: X8) -> X8 {
        // SAFETY: see the module's documentation.
        X8(unsafe { _mm512_mask_blend_pd(m.0, f.0, t.0) })
    }
    #[inline(always)]
    fn lt(self, o: X8) -> M8 {
        self.cmp::<_CMP_LT_OQ>(o)
    }
    #[inline(always)]
    fn gt(self, o: X8) -> M8 {
        self.cmp::<_CMP_GT_OQ>(o)
    }
    #[inline(always)]
    fn le(self, o: X8) -> M8 {
        self.cmp::<_CMP_LE_OQ>(o)
    }
    #[inline(always)]
    fn ge(self, o: X8) -> M8 {
        self.cmp::<_CMP_GE_OQ>(o)
    }
    #[inline(always)]
    fn eq(self, o: X8) -> M8 {
        self.cmp::<_CMP_EQ_OQ>(o)
    }
    #[inline(always)]
    fn ne(self, o: X8) -> M8 {
        // Unordered: true with NaN, as `!=`.
        self.cmp::<_CMP_NEQ_UQ>(o)
    }
    #[inline(always)]
    fn abs(self) -> X8 {
        // SAFETY: see the module's documentation.
        X8::of_bits(unsafe { _mm512_andnot_si512(_mm512_set1_epi64(SIGN), self.bits()) })
    }
    #[inline(always)]
    fn copysign(self, sign: X8) -> X8 {
        // SAFETY: see the module's documentation.
        X8::of_bits(unsafe {
            let s = _mm512_set1_epi64(SIGN);
            _mm512_or_si512(_mm512_andnot_si512(s, self.bits()), _mm512_and_si512(s, sign.bits()))
        })
    }
    #[inline(always)]
    fn is_nan(self) -> M8 {
        self.cmp::<_CMP_UNORD_Q>(self)
    }
    #[inline(always)]
    #[allow(clippy::eq_op)] // x − x on purpose
    fn is_finite(self) -> M8 {
        // As for the other vectors: x − x is 0 exactly when x is finite.
        (self - self).eq(X8::splat(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_agree_with_the_scalar_helpers() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            eprintln!("skipped: this CPU has no AVX-512F");
            return;
        }
        crate::plant::real::tests::agrees_with_the_scalar_helpers::<X8>();
    }

    #[test]
    fn lanes_and_masks_round_trip() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            return;
        }
        let mut v = X8::from_fn(|i| i as f64 - 3.5);
        v.set_lane(6, -0.0);
        assert_eq!(v.to_array(), [-3.5, -2.5, -1.5, -0.5, 0.5, 1.5, -0.0, 3.5]);
        assert!(v.lane(6).is_sign_negative());
        let m = X8::mask_from_fn(|i| i % 3 == 0);
        assert_eq!(X8::bitmask(m), 0b0100_1001);
        assert!((0..8).all(|i| X8::mask_lane(m, i) == (i % 3 == 0)));
        assert_eq!(X8::select(m, X8::splat(1.0), v).to_array(), [1.0, -2.5, -1.5, 1.0, 0.5, 1.5, 1.0, 3.5]);
    }
}
