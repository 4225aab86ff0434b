//! The chip side of the rip link (`rip_link.c`, `rip_link.h`), generated per model from
//! [`Program::link`] and the parameter block ([`Program::tunables`]); the host side and the frame
//! layout are [`rip_model::link`] and `docs/link.md`.
//!
//! Each chip adds a `rip_link_port.h` with `rip_link_lock()` / `rip_link_unlock()`: interrupts
//! off around a parameter write, which the control interrupt reads every step.

use crate::backend::text::comment;
use crate::backend::{Meta, duration, frequency};
use crate::program::{LinkSpec, Program, Var};
use crate::trace::Marked;
use askama::Template;

/// One telemetry signal, for the template.
struct Signal {
    read: String,
    doc: Doc,
}

/// One live parameter, for the template.
struct Param {
    field: String,
    min: String,
    max: String,
    doc: Doc,
}

/// A signal's or parameter's description, wrapped for the two places it is printed, both
/// within 100 columns: `listed` after ` *   N  ` in the file's header comment, `noted` inside
/// `    /* … */` in a function body (continued on `     * ` lines).
struct Doc {
    listed: String,
    noted: String,
}

impl Doc {
    fn new(text: String) -> Doc {
        let wrapped = |width: usize, cont: &str| crate::backend::text::wrap(&text, width).join(cont);
        Doc { listed: wrapped(91, "\n *      "), noted: wrapped(89, "\n     * ") }
    }
}

#[derive(Template)]
#[template(path = "c/link/rip_link.h")]
struct LinkH<'a> {
    name: &'a str,
    version: &'a str,
    protocol: u8,
    decimation: u16,
    rate_doc: String,
    signals: &'a [Signal],
    params: &'a [Param],
}

#[derive(Template)]
#[template(path = "c/link/rip_link.c")]
struct LinkC<'a> {
    name: &'a str,
    version: &'a str,
    protocol: u8,
    file: String,
    model_id: String,
    period_us: u32,
    decimation: u16,
    signals: &'a [Signal],
    params: &'a [Param],
    flags: String,
    /// The chip's trip latch (`main.c`'s `rip_tripped`), declared here, when the model wires a
    /// trip: its C type.
    trip: Option<&'a str>,
    unused: Vec<String>,
}

/// The first four bytes of the model file's SHA-256 as a little-endian word: the model id the
/// hello frame carries and `rip monitor` checks.
pub fn model_id(sha256_hex: &str) -> u32 {
    let byte = |i: usize| u8::from_str_radix(sha256_hex.get(2 * i..2 * i + 2).unwrap_or("00"), 16).unwrap_or(0);
    u32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)])
}

/// `terms` OR-ed together, continued on lines of their own (indented 8) so that the statement
/// they end (`    rip_link_sampled_flags = (uint8_t)(…);`, 40 columns before them) stays within
/// 100 columns.
fn or_wrapped(terms: &[String]) -> String {
    const WIDTH: usize = 56;
    let mut s = String::new();
    let mut col = 0;
    for (i, t) in terms.iter().enumerate() {
        if i > 0 {
            if col + 3 + t.len() > WIDTH {
                s.push_str(" |\n        ");
                col = 0;
            } else {
                s.push_str(" | ");
                col += 3;
            }
        }
        s.push_str(t);
        col += t.len();
    }
    s
}

/// `rip_link.c`, `rip_link.h` and the chip's `port_h` (its `rip_link_port.h`) for `prog`, or
/// nothing if it has no link. `trip` is the C type of the chip's trip latch, `rip_tripped` in
/// its `main.c` (set by the trip interrupt, never cleared), when the model wires a trip: the
/// telemetry then carries [`rip_model::link::flags::TRIPPED`].
pub fn files(prog: &Program, meta: &Meta, port_h: &str, trip: Option<&str>) -> Vec<Marked> {
    let Some(link) = &prog.link else { return vec![] };
    let name = prog.name.as_str();
    let upper = name.to_uppercase();
    let signals = signals(prog, link);
    let params: Vec<Param> = prog
        .tunables
        .iter()
        .map(|t| {
            let c = |i: usize| format!("{upper}_{}", prog.params[t.consts[i]].name);
            Param {
                field: t.name.clone(),
                min: c(1),
                max: c(2),
                doc: Doc::new(comment(
                    &format!("{}: {}, {}, within [{}, {}]", t.name, t.source(&prog.file), t.unit, t.min, t.max),
                    110,
                )),
            }
        })
        .collect();
    let mut flags = vec![match link.gate {
        Some(g) => format!("(state->{} ? 0u : 1u)", prog.state[g].name),
        None => "1u".to_string(),
    }];
    if let Some(b) = prog.bridges.first() {
        flags.push(format!("(out->{} ? 2u : 0u)", prog.outputs[b.a].name));
        flags.push(format!("(out->{} ? 4u : 0u)", prog.outputs[b.b].name));
    }
    // Any calibration failed: the controller never arms.
    let failed = prog.calibration.as_ref().map_or(&[][..], |c| c.failed.as_slice());
    let bit = rip_model::link::flags::CALIBRATION_FAILED;
    flags.extend(failed.iter().map(|&f| format!("(state->{} ? {bit}u : 0u)", prog.state[f].name)));
    let uses = |f: &dyn Fn(&Var) -> bool| link.signals.iter().any(|s| f(&s.source));
    let mut unused = Vec::new();
    if link.gate.is_none() && failed.is_empty() && !uses(&|v| matches!(v, Var::State(_))) {
        unused.push("(void)state;".to_string());
    }
    if !uses(&|v| matches!(v, Var::Input(_))) {
        unused.push("(void)in;".to_string());
    }
    if prog.bridges.is_empty() {
        unused.push("(void)out;".to_string());
    }
    let rate = 1.0 / (f64::from(link.decimation) * prog.period);
    let h = LinkH {
        name,
        version: meta.version,
        protocol: rip_model::link::VERSION,
        decimation: link.decimation,
        rate_doc: format!("{} at a {} step", frequency(rate), duration(prog.period)),
        signals: &signals,
        params: &params,
    };
    let c = LinkC {
        name,
        version: meta.version,
        protocol: rip_model::link::VERSION,
        file: comment(&prog.file, 90),
        model_id: format!("{:08X}", model_id(&meta.sha256)),
        period_us: (prog.period * 1e6).round() as u32,
        decimation: link.decimation,
        signals: &signals,
        params: &params,
        flags: or_wrapped(&flags),
        trip,
        unused,
    };
    let render = |r: Result<String, askama::Error>| r.expect("the link templates render");
    vec![
        Marked { path: "rip_link.h".into(), text: render(h.render()) },
        Marked { path: "rip_link.c".into(), text: render(c.render()) },
        Marked { path: "rip_link_port.h".into(), text: port_h.to_string() },
    ]
}

fn signals(prog: &Program, link: &LinkSpec) -> Vec<Signal> {
    link.signals
        .iter()
        .map(|s| {
            let read = match s.source {
                Var::Input(i) => format!("(float)in->{}", prog.inputs[i].name),
                Var::State(i) => format!("state->{}", prog.state[i].name),
                other => unreachable!("a link signal is an input or a state, not {other:?}"),
            };
            let what = match s.source {
                Var::Input(_) => "reading",
                _ => "output",
            };
            let doc =
                format!("{} ({}, {}:{}): its {what}, {}", s.name, s.origin.kind, prog.file, s.origin.line, s.unit);
            Signal { read, doc: Doc::new(comment(&doc, 110)) }
        })
        .collect()
}
