//! Model source text and position lookup.

use crate::span::Span;

/// A model's text and the name it is reported under.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// Path as the user gave it, used in `file:line:col`.
    pub name: String,
    /// The whole text.
    pub text: String,
    line_starts: Vec<usize>,
}

/// A 1-based line and column; the column counts characters, as editors do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineCol {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl SourceFile {
    /// Wraps `text` under `name`.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        let text = text.into();
        let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        SourceFile { name: name.into(), text, line_starts }
    }

    /// Line and column of byte `offset` (clamped into the text).
    pub fn line_col(&self, offset: usize) -> LineCol {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let column = self.text.get(start..offset).map_or(offset - start, |s| s.chars().count()) + 1;
        LineCol { line: line + 1, column }
    }

    /// The 1-based line on which `span` starts.
    pub fn line_of(&self, span: Span) -> usize {
        self.line_col(span.start as usize).line
    }

    /// The text under `span`, if the span lies on character boundaries.
    pub fn slice(&self, span: Span) -> Option<&str> {
        self.text.get(span.range())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters() {
        let src = SourceFile::new("m.toml", "a = 1\nµb = 2\n");
        assert_eq!(src.line_col(0), LineCol { line: 1, column: 1 });
        assert_eq!(src.line_col(6), LineCol { line: 2, column: 1 });
        // `b` follows the two-byte `µ`: byte 8, character column 2.
        assert_eq!(src.line_col(8), LineCol { line: 2, column: 2 });
        assert_eq!(src.line_col(999), LineCol { line: 3, column: 1 });
    }
}
