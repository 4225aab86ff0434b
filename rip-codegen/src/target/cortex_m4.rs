//! The Cortex-M4F firmware on QEMU `mps2-an386`: the pure CPU, for cycle counts (a real STM32F4
//! is the `stm32f4` target, [`super::stm32f4`]).
//!
//! `startup.c` holds the vector table and the reset handler, which copies `.data`, zeroes `.bss`
//! and enables the FPU (CPACR CP10/CP11) before `main`. `main.c` starts SysTick from the
//! processor clock with `LOAD = f_cpu · period − 1` and runs one step per SysTick interrupt:
//! ADC reads, `NAME_step`, PWM compare and direction writes, all through `board.h`, whose mps2
//! implementation keeps them in memory (QEMU has no ADC or PWM). The PWM period is an
//! up-counting timer's at the 25 MHz board clock: `counts = f_timer / f_pwm`. The direction pins are written as the Rust glue
//! does: the pin turning off is released first, then the other set, so the two are never on
//! together, not even between two writes.

use super::pwm::{self, UpTiming};
use crate::backend::text::comment;
use crate::backend::{Meta, duration, frequency};
use crate::error::CodegenError;
use crate::lower::{PwmPeriod, TargetInfo};
use crate::program::{Program, Scalar};
use crate::trace::Marked;
use askama::Template;
use rip_model::target::TargetDesc;

/// Compiler flags selecting the Cortex-M4F with its single-precision FPU, hard-float ABI.
pub const ARCH_FLAGS: &[&str] = &["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"];
/// Optimisation and strictness (DESIGN.md's warning set), shared by the Makefile, `rip pil` and
/// the reference bench.
pub const CFLAGS: &[&str] = &[
    "-std=c99",
    "-O2",
    "-ffp-contract=off",
    "-ffunction-sections",
    "-fdata-sections",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Wconversion",
    "-Wshadow",
    "-Wdouble-promotion",
    "-Werror",
];
/// Link flags (after the sources): bare metal, our own start-up and memory map.
pub const LDFLAGS: &[&str] =
    &["-nostdlib", "-nostartfiles", "-T", "mps2-an386.ld", "-Wl,--gc-sections", "-lc", "-lgcc"];

/// Clock dividers the PWM timer can use (powers of two, as the check's).
const DIVIDERS: &[u32] = &[1, 2, 4, 8, 16, 32, 64, 128];

/// What lowering needs from the Cortex-M4: the PWM timer's period.
pub struct Info<'t> {
    target: &'t TargetDesc,
}

impl<'t> Info<'t> {
    /// For the Cortex-M4 description.
    pub fn new(target: &'t TargetDesc) -> Self {
        Info { target }
    }

    fn clock(&self) -> f64 {
        pwm::timer_clock_hz(self.target)
    }

    fn timing(&self, f: f64) -> Result<UpTiming, String> {
        pwm::up(self.clock(), f, DIVIDERS)
    }
}

impl TargetInfo for Info<'_> {
    fn has_link(&self) -> bool {
        true
    }

    fn pwm_period(&self, f: f64) -> Result<PwmPeriod, String> {
        let t = self.timing(f)?;
        Ok(PwmPeriod {
            counts: t.counts,
            overridable: false,
            doc: format!(
                "up-counting timer at {} / {}: {} counts per period (top = {}) -> {:.3} Hz ({:+.0} ppm)",
                frequency(self.clock()),
                t.divider,
                t.counts,
                t.counts - 1,
                t.actual_hz,
                t.error_ppm(f)
            ),
        })
    }
}

#[derive(Template)]
#[template(path = "c/cortex-m4/main.c")]
struct MainC<'a> {
    banner: Vec<String>,
    name: &'a str,
    systick_load: u64,
    systick_doc: String,
    pwm_period: String,
    reads: Vec<String>,
    writes: Vec<String>,
    /// The model has tunable constants: a RAM parameter block.
    has_params: bool,
    link: bool,
    serial_divider: u32,
    serial_doc: String,
}

#[derive(Template)]
#[template(path = "c/cortex-m4/Makefile", ext = "txt")]
struct Makefile<'a> {
    name: &'a str,
    version: &'a str,
    arch_flags: String,
    cflags: String,
    ldflags: String,
    /// The rip link's rip_link.c is compiled with the core.
    link: bool,
}

#[derive(Template)]
#[template(path = "c/cortex-m4/README.md")]
struct Readme<'a> {
    name: &'a str,
    title: String,
    version: &'a str,
    file: String,
    sha256: &'a str,
    facts: Vec<String>,
}

/// The files copied as they are.
pub const STARTUP_C: &str = include_str!("../../../templates/c/cortex-m4/startup.c");
/// The memory map.
pub const LINKER: &str = include_str!("../../../templates/c/cortex-m4/mps2-an386.ld");
/// The board layer's interface.
pub const BOARD_H: &str = include_str!("../../../templates/c/cortex-m4/board.h");
/// The board layer on mps2-an386.
pub const BOARD_C: &str = include_str!("../../../templates/c/cortex-m4/board_mps2.c");
/// What the rip link needs of the chip (interrupts off around a parameter write).
pub const LINK_PORT_H: &str = include_str!("../../../templates/c/cortex-m4/rip_link_port.h");
/// The PIL link's UART and timer.
pub const PIL_PORT_H: &str = include_str!("../../../templates/c/cortex-m4/rip_pil_port.h");

/// `n` of a channel named `PREFIXn`, below `count`.
fn numbered(name: &str, prefix: &str, first: u32, count: u32) -> Option<u32> {
    let n: u32 = name.strip_prefix(prefix)?.parse().ok()?;
    (first..first + count).contains(&n).then_some(n)
}

/// SysTick's reload for `period` at `clock` Hz, and its description.
fn systick(period: f64, clock: u64) -> Result<(u64, String), CodegenError> {
    let ticks = (period * clock as f64).round();
    if !(2.0..=f64::from(1u32 << 24)).contains(&ticks) {
        return Err(CodegenError::invalid(format!(
            "the period {} cannot be timed by the 24-bit SysTick at {}",
            duration(period),
            frequency(clock as f64)
        ))
        .with_help("SysTick reaches at most 2^24 processor clocks"));
    }
    let actual = ticks / clock as f64;
    Ok((
        ticks as u64 - 1,
        format!(
            "{} * {} - 1 = {}: every {} ({:+.0} ppm)",
            frequency(clock as f64),
            duration(period),
            ticks as u64 - 1,
            duration(actual),
            (actual - period) / period * 1e6
        ),
    ))
}

/// The firmware files for `prog`.
pub fn firmware(prog: &Program, target: &TargetDesc, meta: &Meta) -> Result<Vec<Marked>, CodegenError> {
    let name = prog.name.as_str();
    let info = Info::new(target);
    let clock = target.cpu.clock_hz;
    let (systick_load, systick_doc) = systick(prog.period, clock)?;
    let mut facts =
        vec![format!("Step: SysTick from the {} processor clock, LOAD = {systick_doc}", frequency(clock as f64))];

    let mut reads = Vec::new();
    for s in &prog.sensors {
        let field = &prog.inputs[s.field].name;
        match s.adc_bits {
            Some(bits) => {
                let ch = numbered(&s.channel, "ADC", 0, 8).ok_or_else(|| {
                    CodegenError::at_block(
                        &s.origin.id,
                        s.origin.line,
                        format!("`{}` is not a Cortex-M4 board ADC input", s.channel.escape_debug()),
                    )
                    .with_help("use ADC0..ADC7 (ADC1_IN0..7 on an STM32F4)")
                })?;
                let max = target.adc.as_ref().map_or(12, |a| a.bits);
                if bits > max {
                    return Err(CodegenError::at_block(
                        &s.origin.id,
                        s.origin.line,
                        format!("the board ADC has {max} bits, not {bits}"),
                    ));
                }
                reads.push(format!("inputs.{field} = rip_board_adc_read({ch}u); /* {} */", s.channel));
                facts.push(format!("ADC: {} -> rip_board_adc_read({ch}) into {field}", s.channel));
            }
            None => {
                let ch = numbered(&s.channel, "ENC", 0, 2).ok_or_else(|| {
                    CodegenError::at_block(
                        &s.origin.id,
                        s.origin.line,
                        format!("`{}` is not a Cortex-M4 board encoder input", s.channel.escape_debug()),
                    )
                    .with_help("use ENC0 or ENC1 (TIM2/TIM5 in encoder mode on an STM32F4)")
                })?;
                reads.push(format!("inputs.{field} = rip_board_encoder_read({ch}u); /* {} */", s.channel));
                facts.push(format!("Encoder: {} -> rip_board_encoder_read({ch}) into {field}", s.channel));
            }
        }
    }

    let mut writes = Vec::new();
    let mut used = Vec::new();
    let mut pwm_period = "0u".to_string();
    for br in &prog.bridges {
        let err = |m: String| CodegenError::at_block(&br.origin.id, br.origin.line, m);
        let t = info.timing(br.pwm_frequency).map_err(err)?;
        let mut pins = Vec::new();
        for p in [&br.pin_a, &br.pin_b, &br.pin_enable] {
            let n = numbered(p, "PWM", 1, 4)
                .ok_or_else(|| err(format!("`{}` is not a board PWM output (PWM1..PWM4)", p.escape_debug())))?;
            if used.contains(&n) {
                return Err(err(format!("PWM{n} is used twice")));
            }
            used.push(n);
            pins.push(n);
        }
        let out = |i: usize| format!("outputs.{}", prog.outputs[i].name);
        let dir = [(pins[0], out(br.a), &br.pin_a, "forward"), (pins[1], out(br.b), &br.pin_b, "reverse")];
        writes.extend(super::comment_lines(
            &format!(
                "{}: the direction pin turning off is released before the other is set, so {} and {} are \
                 never on together",
                br.origin.id, br.pin_a, br.pin_b
            ),
            4,
        ));
        for (n, o, pin, what) in &dir {
            writes.push(format!("if (!{o}) {{ rip_board_pin_write({n}u, false); }} /* {pin}: {what} off */"));
        }
        for (n, o, pin, what) in &dir {
            writes.push(format!("if ({o}) {{ rip_board_pin_write({n}u, true); }} /* {pin}: {what} */"));
        }
        writes.push(format!("rip_board_pwm_write({}u, {}); /* {}: duty */", pins[2], out(br.duty), br.pin_enable));
        pwm_period = format!("{}_{}", name.to_uppercase(), prog.params[br.period].name);
        facts.push(format!(
            "PWM: {}: {} forward, {} reverse, {} duty; {} -> {} counts at {} / {} ({:.3} Hz, {:+.0} ppm)",
            br.origin.id,
            br.pin_a,
            br.pin_b,
            br.pin_enable,
            frequency(br.pwm_frequency),
            t.counts,
            frequency(info.clock()),
            t.divider,
            t.actual_hz,
            t.error_ppm(br.pwm_frequency)
        ));
    }

    let banner = super::main_banner(
        &[format!(" main.c - Cortex-M4F firmware of `{name}`, generated by rip {}.", meta.version)],
        prog,
        meta,
        &facts,
    );
    let (serial_divider, serial_doc) = match (&prog.link, &target.serial) {
        (Some(link), Some(serial)) => {
            let (div, actual) = serial.divider(link.baud).map_err(CodegenError::invalid)?;
            (div, format!("{}: {} baud, PCLK / {div} = {actual:.0}", serial.name, link.baud))
        }
        (Some(_), None) => return Err(CodegenError::invalid("the Cortex-M4 target has no serial port")),
        (None, _) => (0, String::new()),
    };
    let has_params = !prog.tunables.is_empty();
    let link = prog.link.is_some();
    let main = MainC {
        banner,
        name,
        systick_load,
        systick_doc,
        pwm_period,
        reads,
        writes,
        has_params,
        link,
        serial_divider,
        serial_doc,
    };
    let make = Makefile {
        name,
        version: meta.version,
        arch_flags: ARCH_FLAGS.join(" "),
        cflags: CFLAGS.join(" "),
        ldflags: LDFLAGS.join(" "),
        link: prog.link.is_some(),
    };
    let readme = Readme {
        name,
        title: comment(prog.description.as_deref().unwrap_or(name), 120),
        version: meta.version,
        file: comment(&prog.file, 90),
        sha256: &meta.sha256,
        facts: facts.iter().map(|f| comment(f, 200)).collect(),
    };
    let render = |r: Result<String, askama::Error>| r.expect("Cortex-M4 templates render");
    let mut files = vec![
        Marked { path: "main.c".into(), text: render(main.render()) },
        Marked { path: "board.h".into(), text: BOARD_H.to_string() },
        Marked { path: "board_mps2.c".into(), text: BOARD_C.to_string() },
        Marked { path: "startup.c".into(), text: STARTUP_C.to_string() },
        Marked { path: "mps2-an386.ld".into(), text: LINKER.to_string() },
        Marked { path: "rip_pil.c".into(), text: super::pil_source(prog, meta) },
        Marked { path: "rip_pil_port.h".into(), text: PIL_PORT_H.to_string() },
        Marked { path: "Makefile".into(), text: render(make.render()) },
        Marked { path: "README.md".into(), text: render(readme.render()) },
    ];
    files.extend(super::link::files(prog, meta, LINK_PORT_H, None));
    Ok(files)
}

/// The C type of an input field.
pub(crate) fn ctype(t: Scalar) -> &'static str {
    match t {
        Scalar::U16 => "uint16_t",
        Scalar::I32 | Scalar::Fixed(_) => "int32_t",
        Scalar::F32 => "float",
        Scalar::Bool => "bool",
    }
}
