//! The parameter block of the Rust core: `Params`, the bounds-checked `Controller::set_params`
//! returning a [`core::fmt::Display`] error, `Controller::params`, and the power-up calibration
//! at the top of the step. None of it is printed for a model without live parameters.

use super::doc;
use super::expr::{Printer, ident};
use crate::program::{Calibration, Program};
use proc_macro2::TokenStream;
use quote::quote;

/// `Params`, `ParamError` and the `Controller` methods, or nothing.
pub(super) fn items(prog: &Program) -> TokenStream {
    if prog.tunables.is_empty() {
        return TokenStream::new();
    }
    let fields = prog.tunables.iter().map(|t| {
        let name = ident(&t.name);
        let cal = match &t.calibration {
            Some((src, n)) => format!("; calibrated at power-up: the mean of {n} readings of {src}"),
            None => String::new(),
        };
        let d = doc(&format!(
            "{}: {}, default {}, used only within [{}, {}]{cal}.",
            t.source(&prog.file),
            t.unit,
            t.default,
            t.min,
            t.max
        ));
        quote! { #[doc = #d] pub #name: f32, }
    });
    let const_of = |t: &crate::program::Tunable, i: usize| ident(&prog.params[t.consts[i]].name);
    let defaults = prog.tunables.iter().map(|t| {
        let (name, d) = (ident(&t.name), const_of(t, 0));
        quote! { #name: #d, }
    });
    let reads = prog.tunables.iter().map(|t| {
        let (name, field) = (ident(&t.name), ident(&prog.state[t.state].name));
        quote! { #name: self.#field, }
    });
    let checks = prog.tunables.iter().map(|t| {
        let (name, field, min, max) =
            (ident(&t.name), ident(&prog.state[t.state].name), const_of(t, 1), const_of(t, 2));
        let text = &t.name;
        quote! {
            if params.#name >= #min && params.#name <= #max {
                self.#field = params.#name;
            } else if result.is_ok() {
                result = Err(ParamError { name: #text, value: params.#name, min: #min, max: #max });
            }
        }
    });
    quote! {
        /// The live parameters (`tunable` and calibrated constants, live pid gains), written with
        /// `Controller::set_params`; a value outside its bounds is not used.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct Params { #(#fields)* }

        impl Default for Params {
            /// The compile-time defaults.
            fn default() -> Self {
                Params { #(#defaults)* }
            }
        }

        /// A parameter value outside its bounds, which was not used.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct ParamError {
            /// The parameter.
            pub name: &'static str,
            /// The value written.
            pub value: f32,
            /// Its lower bound.
            pub min: f32,
            /// Its upper bound.
            pub max: f32,
        }

        impl core::fmt::Display for ParamError {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(
                    f,
                    "{} = {} is outside [{}, {}]; the value in use is unchanged",
                    self.name, self.value, self.min, self.max
                )
            }
        }

        impl Controller {
            /// Uses each value of `params` that lies within its bounds; the others keep the value
            /// in use.
            ///
            /// # Errors
            /// The first value outside its bounds.
            pub fn set_params(&mut self, params: &Params) -> Result<(), ParamError> {
                let mut result = Ok(());
                #(#checks)*
                result
            }

            /// The values in use: the defaults, a calibration's result, or the last values set.
            pub fn params(&self) -> Params {
                Params { #(#reads)* }
            }
        }
    }
}

/// The step's prologue: calibrate, and return the zeroed outputs, while readings are pending.
/// With `traced`, each group is preceded by a `__rip_trace!(cN);` marker.
pub(super) fn calibration(p: &Printer, c: &Calibration, traced: bool) -> TokenStream {
    let pending = p.expr(&c.pending);
    let groups = c.groups.iter().enumerate().map(|(i, g)| {
        let body = p.stmts(&g.stmts);
        let marker = traced.then(|| {
            let m = ident(&format!("c{i}"));
            quote! { __rip_trace!(#m); }
        });
        quote! { #marker #body }
    });
    let end = traced.then(|| quote! { __rip_trace!(end); });
    quote! {
        if #pending {
            #(#groups)*
            #end
            return out;
        }
    }
}
