//! Targets: what each adds to the portable core.
//!
//! A target description (`targets/*.toml`, loaded by [`rip_model::target`]) names the template
//! sets that make up its output. `core` is the portable C99 controller; `f2812` adds the
//! firmware of [`f2812`], `cortex-m4` that of [`cortex_m4`], `atmega328p` that of
//! [`atmega328p`], `stm32f4` that of [`stm32f4`]. The three emulated chips also get the processor-in-the-loop build
//! (`rip_pil.c`, see [`pil_source`] and [`crate::pil`]). Targets whose templates are not written
//! yet are refused with [`ErrorKind::NotYetSupported`](crate::ErrorKind::NotYetSupported).

pub mod atmega328p;
pub mod cortex_m4;
pub mod f2812;
pub mod link;
pub mod pwm;
pub mod stm32f4;

use crate::backend::Meta;
use crate::error::CodegenError;
use crate::lower::{PORTABLE_PWM_PERIOD, PwmPeriod, TargetInfo};
use crate::program::Program;
use askama::Template;
use rip_model::target::TargetDesc;

/// The portable `c` target: no timer, so the PWM period is a fixed resolution the user can change.
#[derive(Debug, Clone, Copy, Default)]
pub struct Portable;

impl TargetInfo for Portable {
    fn pwm_period(&self, frequency: f64) -> Result<PwmPeriod, String> {
        Ok(PwmPeriod {
            counts: PORTABLE_PWM_PERIOD,
            overridable: true,
            doc: format!(
                "{} requested. The portable core has no timer: duty is given in steps of 1/{PORTABLE_PWM_PERIOD} by \
                 default; define this macro as your PWM timer's period (at most 65535) when compiling",
                crate::backend::frequency(frequency)
            ),
        })
    }
}

/// Which glue a target gets.
#[derive(Debug)]
pub enum Plan<'t> {
    /// The portable core only.
    Portable,
    /// The core and the F2812 firmware.
    F2812(&'t TargetDesc),
    /// The core and the Cortex-M4F firmware (mps2-an386), with its PIL build.
    CortexM4(&'t TargetDesc),
    /// The core and the ATmega328P firmware, with its PIL build.
    Atmega328p(&'t TargetDesc),
    /// The core and the STM32F407 firmware, with its PIL build (QEMU netduinoplus2).
    Stm32f4(&'t TargetDesc),
}

impl<'t> Plan<'t> {
    /// The plan for `target`, or why it cannot be generated yet.
    pub fn for_target(target: &'t TargetDesc) -> Result<Self, CodegenError> {
        match target.name.as_str() {
            "c" => Ok(Plan::Portable),
            "f2812" => Ok(Plan::F2812(target)),
            "cortex-m4" => Ok(Plan::CortexM4(target)),
            "atmega328p" => Ok(Plan::Atmega328p(target)),
            "stm32f4" => Ok(Plan::Stm32f4(target)),
            other => Err(CodegenError::not_yet_supported(format!(
                "code generation for target `{other}` is not supported yet; today: f2812, cortex-m4, stm32f4, atmega328p, c, rust"
            ))
            .with_help("generate `--target c` and add your own glue, or wait for the release that brings it")),
        }
    }

    /// What lowering needs to know.
    pub fn info(&self) -> Box<dyn TargetInfo + 't> {
        match self {
            Plan::Portable => Box::new(Portable),
            Plan::F2812(t) => Box::new(f2812::Info::new(t)),
            Plan::CortexM4(t) => Box::new(cortex_m4::Info::new(t)),
            Plan::Atmega328p(t) => Box::new(atmega328p::Info::new(t)),
            Plan::Stm32f4(t) => Box::new(stm32f4::Info::new(t)),
        }
    }
}

struct PilInput {
    name: String,
    ctype: &'static str,
}

#[derive(Template)]
#[template(path = "c/pil/rip_pil.c")]
struct PilC<'a> {
    name: &'a str,
    version: &'a str,
    input_doc: String,
    output_doc: String,
    inputs: Vec<PilInput>,
    outputs: Vec<String>,
    has_params: bool,
    link: bool,
}

/// The opening comment of a chip's `main.c`, as lines for ` *`: `head` (the title, and a board
/// line where there is one), the model file with its sha256 on the next line, then the facts the
/// firmware rests on, each wrapped within 100 columns with its continuation indented.
pub(crate) fn main_banner(head: &[String], prog: &Program, meta: &Meta, facts: &[String]) -> Vec<String> {
    use crate::backend::text::{comment, wrap};
    // ` * ` comes before each line's text.
    const WIDTH: usize = crate::backend::c::expr::LINE_MAX - 3;
    let mut b: Vec<String> = head.to_vec();
    b.extend([
        String::new(),
        format!(" Model: {}", comment(&prog.file, 90)),
        format!("        sha256 {}", meta.sha256),
        String::new(),
    ]);
    for f in facts {
        for (i, line) in wrap(&comment(f, 200), WIDTH - 2).into_iter().enumerate() {
            b.push(if i == 0 { format!(" {line}") } else { format!("   {line}") });
        }
    }
    b
}

/// A C block comment of `text` as lines for a function body indented by `indent` columns,
/// wrapped so that none passes 100 columns: `/* …`, ` * …`, ` * … */` (one line when it fits).
pub(crate) fn comment_lines(text: &str, indent: usize) -> Vec<String> {
    let width = crate::backend::c::expr::LINE_MAX.saturating_sub(indent + 6).max(40);
    let lines = crate::backend::text::wrap(text, width);
    let n = lines.len();
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let open = if i == 0 { "/*" } else { " *" };
            let close = if i + 1 == n { " */" } else { "" };
            format!("{open} {l}{close}")
        })
        .collect()
}

/// `rip_pil.c`: the processor-in-the-loop main of `prog`, the same for every chip (the chip's
/// UART and step timer are in its `rip_pil_port.h`). The frames are documented in its header.
pub fn pil_source(prog: &Program, meta: &Meta) -> String {
    let inputs: Vec<PilInput> =
        prog.inputs.iter().map(|f| PilInput { name: f.name.clone(), ctype: cortex_m4::ctype(f.ty) }).collect();
    let outputs: Vec<String> = prog.outputs.iter().map(|f| f.name.clone()).collect();
    let doc = |names: Vec<&str>| names.iter().map(|n| format!(" {n}")).collect::<String>();
    let c = PilC {
        name: &prog.name,
        version: meta.version,
        input_doc: format!("\"{}\"", doc(inputs.iter().map(|i| i.name.as_str()).collect())),
        output_doc: format!("\"{}\"", doc(outputs.iter().map(String::as_str).collect())),
        inputs,
        outputs,
        has_params: !prog.tunables.is_empty(),
        link: prog.link.is_some(),
    };
    c.render().expect("the PIL template renders")
}
