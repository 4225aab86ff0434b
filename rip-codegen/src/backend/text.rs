//! Making model text (names, descriptions, file names) safe to put into generated files.
//!
//! Model strings are arbitrary Unicode. In generated code they only ever appear inside comments
//! (and as plain text in README files), never in identifiers or string literals: identifiers come
//! from block ids, which the elaborator restricts to `[a-z][a-z0-9_]*` minus C and Rust keywords.
//! [`comment`] makes a string harmless inside a C or Rust block comment: one line of printable
//! ASCII, no comment delimiters, no trigraphs, no line splices.

/// Common non-ASCII characters of control-engineering text, spelled in ASCII.
const TRANSLITERATIONS: &[(char, &str)] = &[
    ('°', " deg"),
    ('±', "+/-"),
    ('µ', "u"),
    ('μ', "u"),
    ('Ω', "ohm"),
    ('²', "^2"),
    ('³', "^3"),
    ('–', "-"),
    ('—', "-"),
    ('−', "-"),
    ('·', "*"),
    ('×', "x"),
    ('…', "..."),
    ('≤', "<="),
    ('≥', ">="),
    ('≈', "~"),
    ('π', "pi"),
    ('θ', "theta"),
    ('τ', "tau"),
    ('Δ', "delta"),
    ('‘', "'"),
    ('’', "'"),
    ('“', "\""),
    ('”', "\""),
];

/// One line of printable ASCII: control characters and line breaks become spaces, common symbols
/// are spelled out, other non-ASCII characters become `?`, and runs of spaces and of `?` shrink
/// to one (so no trigraph such as `??/` can form).
pub fn ascii_line(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c == ' ' || c.is_ascii_graphic() {
            out.push(c);
        } else if c.is_control() || c.is_whitespace() {
            out.push(' ');
        } else if let Some((_, t)) = TRANSLITERATIONS.iter().find(|(k, _)| *k == c) {
            out.push_str(t);
        } else {
            out.push('?');
        }
    }
    let mut squeezed = String::with_capacity(out.len());
    for c in out.chars() {
        let last = squeezed.chars().last();
        if (c == ' ' || c == '?') && last == Some(c) {
            continue;
        }
        squeezed.push(c);
    }
    squeezed.trim().to_string()
}

/// Text for inside `/* … */`: [`ascii_line`], backslashes turned into `/`, and no `/*` or `*/`
/// left, at most `max` characters.
pub fn comment(s: &str, max: usize) -> String {
    let mut t = ascii_line(s).replace('\\', "/");
    while t.contains("*/") || t.contains("/*") {
        t = t.replace("*/", "* /").replace("/*", "/ *");
    }
    if t.chars().count() > max {
        t = t.chars().take(max.saturating_sub(3)).collect::<String>().trim_end().to_string() + "...";
        while t.contains("*/") || t.contains("/*") {
            t = t.replace("*/", "* /").replace("/*", "/ *");
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_cannot_be_closed_or_spliced() {
        let evil = "end */ int x; /* again\nnext line \\\n??/ \u{1}";
        let c = comment(evil, 200);
        assert!(!c.contains("*/") && !c.contains("/*") && !c.contains('\n') && !c.contains('\\'));
        assert!(!c.contains("??"));
        assert!(c.chars().all(|ch| ch == ' ' || ch.is_ascii_graphic()));
        assert_eq!(comment("***//**/", 50), "** / / * * /");
    }

    #[test]
    fn symbols_are_spelled_in_ascii() {
        assert_eq!(ascii_line("±10° in µs, naïve"), "+/-10 deg in us, na?ve");
        let long = comment(&"a".repeat(300), 20);
        assert_eq!(long.len(), 20);
    }
}
