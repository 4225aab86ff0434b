//! Why code generation stopped.

use std::fmt;

/// The kind of failure, which decides the command's exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The model cannot be generated for this target (exit 2).
    Invalid,
    /// The target exists but its code generation comes in a later release (exit 2).
    NotYetSupported,
    /// Writing the output failed (exit 2; nothing was written).
    Io,
}

/// A code-generation error, pointing at the block and model line it concerns where it can.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CodegenError {
    /// What kind of failure.
    pub kind: ErrorKind,
    /// What went wrong.
    pub message: String,
    /// The block concerned, if any.
    pub block: Option<String>,
    /// Its line in the model file.
    pub line: Option<usize>,
    /// How to fix it.
    pub help: Option<String>,
}

impl CodegenError {
    /// An error about the model as a whole.
    pub fn invalid(message: impl Into<String>) -> Self {
        CodegenError { kind: ErrorKind::Invalid, message: message.into(), block: None, line: None, help: None }
    }

    /// An error about one block.
    pub fn at_block(id: &str, line: usize, message: impl Into<String>) -> Self {
        CodegenError { block: Some(id.to_string()), line: Some(line), ..CodegenError::invalid(message) }
    }

    /// A target that is planned but not generated yet.
    pub fn not_yet_supported(message: impl Into<String>) -> Self {
        CodegenError { kind: ErrorKind::NotYetSupported, ..CodegenError::invalid(message) }
    }

    /// An output failure.
    pub fn io(message: impl Into<String>) -> Self {
        CodegenError { kind: ErrorKind::Io, ..CodegenError::invalid(message) }
    }

    /// Adds a suggested fix.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for CodegenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.block, self.line) {
            (Some(b), Some(l)) => write!(f, "block `{b}` (line {l}): {}", self.message)?,
            _ => f.write_str(&self.message)?,
        }
        if let Some(h) = &self.help {
            write!(f, "\n  help: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for CodegenError {}
