//! The inline DSL: Rust tokens → the same syntax tree the TOML front end builds.
//!
//! ```text
//! file    := section*
//! section := IDENT '{' table '}' | IDENT '[' ( '{' table '}' ),* ']'
//! table   := ( entry ),* ','?
//! entry   := KEY ':' value | KEY ':' IDENT '{' table '}'      (a block: `id: kind { … }`)
//! value   := literal | IDENT | ('+'|'-') IDENT | '-' number | '[' value,* ']' | '{' table '}'
//! ```
//! A bare identifier is a string (`input: error` ≡ `input = "error"`), so block ids and choices
//! read naturally. Spans are token indices; [`Spans`] maps them back to `proc_macro2::Span`s.

use proc_macro2::{Delimiter, Span, TokenStream, TokenTree};
use rip_model::span::Span as ModelSpan;
use rip_model::syntax::{Entry, Table, Value, ValueKind};

/// Token spans, indexed by the positions the syntax tree's spans hold.
#[derive(Default)]
pub struct Spans(Vec<Span>);

impl Spans {
    fn push(&mut self, s: Span) -> ModelSpan {
        self.0.push(s);
        let i = (self.0.len() - 1) as u32;
        ModelSpan { start: i, end: i + 1 }
    }

    /// The token span a model span starts at.
    pub fn get(&self, s: ModelSpan) -> Span {
        self.0.get(s.start as usize).copied().unwrap_or_else(Span::call_site)
    }
}

/// A DSL syntax error at a token.
pub struct Error {
    /// Where.
    pub span: Span,
    /// What was expected.
    pub message: String,
}

type Result<T> = std::result::Result<T, Error>;

fn err<T>(span: Span, message: impl Into<String>) -> Result<T> {
    Err(Error { span, message: message.into() })
}

/// Parses a whole `controller! { … }` body.
pub fn parse(tokens: TokenStream) -> Result<(Value, Spans)> {
    let mut spans = Spans::default();
    let whole = spans.push(Span::call_site());
    let toks: Vec<TokenTree> = tokens.into_iter().collect();
    let mut entries = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        let TokenTree::Ident(name) = &toks[i] else {
            return err(toks[i].span(), "expected a section name such as `model`, `target` or `blocks`");
        };
        let key_span = spans.push(name.span());
        let value = match toks.get(i + 1) {
            Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                let span = spans.push(g.span_open());
                Value { kind: ValueKind::Table(table(g.stream(), *name == "blocks", &mut spans)?), span }
            }
            Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Bracket => {
                let span = spans.push(g.span_open());
                Value { kind: ValueKind::Array(values(g.stream(), &mut spans)?), span }
            }
            other => {
                return err(
                    other.map_or(name.span(), TokenTree::span),
                    format!("expected `{{` after `{name}`: sections are written `{name} {{ … }}`"),
                );
            }
        };
        entries.push(Entry { key: name.to_string(), key_span, value });
        i += 2;
        if let Some(TokenTree::Punct(p)) = toks.get(i) {
            if p.as_char() == ',' {
                i += 1;
            }
        }
    }
    Ok((Value { kind: ValueKind::Table(Table { entries }), span: whole }, spans))
}

/// Splits a group's tokens at top-level commas.
fn split(tokens: TokenStream) -> Vec<Vec<TokenTree>> {
    let mut items = vec![Vec::new()];
    for t in tokens {
        match &t {
            TokenTree::Punct(p) if p.as_char() == ',' => items.push(Vec::new()),
            _ => items.last_mut().expect("never empty").push(t),
        }
    }
    items.retain(|i| !i.is_empty());
    items
}

fn table(tokens: TokenStream, blocks: bool, spans: &mut Spans) -> Result<Table> {
    let mut entries = Vec::new();
    for item in split(tokens) {
        let key = match &item[0] {
            TokenTree::Ident(k) => k.to_string().trim_start_matches("r#").to_string(),
            TokenTree::Literal(l) if l.to_string().starts_with('"') => unquote(&l.to_string()),
            t => return err(t.span(), "expected a key"),
        };
        let key_span = spans.push(item[0].span());
        match item.get(1) {
            Some(TokenTree::Punct(p)) if p.as_char() == ':' => {}
            Some(t) => return err(t.span(), format!("expected `:` after `{key}`")),
            None => return err(item[0].span(), format!("expected `: <value>` after `{key}`")),
        }
        let rest = &item[2..];
        let value = match (blocks, rest) {
            // `id: kind { … }`: a block, with its kind spliced into its table.
            (true, [TokenTree::Ident(kind), TokenTree::Group(g)]) if g.delimiter() == Delimiter::Brace => {
                let kind_span = spans.push(kind.span());
                let mut t = table(g.stream(), false, spans)?;
                let kind_value = Value { kind: ValueKind::String(kind.to_string()), span: kind_span };
                t.entries.insert(0, Entry { key: "kind".into(), key_span: kind_span, value: kind_value });
                Value { kind: ValueKind::Table(t), span: kind_span }
            }
            _ => value(rest, item[1].span(), spans)?,
        };
        entries.push(Entry { key, key_span, value });
    }
    Ok(Table { entries })
}

fn values(tokens: TokenStream, spans: &mut Spans) -> Result<Vec<Value>> {
    split(tokens).into_iter().map(|item| value(&item, item[0].span(), spans)).collect()
}

fn value(toks: &[TokenTree], after: Span, spans: &mut Spans) -> Result<Value> {
    let Some(first) = toks.first() else { return err(after, "expected a value") };
    // A signed reference (`-pot`) points at the id: that is what diagnostics talk about.
    let at = match toks {
        [TokenTree::Punct(p), id @ TokenTree::Ident(_)] if matches!(p.as_char(), '-' | '+') => id.span(),
        _ => first.span(),
    };
    let span = spans.push(at);
    let kind = match toks {
        [TokenTree::Ident(i)] if i == "true" || i == "false" => ValueKind::Bool(i == "true"),
        [TokenTree::Ident(i)] => ValueKind::String(i.to_string()),
        [TokenTree::Literal(l)] => literal(&l.to_string(), l.span())?,
        [TokenTree::Punct(p), TokenTree::Ident(i)] if matches!(p.as_char(), '-' | '+') => {
            ValueKind::String(format!("{}{i}", p.as_char()))
        }
        [TokenTree::Punct(p), TokenTree::Literal(l)] if p.as_char() == '-' => {
            match literal(&l.to_string(), l.span())? {
                ValueKind::Integer(n) => ValueKind::Integer(-n),
                ValueKind::Float(x) => ValueKind::Float(-x),
                _ => return err(l.span(), "only numbers can be negated"),
            }
        }
        [TokenTree::Group(g)] if g.delimiter() == Delimiter::Bracket => ValueKind::Array(values(g.stream(), spans)?),
        [TokenTree::Group(g)] if g.delimiter() == Delimiter::Brace => {
            ValueKind::Table(table(g.stream(), false, spans)?)
        }
        _ => {
            return err(
                toks[toks.len().min(2) - 1].span(),
                "expected a single value: a number, a string, an id, `[…]` or `{…}`",
            );
        }
    };
    Ok(Value { kind, span })
}

fn literal(text: &str, span: Span) -> Result<ValueKind> {
    if text.starts_with('"') {
        return Ok(ValueKind::String(unquote(text)));
    }
    if text.starts_with('r') && text.contains('"') {
        let body = text.trim_start_matches('r').trim_matches('#');
        return Ok(ValueKind::String(body[1..body.len() - 1].to_string()));
    }
    let clean = text.replace('_', "");
    if let Ok(n) = clean.parse::<i64>() {
        return Ok(ValueKind::Integer(n));
    }
    if let Ok(x) = clean.parse::<f64>() {
        return Ok(ValueKind::Float(x));
    }
    err(span, format!("`{text}` is not a number or a string (no type suffixes)"))
}

/// The contents of a Rust string literal, with its common escapes resolved.
fn unquote(lit: &str) -> String {
    let body = &lit[1..lit.len() - 1];
    let mut out = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('t') => out.push('\t'),
            Some('0') => out.push('\0'),
            Some(other) => out.push(other),
            None => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    fn get<'a>(t: &'a Value, path: &[&str]) -> &'a Value {
        path.iter().fold(t, |v, k| match &v.kind {
            ValueKind::Table(t) => &t.get(k).unwrap_or_else(|| panic!("no `{k}`")).value,
            _ => panic!("not a table at `{k}`"),
        })
    }

    #[test]
    fn parses_sections_blocks_and_values() {
        let (root, _) = parse(quote! {
            model { name: paper_rip, period: "10 ms" }
            blocks {
                error: sum { inputs: [setpoint, -pot] },
                pid: pid { input: error, kp: 100.0, ki: 1_000, kd: 8e-8, out_min: -1, bumpless: false },
            }
            scenario [ { name: a, duration: "1 s" } ]
        })
        .ok()
        .unwrap();
        assert_eq!(get(&root, &["model", "name"]).kind, ValueKind::String("paper_rip".into()));
        assert_eq!(get(&root, &["blocks", "pid", "kind"]).kind, ValueKind::String("pid".into()));
        assert_eq!(get(&root, &["blocks", "pid", "kd"]).kind, ValueKind::Float(8e-8));
        assert_eq!(get(&root, &["blocks", "pid", "ki"]).kind, ValueKind::Integer(1000));
        assert_eq!(get(&root, &["blocks", "pid", "out_min"]).kind, ValueKind::Integer(-1));
        assert_eq!(get(&root, &["blocks", "pid", "bumpless"]).kind, ValueKind::Bool(false));
        let ValueKind::Array(inputs) = &get(&root, &["blocks", "error", "inputs"]).kind else { panic!() };
        assert_eq!(inputs[1].kind, ValueKind::String("-pot".into()));
        assert!(matches!(get(&root, &["scenario"]).kind, ValueKind::Array(_)));
    }

    #[test]
    fn reports_syntax_errors() {
        assert!(parse(quote! { model = { } }).is_err());
        assert!(parse(quote! { blocks { a pid { } } }).is_err());
        assert!(parse(quote! { blocks { a: } }).is_err());
    }
}
