//! `rip-macros`: write a rip model inside Rust, or include a model file, and get its checked
//! model at compile time.
//!
//! Both macros run the same pipeline as the `rip` command line after parsing — the same
//! elaborator, the same diagnostics — so a model means the same thing whichever way it is written.
//! This file stays thin: the work is in [`dsl`] and [`expand`], functions of
//! `proc_macro2::TokenStream` that are tested without a compiler.

mod dsl;
mod expand;

use proc_macro::TokenStream;

/// Includes a model file, resolved against `CARGO_MANIFEST_DIR`:
/// `rip_macros::include_model!("examples/paper-rip.toml")`.
///
/// A model error becomes a compile error carrying the model's `file:line:col` and message.
#[proc_macro]
pub fn include_model(input: TokenStream) -> TokenStream {
    expand::include_model(input.into()).into()
}

/// A model written inline, in the vocabulary of the TOML format:
///
/// ```
/// rip_macros::controller! {
///     model { name: balance, period: "10 ms" }
///     blocks {
///         pot: adc { channel: "ADCINA0" },
///         upright: constant { value: "2048 counts" },
///         error: sum { inputs: [upright, -pot] },
///         pid: pid { input: error, kp: 0.01, ki: 0.1, kd: 0.0005 },
///         motor: hbridge { input: pid },
///     }
/// }
///
/// let mut c = balance::Controller::new();
/// let out = c.step(&balance::Inputs { pot: 2100 });
/// assert!(out.motor_b && !out.motor_a);
/// ```
///
/// Errors point at the exact token: the misspelt kind, the bad unit.
#[proc_macro]
pub fn controller(input: TokenStream) -> TokenStream {
    expand::controller(input.into()).into()
}
