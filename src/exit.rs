//! Exit codes, as DESIGN.md's command-line contract fixes them.

/// How `rip` ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Exit {
    /// Success.
    Ok = 0,
    /// A requirement or verification failed.
    Failed = 1,
    /// Invalid model or arguments.
    Invalid = 2,
    /// A needed external tool is missing.
    ToolMissing = 3,
}
