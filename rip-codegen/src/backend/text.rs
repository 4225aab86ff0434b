//! Making model text (names, descriptions, file names) safe to put into generated files.
//!
//! Model strings are arbitrary Unicode. In generated code they only ever appear inside comments
//! (and as plain text in README files), never in identifiers or string literals: identifiers come
//! from block ids, which the elaborator restricts to `[a-z][a-z0-9_]*` minus C and Rust keywords.
//! [`comment`] is the one sanitiser both backends use for every such string: one line of printable
//! ASCII, no comment delimiters, no trigraphs, no line splices, and inert as Markdown and HTML,
//! since Rust comments are rustdoc (`cargo doc` renders them, `cargo test` runs their code
//! blocks) and README files are Markdown ([`inert_markup`]).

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

/// Text as Markdown (rustdoc) and HTML will show it but never act on it:
///
/// - no code block: a run of three backticks or tildes (a fence, which rustdoc would compile and
///   run as a doctest) is broken by a space (`` `` ` ``); indented code cannot occur in one
///   [`ascii_line`], which has no runs of spaces;
/// - no HTML: `<` becomes `&lt;` where it could open a tag, a comment, a declaration or an
///   autolink (before a letter, `/`, `!` or `?`), and `&` becomes `&amp;` where it could start a
///   character reference (before a letter, a digit or `#`). `a < b`, `x <= 1`, `->` and `&&` stay
///   as they are, and `>` alone never starts markup;
/// - no links: `](`, `][` and `]:` (inline links, references and their definitions, which could
///   point at `javascript:`) get a space after the `]`.
pub fn inert_markup(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    for (i, &c) in chars.iter().enumerate() {
        let next = chars.get(i + 1).copied();
        match c {
            '<' if next.is_some_and(|n| n.is_ascii_alphabetic() || matches!(n, '/' | '!' | '?')) => {
                out.push_str("&lt;")
            }
            '&' if next.is_some_and(|n| n.is_ascii_alphanumeric() || n == '#') => out.push_str("&amp;"),
            '`' | '~' if out.ends_with([c, c].iter().collect::<String>().as_str()) => {
                out.push(' ');
                out.push(c);
            }
            ']' if matches!(next, Some('(' | '[' | ':')) => out.push_str("] "),
            _ => out.push(c),
        }
    }
    out
}

/// Text for inside `/* … */` and `//` or `///` comments: [`ascii_line`], backslashes turned into
/// `/`, made inert as Markdown and HTML ([`inert_markup`]), and no `/*` or `*/` left, at most
/// `max` characters.
pub fn comment(s: &str, max: usize) -> String {
    let mut t = inert_markup(&ascii_line(s).replace('\\', "/"));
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
    fn comments_are_inert_markdown_and_html() {
        let c = comment("```rust\nfn main() {}\n``` ~~~ <script>alert(1)</script> <!-- x --> &lt; &#60;", 300);
        assert!(!c.contains("```") && !c.contains("~~~"), "{c}");
        assert!(!c.contains("<s") && !c.contains("</") && !c.contains("<!"), "{c}");
        assert!(!c.contains("&lt;") || c.contains("&amp;lt;"), "{c}");
        assert!(c.contains("&lt;script>alert(1)&lt;/script>"), "{c}");
        assert_eq!(
            comment("[click](javascript:alert(1)) [a][b] [b]: javascript:x", 99),
            "[click] (javascript:alert(1)) [a] [b] [b] : javascript:x"
        );
        // What rip's own summaries write is unchanged.
        for plain in ["armed while |error| <= 114", "sensors -> step() -> actuators", "x < 1 && y > 2", "`a` is PWM1"] {
            assert_eq!(comment(plain, 99), plain);
        }
        // Truncation never makes markup of what is left.
        let long = comment(&format!("{}<script>", "a".repeat(40)), 44);
        assert!(!long.contains("<s"), "{long}");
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
