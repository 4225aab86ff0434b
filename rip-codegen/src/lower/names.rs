//! Unique, deterministic names for locals and struct fields.

use std::collections::HashSet;

/// Names the backends keep for themselves on top of the ones no block id may be
/// ([`rip_model::names::IDS`]: keywords, the C library's macros and types, the templates' macros):
/// the step function's parameters and the Rust types the Rust backend writes. Block ids never
/// equal a reserved name (the elaborator refuses them); names made from ids (`pid_e`,
/// `motor_duty`) may, and get a `_` appended.
const BACKEND: &[&str] = &["state", "in", "out", "inputs", "f32", "u16", "i32", "self", "Self"];

fn reserved(name: &str) -> bool {
    BACKEND.contains(&name) || rip_model::names::reserved_id(name).is_some()
}

/// A namespace: each name handed out once.
#[derive(Debug, Default)]
pub struct Names {
    used: HashSet<String>,
}

impl Names {
    /// A namespace with the backends' reserved names and `reserved` already taken.
    pub fn with_reserved<'a>(reserved: impl IntoIterator<Item = &'a str>) -> Self {
        Names { used: reserved.into_iter().map(str::to_string).collect() }
    }

    /// `want` if free, else `want_2`, `want_3`, … (or `want_` for a reserved word).
    pub fn take(&mut self, want: &str) -> String {
        if !reserved(want) && self.used.insert(want.to_string()) {
            return want.to_string();
        }
        let underscored = format!("{want}_");
        if reserved(want) && !reserved(&underscored) && self.used.insert(underscored.clone()) {
            return underscored;
        }
        (2..)
            .map(|n| format!("{want}_{n}"))
            .find(|n| !reserved(n) && self.used.insert(n.clone()))
            .expect("some numbered name is free")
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
        // Made from ids, but a type of <stdint.h> and a macro of the F2812 header.
        assert_eq!(n.take("int32_t"), "int32_t_");
        assert_eq!(n.take("interrupt"), "interrupt_");
        assert_eq!(n.take("interrupt"), "interrupt_2");
    }
}
