//! Unique, deterministic names for locals and struct fields.

use std::collections::HashSet;

/// Names every backend keeps for itself: the step function's parameters, C's standard types and
/// macros the core includes, and Rust names the Rust backend uses. Block ids are already free of
/// C and Rust keywords (the elaborator rejects them); these are the names that are not keywords
/// but would still collide in generated code.
const TAKEN: &[&str] = &[
    "state", "in", "out", "bool", "true", "false", "int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t",
    "int64_t", "uint64_t", "size_t", "f32", "u16", "i32", "u32", "self", "Self",
];

/// A namespace: each name handed out once.
#[derive(Debug, Default)]
pub struct Names {
    used: HashSet<String>,
}

impl Names {
    /// A namespace with the backends' reserved names and `reserved` already taken.
    pub fn with_reserved<'a>(reserved: impl IntoIterator<Item = &'a str>) -> Self {
        let mut used: HashSet<String> = TAKEN.iter().map(|s| s.to_string()).collect();
        used.extend(reserved.into_iter().map(str::to_string));
        Names { used }
    }

    /// `want` if free, else `want_2`, `want_3`, … (or `want_` for a reserved word).
    pub fn take(&mut self, want: &str) -> String {
        if self.used.insert(want.to_string()) {
            return want.to_string();
        }
        let underscored = format!("{want}_");
        if TAKEN.contains(&want) && self.used.insert(underscored.clone()) {
            return underscored;
        }
        (2..).map(|n| format!("{want}_{n}")).find(|n| self.used.insert(n.clone())).expect("some numbered name is free")
    }
}

#[cfg(test)]
mod tests {
    use super::Names;

    #[test]
    fn names_are_unique_and_reserved_words_are_avoided() {
        let mut n = Names::with_reserved(["paper_rip_state"]);
        assert_eq!(n.take("pid"), "pid");
        assert_eq!(n.take("pid"), "pid_2");
        assert_eq!(n.take("out"), "out_");
        assert_eq!(n.take("paper_rip_state"), "paper_rip_state_2");
    }
}
