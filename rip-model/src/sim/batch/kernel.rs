//! The batch's substep in the instructions of each CPU.
//!
//! One generic loop ([`substeps`]: the plant's own [`integrate::substep`], then the finiteness
//! check) is compiled once per [`Kernel`]: for `wide`'s portable vector, and on x86-64 inside
//! functions that enable AVX2 (for a [`Pair`] of [`X4`]) or AVX-512 (for [`X8`]), which run only
//! on a CPU found to have those instructions. Every lane performs the scalar operations of the
//! single run in the same order (no fused multiply–add is ever formed), so every kernel gives the
//! same bits.

use crate::plant::dynamics::{Drive, Plant, STATE_LEN};
use crate::plant::integrate;
#[cfg(target_arch = "x86_64")]
use crate::plant::pair::Pair;
use crate::plant::real::Real;
#[cfg(target_arch = "x86_64")]
use crate::plant::x4::X4;
#[cfg(all(target_arch = "x86_64", rip_avx512))]
use crate::plant::x8::X8;
use crate::sim::batch::{BatchRun, BatchStats, Lanes, run_lanes};
use crate::sim::{SimError, Trace};

/// The instructions a batch's substep runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Eight lanes, one AVX-512 register per value: x86-64 with AVX-512F, when rip was built
    /// with Rust 1.89 or later.
    Avx512,
    /// Eight lanes, two AVX registers per value (two runs' chains in flight to hide
    /// latencies): x86-64 with AVX2.
    Avx2,
    /// Four lanes of `wide::f64x4` as compiled (two SSE2 halves on x86-64's baseline): any CPU.
    Portable,
}

impl Kernel {
    /// Every kernel, fastest first.
    pub const ALL: [Kernel; 3] = [Kernel::Avx512, Kernel::Avx2, Kernel::Portable];

    /// The fastest kernel this CPU runs: what [`super::simulate_batch`] uses.
    pub fn best() -> Kernel {
        Self::ALL.into_iter().find(|k| k.available()).unwrap_or(Kernel::Portable)
    }

    /// Whether this CPU (and this build) can run the kernel.
    pub fn available(self) -> bool {
        match self {
            Kernel::Avx512 => avx512::available(),
            Kernel::Avx2 => avx2::available(),
            Kernel::Portable => true,
        }
    }

    /// Runs per vector step.
    pub fn lanes(self) -> usize {
        match self {
            Kernel::Avx512 | Kernel::Avx2 => 8,
            Kernel::Portable => 4,
        }
    }

    /// `"avx512"`, `"avx2"` or `"portable"`.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Avx512 => "avx512",
            Kernel::Avx2 => "avx2",
            Kernel::Portable => "portable",
        }
    }
}

/// [`substeps`] for lanes `V`, compiled for some CPU.
pub(super) type Substeps<V> = fn(&Plant<V>, (V, V), &mut [V; STATE_LEN], V, &[Drive<V>; 3], u32, u32) -> (u32, u32);

/// Up to `n` substeps ([`integrate::substep`], arm stops `stops`) of every lane of `x`, stopping
/// early after one that leaves a lane of `busy` (bits) not finite. Returns the substeps taken and
/// the lanes of `busy` still finite after the last (bits).
#[inline(always)]
pub(super) fn substeps<V: Real>(
    plant: &Plant<V>,
    stops: (V, V),
    x: &mut [V; STATE_LEN],
    h: V,
    d: &[Drive<V>; 3],
    n: u32,
    busy: u32,
) -> (u32, u32) {
    let (mut taken, mut finite) = (0, busy);
    while taken < n && finite == busy {
        integrate::substep(plant, Some(stops), x, h, d);
        taken += 1;
        let ok = x.iter().fold(V::mask_from_fn(|_| true), |m, v| m & v.is_finite());
        finite = V::bitmask(ok) & busy;
    }
    (taken, finite)
}

/// The runs through `kernel`, or `None` if this CPU cannot run it.
pub(super) fn run(kernel: Kernel, runs: &mut [BatchRun<'_>]) -> Option<(Vec<Result<Trace, SimError>>, BatchStats)> {
    if !kernel.available() {
        return None;
    }
    Some(match kernel {
        Kernel::Avx512 => avx512::run(runs),
        Kernel::Avx2 => avx2::run(runs),
        Kernel::Portable => run_lanes::<Lanes>(runs, substeps::<Lanes>, kernel.name()),
    })
}

/// [`substeps`] for a [`Pair`] of [`X4`], compiled with AVX2.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;

    /// Eight lanes in two AVX registers.
    type V = Pair<X4>;

    pub(super) fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx2")
    }

    /// The runs in [`V`] lanes. Only called once [`available`].
    pub(super) fn run(runs: &mut [BatchRun<'_>]) -> (Vec<Result<Trace, SimError>>, BatchStats) {
        run_lanes::<V>(runs, substeps_avx2, Kernel::Avx2.name())
    }

    fn substeps_avx2(
        plant: &Plant<V>,
        stops: (V, V),
        x: &mut [V; STATE_LEN],
        h: V,
        d: &[Drive<V>; 3],
        n: u32,
        busy: u32,
    ) -> (u32, u32) {
        // SAFETY: handed out by `run` only, which is only called once the CPU has AVX2.
        unsafe { compiled(plant, stops, x, h, d, n, busy) }
    }

    /// The whole loop is `#[inline(always)]` down to the lane operations, so it is all compiled
    /// here, with AVX2.
    #[target_feature(enable = "avx,avx2")]
    unsafe fn compiled(
        plant: &Plant<V>,
        stops: (V, V),
        x: &mut [V; STATE_LEN],
        h: V,
        d: &[Drive<V>; 3],
        n: u32,
        busy: u32,
    ) -> (u32, u32) {
        substeps(plant, stops, x, h, d, n, busy)
    }
}

/// No AVX2 kernel off x86-64.
#[cfg(not(target_arch = "x86_64"))]
mod avx2 {
    use super::*;

    pub(super) fn available() -> bool {
        false
    }

    pub(super) fn run(_: &mut [BatchRun<'_>]) -> (Vec<Result<Trace, SimError>>, BatchStats) {
        unreachable!("never available")
    }
}

/// [`substeps`] for [`X8`], compiled with AVX-512.
#[cfg(all(target_arch = "x86_64", rip_avx512))]
mod avx512 {
    use super::*;

    pub(super) fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx512f")
    }

    /// The runs in [`X8`] lanes. Only called once [`available`].
    pub(super) fn run(runs: &mut [BatchRun<'_>]) -> (Vec<Result<Trace, SimError>>, BatchStats) {
        run_lanes::<X8>(runs, substeps_avx512, Kernel::Avx512.name())
    }

    fn substeps_avx512(
        plant: &Plant<X8>,
        stops: (X8, X8),
        x: &mut [X8; STATE_LEN],
        h: X8,
        d: &[Drive<X8>; 3],
        n: u32,
        busy: u32,
    ) -> (u32, u32) {
        // SAFETY: handed out by `run` only, which is only called once the CPU has AVX-512F.
        unsafe { compiled(plant, stops, x, h, d, n, busy) }
    }

    /// As the AVX2 kernel: all of the loop compiled here, with AVX-512.
    #[target_feature(enable = "avx,avx2,avx512f")]
    unsafe fn compiled(
        plant: &Plant<X8>,
        stops: (X8, X8),
        x: &mut [X8; STATE_LEN],
        h: X8,
        d: &[Drive<X8>; 3],
        n: u32,
        busy: u32,
    ) -> (u32, u32) {
        substeps(plant, stops, x, h, d, n, busy)
    }
}

/// No AVX-512 kernel off x86-64, or when built with Rust before 1.89 (see `build.rs`).
#[cfg(not(all(target_arch = "x86_64", rip_avx512)))]
mod avx512 {
    use super::*;

    pub(super) fn available() -> bool {
        false
    }

    pub(super) fn run(_: &mut [BatchRun<'_>]) -> (Vec<Result<Trace, SimError>>, BatchStats) {
        unreachable!("never available")
    }
}
