//! Helpers shared by the end-to-end tests.

use rip_model::{Checked, Severity, render};

/// The invariants every check result keeps, whatever the input: each span lies inside the text
/// checked and on character boundaries, rendering and the JSON form never panic, and a model comes
/// back exactly when there is no error. Returns the plain rendering.
pub fn assert_well_formed(c: &Checked) -> String {
    let len = c.source.text.len();
    for d in &c.diagnostics {
        if let Some(span) = d.span {
            let (start, end) = (span.start as usize, span.end as usize);
            assert!(start <= end && end <= len, "span {start}..{end} of `{}` outside the {len}-byte file", d.message);
            assert!(
                c.source.text.is_char_boundary(start) && c.source.text.is_char_boundary(end),
                "span {start}..{end} of `{}` splits a character",
                d.message
            );
        }
        let json = d.to_json(&c.source);
        assert_eq!(json.line.is_some(), d.span.is_some());
        assert!(!d.message.is_empty());
    }
    let errors = c.diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
    assert_eq!(c.model.is_some(), errors == 0, "a model must come back exactly when there is no error");
    render::render_all(&c.diagnostics, &c.source, false)
}
