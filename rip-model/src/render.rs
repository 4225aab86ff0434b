//! Rendering diagnostics the way rustc and cargo do, with annotate-snippets.

use crate::diagnostic::{Diagnostic, Severity};
use crate::source::SourceFile;
use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};

/// Renders every diagnostic, then a summary line (`error: 2 errors, 1 warning in m.toml`).
pub fn render_all(diags: &[Diagnostic], source: &SourceFile, color: bool) -> String {
    let renderer = if color { Renderer::styled() } else { Renderer::plain() };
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
    out
}

/// Renders one diagnostic.
pub fn render(d: &Diagnostic, source: &SourceFile) -> String {
    render_one(&Renderer::plain(), d, source)
}

fn render_one(renderer: &Renderer, d: &Diagnostic, source: &SourceFile) -> String {
    let level = match d.severity {
        Severity::Error => Level::ERROR,
        Severity::Warning => Level::WARNING,
    };
    let title = level.primary_title(d.message.as_str()).id(d.code);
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
            if let Some(label) = &d.label {
                ann = ann.label(label.as_str());
            }
            title.element(Snippet::source(source.text.as_str()).path(source.name.as_str()).annotation(ann))
        }
        None => title.element(annotate_snippets::Origin::path(source.name.as_str())),
    };
    for n in &d.notes {
        group = group.element(Level::NOTE.message(n.as_str()));
    }
    if let Some(h) = &d.help {
        group = group.element(Level::HELP.message(h.as_str()));
    }
    let report: Vec<Group<'_>> = vec![group];
    renderer.render(&report)
}
