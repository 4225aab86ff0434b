//! Abstract source spans.
//!
//! A [`Span`] is a byte range into whatever text a front end parsed. The TOML front end uses real
//! byte offsets into the model file; the macro front end numbers its tokens and maps the range back
//! to a `proc_macro2::Span`. The elaborator never needs to know which.

use std::ops::Range;

/// A half-open byte range `[start, end)` in a front end's source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Span {
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// A span covering `range`.
    pub fn new(range: Range<usize>) -> Self {
        // Files are capped well below 4 GiB by the loader, so offsets fit.
        Span { start: range.start as u32, end: range.end as u32 }
    }

    /// The byte range, for slicing the source.
    pub fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span { start: self.start.min(other.start), end: self.end.max(other.end) }
    }

    /// A sub-span `offset..offset+len` relative to the start of this one.
    pub fn sub(self, offset: usize, len: usize) -> Span {
        let start = self.start + offset as u32;
        Span { start, end: (start + len as u32).min(self.end.max(start)) }
    }
}
