//! The reference part of `docs/model-format.md`, generated from the catalogue.
//!
//! A test regenerates it and compares, so the documentation cannot drift from the code.

use super::{Default, ParamSpec, ParamType, SectionSpec, blocks, sections};
use crate::units::Dim;
use std::fmt::Write;

/// Marker lines between which the generated reference sits in the document.
pub const BEGIN: &str = "<!-- BEGIN GENERATED REFERENCE (cargo test -p rip-model docs_are_current regenerates) -->";
/// End marker.
pub const END: &str = "<!-- END GENERATED REFERENCE -->";

/// The generated reference, in Markdown.
pub fn reference() -> String {
    let mut s = String::new();
    s.push_str("## Blocks\n\nEvery block takes `kind` and an optional `description` besides the parameters below.\n\n");
    for k in blocks::KINDS {
        let _ = writeln!(s, "### `{}`\n\n{}\n\n**Semantics.** {}\n", k.section.name, k.section.summary, k.semantics);
        if !k.direct_feedthrough {
            s.push_str("This block has no direct feedthrough: it breaks algebraic loops.\n\n");
        }
        table(&mut s, k.section.params);
    }
    s.push_str("## Sections\n\n");
    for (path, sec) in [
        ("[model]", &sections::MODEL),
        ("[target]", &sections::TARGET),
        ("[plant]", &sections::PLANT),
        ("[plant.arm] and [plant.pendulum]", &sections::LINK_ARM),
        ("[plant.motor]", &sections::MOTOR),
        ("[plant.bridge]", &sections::BRIDGE),
        ("[[plant.sensor]]", &sections::SENSOR),
        ("[plant.stops]", &sections::STOPS),
        ("[[scenario]]", &sections::SCENARIO),
        ("[[scenario.disturbance]]", &sections::DISTURBANCE),
        ("[[scenario.fault]]", &sections::FAULT),
        ("[[scenario.require]]", &sections::REQUIRE),
    ] {
        section(&mut s, path, sec);
    }
    s.push_str("### Metrics\n\n| metric | unit | meaning |\n|---|---|---|\n");
    for (m, d, doc) in sections::METRICS {
        let _ = writeln!(s, "| `{m}` | {} | {doc} |", d.describe());
    }
    s
}

fn section(s: &mut String, path: &str, sec: &SectionSpec) {
    let _ = writeln!(s, "### `{path}`\n\n{}\n", sec.summary);
    table(s, sec.params);
}

fn table(s: &mut String, params: &[ParamSpec]) {
    s.push_str("| key | type | default | meaning |\n|---|---|---|---|\n");
    for p in params {
        let default = match p.default {
            Default::Required => "required".to_string(),
            Default::Optional => "optional".to_string(),
            Default::Value(v) => format!("`{v}`"),
            Default::Derived(d) => d.to_string(),
        };
        let _ = writeln!(s, "| `{}` | {} | {} | {} |", p.name, type_name(p.ty), default, p.doc.replace('|', "\\|"));
    }
    s.push('\n');
}

fn type_name(t: ParamType) -> String {
    match t {
        ParamType::Quantity(d) if d == Dim::NONE => "fraction (`\"60 %\"` or `0.6`)".into(),
        ParamType::Quantity(d) => d.describe(),
        ParamType::InputQuantity => "quantity in the input's unit".into(),
        ParamType::OutputQuantity => "quantity in the output's unit".into(),
        ParamType::AnyQuantity => "quantity".into(),
        ParamType::Number => "number".into(),
        ParamType::Integer { min, max } => format!("integer {min}…{max}"),
        ParamType::Bool => "boolean".into(),
        ParamType::Choice(c) => c.iter().map(|x| format!("`{x}`")).collect::<Vec<_>>().join(" \\| "),
        ParamType::Text => "text".into(),
        ParamType::Identifier => "name".into(),
        ParamType::Unit => "unit".into(),
        ParamType::Channel => "input channel".into(),
        ParamType::Pin => "PWM pin".into(),
        ParamType::Signal => "block id".into(),
        ParamType::Signals => "array of block ids".into(),
        ParamType::Numbers => "array of numbers".into(),
        ParamType::Section(_) => "table".into(),
        ParamType::Sections(_) => "array of tables".into(),
        ParamType::BlockTable => "table of blocks".into(),
    }
}
