//! Making model text (names, descriptions, file names) safe to put into generated files.
//!
//! Model strings are arbitrary Unicode. In generated code they only ever appear inside comments
//! (and as plain text in README files), never in identifiers or string literals: identifiers come
//! from block ids, which the elaborator restricts to `[a-z][a-z0-9]*(_[a-z0-9]+)*` minus reserved names
//! (`rip_model::names`).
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

/// Splits one line of text into lines of at most `width` characters at spaces (a longer word
/// gets a line of its own).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ').filter(|w| !w.is_empty()) {
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

/// A C block comment of `text` (already made safe by [`comment`]), wrapped at `width`: one line
/// `/* text */`, or `/* first` … ` * middle` … ` * last */`, each line prefixed by `indent`.
pub fn block_comment(paragraphs: &[String], width: usize, indent: &str, mark: &str) -> String {
    let lines: Vec<String> = paragraphs.iter().flat_map(|p| wrap(p, width)).collect();
    let mut out = String::new();
    let n = lines.len();
    for (i, l) in lines.iter().enumerate() {
        let open = if i == 0 { "/*" } else { " *" };
        let close = if i + 1 == n { " */" } else { "" };
        out.push_str(&format!("{mark}{indent}{open} {l}{close}\n"));
    }
    out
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
        for tricky in ["***//**/", "*/*/", "/*/", "a*", "/"] {
            let c = comment(tricky, 50);
            assert!(!c.contains("*/") && !c.contains("/*"), "{tricky:?} -> {c:?}");
        }
    }

    #[test]
    fn long_text_wraps_at_spaces() {
        assert_eq!(wrap("aa bb cc", 5), vec!["aa bb", "cc"]);
        assert_eq!(block_comment(&["one two".into(), "three".into()], 7, "  ", ""), "  /* one two\n   * three */\n");
    }

    #[test]
    fn symbols_are_spelled_in_ascii() {
        assert_eq!(ascii_line("±10° in µs, naïve"), "+/-10 deg in us, na?ve");
        let long = comment(&"a".repeat(300), 20);
        assert_eq!(long.len(), 20);
    }
}
