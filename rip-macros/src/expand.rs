//! The macros' expansions, as functions of `proc_macro2::TokenStream`.

use crate::dsl;
use proc_macro2::{Span, TokenStream, TokenTree};
use quote::quote_spanned;
use rip_model::diagnostic::Diagnostics;
use rip_model::ir::Model;
use rip_model::{Diagnostic, Severity, SourceFile};
use std::path::PathBuf;

/// `include_model!("path")`.
pub fn include_model(input: TokenStream) -> TokenStream {
    match load_file(input) {
        Ok((model, path)) => module(&model, Some(&path)),
        Err(e) => e,
    }
}

/// `controller! { … }`.
pub fn controller(input: TokenStream) -> TokenStream {
    match check_inline(input) {
        Ok(model) => module(&model, None),
        Err(e) => e,
    }
}

/// The generated module for a checked model: the Rust backend's `pub mod NAME { … }`, plus, for a
/// file, an `include_bytes!` of it so that cargo rebuilds when the model changes.
fn module(model: &Model, path: Option<&str>) -> TokenStream {
    match rip_codegen::rust_module(model) {
        Ok(body) => {
            let rebuild = path.map(|p| quote::quote! { const _: &[u8] = include_bytes!(#p); });
            quote::quote! { #body #rebuild }
        }
        Err(e) => compile_error(Span::call_site(), &format!("rip cannot generate Rust for this model: {e}")),
    }
}

/// Reads, checks and elaborates the file named by the macro's string literal.
pub fn load_file(input: TokenStream) -> Result<(Model, String), TokenStream> {
    let toks: Vec<TokenTree> = input.into_iter().collect();
    let (lit, span) = match toks.as_slice() {
        [TokenTree::Literal(l)] if l.to_string().starts_with('"') => (l.to_string(), l.span()),
        _ => return Err(compile_error(Span::call_site(), "expected one string literal: the model file's path")),
    };
    let rel = lit.trim_matches('"').to_string();
    // Test harnesses (trybuild) build in a scratch crate; they point us back at the real one.
    let base = std::env::var_os("RIP_MANIFEST_DIR_OVERRIDE")
        .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR"))
        .map(PathBuf::from)
        .unwrap_or_default();
    let path = base.join(&rel);
    let checked = match rip_model::check_file(&path) {
        Ok(c) => c,
        Err(e) => return Err(compile_error(span, &format!("cannot read the model: {e}"))),
    };
    let errors: Vec<&Diagnostic> = checked.diagnostics.iter().filter(|d| d.severity == Severity::Error).collect();
    match checked.model {
        Some(m) if errors.is_empty() => Ok((m, path.display().to_string())),
        _ => Err(errors.iter().map(|d| compile_error(span, &located(d, &checked.source, &rel))).collect()),
    }
}

/// Parses and elaborates an inline model.
pub fn check_inline(input: TokenStream) -> Result<Model, TokenStream> {
    let (root, spans) = dsl::parse(input).map_err(|e| compile_error(e.span, &e.message))?;
    let mut diags = Diagnostics::default();
    let line_of = |s: rip_model::span::Span| spans.get(s).start().line;
    let model = rip_model::elaborate::elaborate(&root, "controller!", &line_of, &mut diags);
    let errors: Vec<Diagnostic> = diags.into_sorted().into_iter().filter(|d| d.severity == Severity::Error).collect();
    match model {
        Some(m) if errors.is_empty() => Ok(m),
        _ => Err(errors
            .iter()
            .map(|d| compile_error(d.span.map_or_else(Span::call_site, |s| spans.get(s)), &message(d)))
            .collect()),
    }
}

/// `message: label` plus `help:` and `note:` lines, as one compile-error text.
fn message(d: &Diagnostic) -> String {
    let mut m = d.message.clone();
    if let Some(l) = &d.label {
        m.push_str(&format!(": {l}"));
    }
    for n in &d.notes {
        m.push_str(&format!("\n  = note: {n}"));
    }
    if let Some(h) = &d.help {
        m.push_str(&format!("\n  = help: {h}"));
    }
    m
}

/// A model-file diagnostic as `file:line:col: message`.
fn located(d: &Diagnostic, source: &SourceFile, rel: &str) -> String {
    match d.span {
        Some(s) => {
            let lc = source.line_col(s.start as usize);
            format!("{rel}:{}:{}: {}", lc.line, lc.column, message(d))
        }
        None => format!("{rel}: {}", message(d)),
    }
}

fn compile_error(span: Span, msg: &str) -> TokenStream {
    quote_spanned!(span=> ::core::compile_error!(#msg);)
}
