//! The physical plant: a Furuta pendulum driven by a DC motor through an H-bridge, read by sensors.
//!
//! The pipeline inside this module: [`params`] (what the plant is, SI, as elaboration of `[plant]`
//! produces it) → [`furuta`], [`motor`], [`bridge`], [`sensors`] (the parts) → [`dynamics`] (the
//! parts assembled into one ODE) → [`integrate`] (fixed-step RK4), all written over [`real::Real`] so
//! one run (`f64`) and a batch of runs in SIMD lanes share every formula. [`linearize`] gives the upright
//! linear model for analysis. The closed loop that runs a controller against the plant is
//! [`crate::sim`].

pub mod bridge;
pub mod dynamics;
pub mod furuta;
pub mod integrate;
pub mod linearize;
pub mod motor;
// Two vectors as one, for the AVX2 kernel (its only user).
#[cfg(target_arch = "x86_64")]
pub(crate) mod pair;
pub mod params;
pub mod real;
pub mod sensors;
pub mod trig;
// The AVX2 kernel's lanes: x86-64 only, used only once the CPU is found to have AVX2.
#[cfg(target_arch = "x86_64")]
pub(crate) mod x4;
// Compiled only with Rust 1.89 or later (`cfg(rip_avx512)`, see `build.rs`), which made its
// intrinsics stable.
#[cfg(all(target_arch = "x86_64", rip_avx512))]
#[clippy::msrv = "1.89"]
pub(crate) mod x8;

pub use bridge::{Actuation, BridgeOutput};
pub use dynamics::{Drive, Plant, State};
pub use integrate::NonFinite;
pub use linearize::{Linearization, linearize_upright, numerical_jacobian, open_loop_poles};
pub use params::*;

/// Test fixtures: the example models, elaborated, so that the examples are the one source of truth
/// for the paper's hardware.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::ir::Model;
    use crate::plant::PlantParams;
    use crate::source::SourceFile;

    /// `examples/paper-rip.toml`, elaborated.
    pub fn paper_model() -> Model {
        let text = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-rip.toml"));
        let checked = crate::check_source(SourceFile::new("examples/paper-rip.toml", text));
        checked.model.unwrap_or_else(|| panic!("paper-rip.toml must elaborate: {:?}", checked.diagnostics))
    }

    /// The paper's plant, from `examples/paper-rip.toml`.
    pub fn paper() -> PlantParams {
        paper_model().plant.expect("paper-rip.toml has a [plant]")
    }
}
