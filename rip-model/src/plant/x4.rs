//! Four `f64` lanes in one AVX register ([`X4`]), for the batch simulator's AVX2 kernel.
//!
//! Plain arrays left the compiler to find the vectors again, which it did poorly (lane-by-lane
//! compares and selects, shuffles between halves): every operation here is one AVX instruction on
//! the whole register, and masks are registers of all-ones or all-zeros lanes. Each lane still
//! performs exactly the scalar operation (IEEE add, subtract, multiply, divide, compare; sign-bit
//! logic), never a fused multiply–add, so the results are the same bits as `f64`.
//!
//! The instructions need a CPU with AVX: the type is private to the crate, and
//! [`crate::sim::batch::Kernel::Avx2`] only creates one after `is_x86_feature_detected!("avx2")`
//! (tests check the same before using it). Its operations are `#[inline(always)]` so that they
//! compile into that kernel, which enables the feature: they are single instructions there.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::plant::real::Real;

/// Four `f64` lanes: one AVX register.
#[derive(Clone, Copy)]
pub(crate) struct X4(__m256d);

/// A mask of four lanes: all ones (true) or all zeros (false) per lane, in an AVX register.
#[derive(Clone, Copy)]
pub(crate) struct M4(__m256d);

/// The sign bit of an `f64`.
const SIGN: f64 = -0.0;

impl X4 {
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        // SAFETY: `__m256d` is four `f64`, bit for bit.
        unsafe { std::mem::transmute(self.0) }
    }

    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        // SAFETY: as `to_array`.
        X4(unsafe { std::mem::transmute::<[f64; 4], __m256d>(a) })
    }

    #[inline(always)]
    fn cmp<const P: i32>(self, o: X4) -> M4 {
        // SAFETY: the CPU has AVX (see the module's documentation), as for every operation below.
        M4(unsafe { _mm256_cmp_pd::<P>(self.0, o.0) })
    }
}

impl M4 {
    #[inline(always)]
    fn to_bits(self) -> [u64; 4] {
        // SAFETY: `__m256d` is four 64-bit lanes, bit for bit.
        unsafe { std::mem::transmute(self.0) }
    }
}

impl std::fmt::Debug for X4 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("X4").field(&self.to_array()).finish()
    }
}

impl PartialEq for X4 {
    fn eq(&self, o: &X4) -> bool {
        self.to_array() == o.to_array()
    }
}

impl std::fmt::Debug for M4 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("M4").field(&self.to_bits().map(|b| b != 0)).finish()
    }
}

impl PartialEq for M4 {
    fn eq(&self, o: &M4) -> bool {
        self.to_bits() == o.to_bits()
    }
}

macro_rules! binary {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for X4 {
            type Output = X4;
            #[inline(always)]
            fn $f(self, o: X4) -> X4 {
                // SAFETY: see the module's documentation.
                X4(unsafe { $intr(self.0, o.0) })
            }
        }
        impl $tr<f64> for X4 {
            type Output = X4;
            #[inline(always)]
            fn $f(self, o: f64) -> X4 {
                self.$f(X4::splat(o))
            }
        }
    };
}

binary!(Add, add, _mm256_add_pd);
binary!(Sub, sub, _mm256_sub_pd);
binary!(Mul, mul, _mm256_mul_pd);
binary!(Div, div, _mm256_div_pd);

impl Neg for X4 {
    type Output = X4;
    #[inline(always)]
    fn neg(self) -> X4 {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(SIGN)) })
    }
}

impl BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        // SAFETY: see the module's documentation.
        M4(unsafe { _mm256_and_pd(self.0, o.0) })
    }
}

impl BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        // SAFETY: see the module's documentation.
        M4(unsafe { _mm256_or_pd(self.0, o.0) })
    }
}

impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        // SAFETY: see the module's documentation.
        M4(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
    }
}

impl Real for X4 {
    type Mask = M4;
    const LANES: usize = 4;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_set1_pd(v) })
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        X4::from_array(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.to_array()[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        let mut a = self.to_array();
        a[i] = v;
        *self = X4::from_array(a);
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> M4 {
        let lanes: [u64; 4] = std::array::from_fn(|i| if f(i) { u64::MAX } else { 0 });
        // SAFETY: four 64-bit lanes are an `__m256d`, bit for bit.
        M4(unsafe { std::mem::transmute::<[u64; 4], __m256d>(lanes) })
    }
    #[inline(always)]
    fn mask_lane(m: M4, i: usize) -> bool {
        m.to_bits()[i] != 0
    }
    #[inline(always)]
    fn bitmask(m: M4) -> u32 {
        // SAFETY: see the module's documentation. The sign bits of an all-or-nothing mask.
        (unsafe { _mm256_movemask_pd(m.0) }) as u32
    }
    #[inline(always)]
    fn select(m: M4, t: X4, f: X4) -> X4 {
        // SAFETY: see the module's documentation. `blendv` takes `t` where the mask's sign is set.
        X4(unsafe { _mm256_blendv_pd(f.0, t.0, m.0) })
    }
    #[inline(always)]
    fn lt(self, o: X4) -> M4 {
        self.cmp::<_CMP_LT_OQ>(o)
    }
    #[inline(always)]
    fn gt(self, o: X4) -> M4 {
        self.cmp::<_CMP_GT_OQ>(o)
    }
    #[inline(always)]
    fn le(self, o: X4) -> M4 {
        self.cmp::<_CMP_LE_OQ>(o)
    }
    #[inline(always)]
    fn ge(self, o: X4) -> M4 {
        self.cmp::<_CMP_GE_OQ>(o)
    }
    #[inline(always)]
    fn eq(self, o: X4) -> M4 {
        self.cmp::<_CMP_EQ_OQ>(o)
    }
    #[inline(always)]
    fn ne(self, o: X4) -> M4 {
        // Unordered: true with NaN, as `!=`.
        self.cmp::<_CMP_NEQ_UQ>(o)
    }
    #[inline(always)]
    fn abs(self) -> X4 {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(SIGN), self.0) })
    }
    #[inline(always)]
    fn copysign(self, sign: X4) -> X4 {
        // SAFETY: see the module's documentation.
        X4(unsafe {
            let s = _mm256_set1_pd(SIGN);
            _mm256_or_pd(_mm256_andnot_pd(s, self.0), _mm256_and_pd(s, sign.0))
        })
    }
    #[inline(always)]
    fn is_nan(self) -> M4 {
        self.cmp::<_CMP_UNORD_Q>(self)
    }
    #[inline(always)]
    #[allow(clippy::eq_op)] // x − x on purpose
    fn is_finite(self) -> M4 {
        // As for the other vectors: x − x is 0 exactly when x is finite.
        (self - self).eq(X4::splat(0.0))
    }
    /// The bits of the generic `round_small` (half away from zero, the sign kept) for
    /// |self| < 2⁵¹, with a shorter chain of dependent instructions (it is on the sine's critical
    /// path): the hardware's round to nearest even, which is that rounding but at exact ties, and
    /// a predicted branch to fix the ties.
    #[inline(always)]
    fn round_small(self) -> X4 {
        // SAFETY: see the module's documentation.
        let even = X4(unsafe { _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0) });
        if Self::any((self - even).abs().eq(X4::splat(0.5))) { tie_away(self) } else { even }
    }
}

/// `round_small` where some lane is a tie: the magnitude truncated, one added where the
/// dropped fraction is at least ½ (`a − ⌊a⌋` is exact), the sign put back.
#[cold]
#[inline(never)]
fn tie_away(x: X4) -> X4 {
    let a = x.abs();
    // SAFETY: see the module's documentation.
    let t = X4(unsafe { _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(a.0) });
    X4::select((a - t).ge(X4::splat(0.5)), t + 1.0, t).copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_agree_with_the_scalar_helpers() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("skipped: this CPU has no AVX2");
            return;
        }
        crate::plant::real::tests::agrees_with_the_scalar_helpers::<X4>();
    }

    #[test]
    fn lanes_and_masks_round_trip() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut v = X4::from_fn(|i| i as f64 - 1.5);
        v.set_lane(2, -0.0);
        assert_eq!(v.to_array(), [-1.5, -0.5, -0.0, 1.5]);
        assert!(v.lane(2).is_sign_negative());
        let m = X4::mask_from_fn(|i| i % 3 == 0);
        assert_eq!(X4::bitmask(m), 0b1001);
        assert_eq!(X4::bitmask(!m), 0b0110);
        assert!((0..4).all(|i| X4::mask_lane(m, i) == (i % 3 == 0)));
        assert_eq!(X4::select(m, X4::splat(1.0), v).to_array(), [1.0, -0.5, -0.0, 1.0]);
        let (a, b) = (X4::mask_from_fn(|i| i < 2), X4::mask_from_fn(|i| i % 2 == 0));
        assert_eq!((X4::bitmask(a & b), X4::bitmask(a | b)), (0b0001, 0b0111));
    }
}
