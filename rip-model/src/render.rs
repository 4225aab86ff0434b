//! Rendering diagnostics the way rustc and cargo do, with annotate-snippets.
//!
//! Messages, labels, notes and the file name pass through [`terminal::safe`]; the quoted source
//! lines are shown by annotate-snippets with C0 controls, DEL and the bidi controls as visible
//! symbols (`␛`, `�`), and C1 controls, which it leaves alone, are replaced here beforehand by
//! `¿` (the same number of bytes, so spans still line up). Plain output is passed through
//! [`terminal::safe`] once more as a whole; styled output keeps only the renderer's own colours.

use crate::diagnostic::{Diagnostic, Severity};
use crate::source::SourceFile;
use crate::terminal;
use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};
use std::borrow::Cow;

/// The source with C1 controls (two bytes each in UTF-8) replaced by `¿` (two bytes).
fn shown_source(text: &str) -> Cow<'_, str> {
    if !text.chars().any(|c| ('\u{80}'..='\u{9f}').contains(&c)) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(text.chars().map(|c| if ('\u{80}'..='\u{9f}').contains(&c) { '¿' } else { c }).collect())
}

/// Renders every diagnostic, then a summary line (`error: 2 errors, 1 warning in m.toml`).
pub fn render_all(diags: &[Diagnostic], source: &SourceFile, color: bool) -> String {
    let renderer = if color { Renderer::styled() } else { Renderer::plain() };
    let shown = SourceFile::new(terminal::safe(&source.name), shown_source(&source.text));
    let source = &shown;
    let mut out = String::new();
    for d in diags {
        out.push_str(&render_one(&renderer, d, source));
        out.push_str("\n\n");
    }
    let errors = diags.iter().filter(|d| d.severity == Severity::Error).count();
    let warnings = diags.len() - errors;
    if !diags.is_empty() {
        let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
        let mut parts = Vec::new();
        if errors > 0 {
            parts.push(plural(errors, "error"));
        }
        if warnings > 0 {
            parts.push(plural(warnings, "warning"));
        }
        let head = if errors > 0 { "error" } else { "warning" };
        out.push_str(&format!("{head}: {} in {}\n", parts.join(", "), source.name));
    }
    if color { out } else { terminal::safe(&out).into_owned() }
}

/// Renders one diagnostic.
pub fn render(d: &Diagnostic, source: &SourceFile) -> String {
    let shown = SourceFile::new(terminal::safe(&source.name), shown_source(&source.text));
    terminal::safe(&render_one(&Renderer::plain(), d, &shown)).into_owned()
}

fn render_one(renderer: &Renderer, d: &Diagnostic, source: &SourceFile) -> String {
    let level = match d.severity {
        Severity::Error => Level::ERROR,
        Severity::Warning => Level::WARNING,
    };
    let message = terminal::safe(&d.message);
    let label = d.label.as_deref().map(terminal::safe);
    let notes: Vec<Cow<'_, str>> = d.notes.iter().map(|n| terminal::safe(n)).collect();
    let help = d.help.as_deref().map(terminal::safe);
    let title = level.primary_title(message.as_ref()).id(d.code);
    let mut group = match d.span {
        Some(span) => {
            let mut range = span.range();
            range.end = range.end.min(source.text.len());
            range.start = range.start.min(range.end);
            // Diagnostics come from many places; never let one that splits a character take the
            // renderer down. Widen the range to the enclosing character boundaries.
            while !source.text.is_char_boundary(range.start) {
                range.start -= 1;
            }
            while !source.text.is_char_boundary(range.end) {
                range.end += 1;
            }
            // A zero-width span at end of file still needs something to point at.
            let mut ann = AnnotationKind::Primary.span(range);
            if let Some(label) = &label {
                ann = ann.label(label.as_ref());
            }
            title.element(Snippet::source(source.text.as_str()).path(source.name.as_str()).annotation(ann))
        }
        None => title.element(annotate_snippets::Origin::path(source.name.as_str())),
    };
    for n in &notes {
        group = group.element(Level::NOTE.message(n.as_ref()));
    }
    if let Some(h) = &help {
        group = group.element(Level::HELP.message(h.as_ref()));
    }
    let report: Vec<Group<'_>> = vec![group];
    renderer.render(&report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::span::Span;

    /// `text` without the renderer's own colour sequences (`ESC [ … m`).
    fn without_sgr(text: &str) -> String {
        let mut out = String::new();
        let mut rest = text;
        while let Some(i) = rest.find("\u{1b}[") {
            out.push_str(&rest[..i]);
            let tail = &rest[i + 2..];
            let end = tail.find(|c: char| !(c.is_ascii_digit() || c == ';')).unwrap_or(tail.len());
            if tail[end..].starts_with('m') {
                rest = &tail[end + 1..];
            } else {
                out.push_str(&rest[i..i + 2]);
                rest = tail;
            }
        }
        out + rest
    }

    #[test]
    fn control_characters_in_the_source_and_messages_are_shown_not_acted_on() {
        let evil = "a \u{1b}]0;owned\u{7} \u{9b}2J \u{202e}x \r\u{8}\u{7f} b";
        let text = format!("name = \"{evil}\" # {evil}\n");
        let source = SourceFile::new(format!("m{evil}.toml"), text.clone());
        let d = Diagnostic::error("x", Span::new(0..text.len() - 1), format!("message {evil}"))
            .with_label(format!("label {evil}"))
            .with_help(format!("help {evil}"))
            .with_note(format!("note {evil}"));
        for color in [false, true] {
            let out = render_all(std::slice::from_ref(&d), &source, color);
            let shown = if color { without_sgr(&out) } else { out.clone() };
            assert!(!shown.chars().any(terminal::is_control), "colour {color}:\n{}", shown.escape_debug());
            assert!(out.contains("message a"), "{out}");
        }
        assert!(!render(&d, &source).chars().any(terminal::is_control));
    }
}
