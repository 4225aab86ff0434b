//! The syntax tree shared by every front end.
//!
//! A model is a tree of tables, arrays and scalars, each carrying the [`Span`] of its text. The
//! TOML front end ([`toml`]) builds it from a file; the `controller!{}` macro builds the same tree
//! from Rust tokens. Everything after this point — elaboration, lowering, code generation — sees
//! only this tree, so both front ends give identical code.

pub mod edit;
pub mod toml;

use crate::span::Span;

/// A value with the span of its text.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    /// What it holds.
    pub kind: ValueKind,
    /// Where it was written.
    pub span: Span,
}

/// The kinds of value a model can hold.
#[derive(Debug, Clone, PartialEq)]
pub enum ValueKind {
    /// A string, with escapes resolved.
    String(String),
    /// An integer.
    Integer(i64),
    /// A float, possibly non-finite (elaboration rejects those).
    Float(f64),
    /// A boolean.
    Bool(bool),
    /// A TOML date or time, kept only to report it as a wrong type.
    Datetime,
    /// An array.
    Array(Vec<Value>),
    /// A table.
    Table(Table),
}

/// A table's entries, in source order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Key–value pairs, in the order written.
    pub entries: Vec<Entry>,
}

/// One `key = value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The key.
    pub key: String,
    /// Where the key was written.
    pub key_span: Span,
    /// The value.
    pub value: Value,
}

impl Table {
    /// The entry named `key`.
    pub fn get(&self, key: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.key == key)
    }
}

impl ValueKind {
    /// The type's name as a user reads it in "expected a string, found an integer".
    pub fn type_name(&self) -> &'static str {
        match self {
            ValueKind::String(_) => "a string",
            ValueKind::Integer(_) => "an integer",
            ValueKind::Float(_) => "a float",
            ValueKind::Bool(_) => "a boolean",
            ValueKind::Datetime => "a date-time",
            ValueKind::Array(_) => "an array",
            ValueKind::Table(_) => "a table",
        }
    }
}
