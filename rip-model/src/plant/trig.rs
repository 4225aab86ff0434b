//! `sin` and `cos` of one angle together, for the plant's inner loop.
//!
//! `f64::sin_cos` calls the C library's `sin` and `cos` one after the other, and those two calls
//! are most of the cost of an RK4 step (four evaluations, one angle each). Here the angle is
//! reduced once, by a three-part Cody–Waite split of π/2, and both are evaluated with the
//! minimax polynomials of fdlibm's `__kernel_sin`/`__kernel_cos` on [−π/4, π/4]: within 1–2 ulp
//! of the library, and deterministic (plain `+`/`×`, no fused operations). Angles beyond
//! |x| = 2^19·π/2 (about 8e5 rad, far past anything a pendulum reaches) use the library.

#![allow(clippy::excessive_precision)] // fdlibm's constants, digit for digit as published

use crate::plant::real::Real;

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
// π/2 in 33-bit pieces (fdlibm's pio2_1, pio2_2, pio2_3): n·P1 and n·P2 are exact for n < 2^20.
const P1: f64 = 1.570_796_326_734_125_614_17;
const P2: f64 = 6.077_100_506_303_965_976_60e-11;
const P3: f64 = 2.022_266_248_711_166_455_80e-21;
const MEDIUM: f64 = 8.2e5;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// sin and cos of `x` on [−π/4, π/4] (fdlibm kernels, tail y = 0).
#[inline(always)]
fn kernel<R: Real>(x: R) -> (R, R) {
    let c = R::splat;
    let z = x * x;
    let s = x + x * z * (c(S1) + z * (c(S2) + z * (c(S3) + z * (c(S4) + z * (c(S5) + z * S6)))));
    let r = z * (c(C1) + z * (c(C2) + z * (c(C3) + z * (c(C4) + z * (c(C5) + z * C6)))));
    let hz = z * 0.5;
    let w = c(1.0) - hz;
    let cos = w + (((c(1.0) - w) - hz) + z * r);
    (s, cos)
}

/// `(sin x, cos x)`, lane by lane.
#[inline(always)]
pub fn sin_cos<R: Real>(x: R) -> (R, R) {
    let far = x.is_nan() | x.abs().ge(R::splat(MEDIUM));
    if R::all(far) {
        return library(x);
    }
    let n = (x * INV_PIO2).round_small();
    let y = ((x - n * P1) - n * P2) - n * P3;
    let (s, c) = kernel(y);
    // The quadrant n mod 4, in floats: ⌊n/4⌋ is n/4 − 3/8 rounded (no ties), all exact for
    // |n| < 2^20.
    let q = n - ((n * 0.25 - 0.375).round_small() * 4.0);
    let odd = q.eq(R::splat(1.0)) | q.eq(R::splat(3.0));
    let (a, b) = (R::select(odd, c, s), R::select(odd, s, c));
    let sin = R::select(q.ge(R::splat(2.0)), -a, a);
    let cos = R::select(q.eq(R::splat(1.0)) | q.eq(R::splat(2.0)), -b, b);
    if R::any(far) {
        let (ls, lc) = library(x);
        return (R::select(far, ls, sin), R::select(far, lc, cos));
    }
    (sin, cos)
}

/// The C library's `sin` and `cos`, lane by lane.
#[cold]
fn library<R: Real>(x: R) -> (R, R) {
    (R::from_fn(|i| x.lane(i).sin()), R::from_fn(|i| x.lane(i).cos()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_library_to_two_ulp() {
        // A deterministic sweep: small angles, the pendulum's range, and far out.
        let mut worst: f64 = 0.0;
        let mut x = -1.0e5_f64;
        let mut k = 0u64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        };
        while x < 1.0e5 {
            check(x);
            check(x * 1e-5);
            k += 1;
            x += 0.731_093_7 + (k % 7) as f64 * 1e-3;
        }
        for x in [0.0, -0.0, 1e-300, std::f64::consts::FRAC_PI_4, std::f64::consts::PI, 8.1e5, 9e5, 1e12] {
            check(x);
        }
        assert!(worst <= 2.0 * f64::EPSILON, "largest difference {worst:e}");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
