//! The ATmega328P firmware (Arduino Uno, 16 MHz), at register level.
//!
//! - **Step**: Timer2 in CTC mode (WGM21), `OCR2A + 1` counts of `f_cpu / N2` per compare
//!   match, and a software postscaler of `m` matches per step: `period = m · (OCR2A + 1) · N2 /
//!   f_cpu`. The search takes the fewest matches that time the period exactly, or else the
//!   smallest error (reported).
//! - **PWM**: Timer1 fast PWM, mode 14 (TOP = ICR1), non-inverting on OC1A (PB1, Uno pin 9) and
//!   OC1B (PB2, pin 10): `f = f_cpu / (N1 · (ICR1 + 1))`; the core's duty is in counts of
//!   `ICR1 + 1`, written as `OCR1x = counts − 1` (the output is high for OCR1x + 1 counts), and 0
//!   disconnects the pin (COM1x1 = 0, low), as fast PWM cannot make 0 % otherwise.
//! - **Direction**: two GPIO pins (`PD7`, `PB0`, … any free `Pxn`), written as the Rust glue
//!   does: the pin turning off is cleared first, then the other set, each by one `cbi`/`sbi`, so
//!   the two are never high together, not for one cycle, whether or not they share a port.
//! - **Uno names**: a model may write the Uno's header names (`D7`, `D9`, `A0`); elaboration
//!   resolves them to the chip's (`targets/atmega328p.toml` `[board]`), and the comments here give
//!   both, "PD7 (Uno D7)", whichever was written.
//! - **ADC**: AVcc reference (REFS0), right-adjusted, prescaler 128 (125 kHz, within the
//!   datasheet's 50–200 kHz for 10 bits), one conversion per channel per step.

pub mod regs;

use super::pwm::{self, UpTiming};
use crate::backend::text::comment;
use crate::backend::{Meta, duration, frequency};
use crate::error::CodegenError;
use crate::lower::{PwmPeriod, TargetInfo};
use crate::program::Program;
use crate::trace::Marked;
use askama::Template;
use rip_model::ir::{Model, Watchdog};
use rip_model::target::TargetDesc;

/// Compiler flags selecting the ATmega328P.
pub const ARCH_FLAGS: &[&str] = &["-mmcu=atmega328p", "-DF_CPU=16000000UL"];
/// Optimisation and strictness (DESIGN.md's warning set), shared by the Makefile, `rip pil` and
/// the reference bench.
pub const CFLAGS: &[&str] = &[
    "-std=c99",
    "-Os",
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
/// Link flags (after the sources).
pub const LDFLAGS: &[&str] = &["-Wl,--gc-sections"];

/// Timer1's clock dividers (CS12:0 = 1…5).
const T1_DIVIDERS: &[u32] = &[1, 8, 64, 256, 1024];
/// Timer2's clock dividers (CS22:0 = 1…7).
const T2_DIVIDERS: &[u32] = &[1, 8, 32, 64, 128, 256, 1024];

/// What the rip link needs of the chip (interrupts off around a parameter write).
pub const LINK_PORT_H: &str = include_str!("../../../templates/c/atmega328p/rip_link_port.h");
/// The PIL link's USART and step bracket.
pub const PIL_PORT_H: &str = include_str!("../../../templates/c/atmega328p/rip_pil_port.h");
/// The simavr host program of the PIL link.
pub const SIMAVR_HOST_C: &str = include_str!("../../../templates/c/atmega328p/rip_simavr_host.c");

/// What lowering needs from the ATmega328P: Timer1's TOP.
pub struct Info<'t> {
    target: &'t TargetDesc,
}

impl<'t> Info<'t> {
    /// For the ATmega328P description.
    pub fn new(target: &'t TargetDesc) -> Self {
        Info { target }
    }

    fn clock(&self) -> f64 {
        pwm::timer_clock_hz(self.target)
    }

    fn timing(&self, f: f64) -> Result<UpTiming, String> {
        pwm::up(self.clock(), f, T1_DIVIDERS)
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
                "Timer1 fast PWM, ICR1 = f_cpu / (N * f_pwm) - 1 = {} / ({} * {}) - 1 = {} -> {:.3} Hz ({:+.0} ppm)",
                frequency(self.clock()),
                t.divider,
                frequency(f),
                t.counts - 1,
                t.actual_hz,
                t.error_ppm(f)
            ),
        })
    }
}

/// Timer2's set-up for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTimer {
    /// Clock divider N2.
    pub divider: u32,
    /// OCR2A.
    pub ocr: u32,
    /// Compare matches per step.
    pub matches: u32,
    /// The period this gives, s.
    pub actual: f64,
}

/// Timer2 CTC for `period` at `clock` Hz: the fewest compare matches per step that time it
/// exactly, else the set-up with the smallest error.
pub fn step_timer(clock: f64, period: f64) -> Result<StepTimer, String> {
    let mut best: Option<StepTimer> = None;
    for matches in 1..=65535u32 {
        for &d in T2_DIVIDERS {
            let counts = (clock * period / (f64::from(d) * f64::from(matches))).round();
            if !(1.0..=256.0).contains(&counts) {
                continue;
            }
            let actual = f64::from(matches) * counts * f64::from(d) / clock;
            let t = StepTimer { divider: d, ocr: counts as u32 - 1, matches, actual };
            if (actual - period).abs() <= period * 1e-12 {
                return Ok(t);
            }
            if best.is_none_or(|b| (actual - period).abs() < (b.actual - period).abs()) {
                best = Some(t);
            }
        }
    }
    match best {
        Some(b) if ((b.actual - period) / period).abs() <= pwm::MAX_ERROR => Ok(b),
        _ => Err(format!("Timer2 cannot time {} within 1 %", duration(period))),
    }
}

/// A GPIO pin `Pxn`.
struct Gpio {
    port: char,
    bit: u32,
}

fn gpio(name: &str) -> Option<Gpio> {
    match name {
        "OC1A" => return Some(Gpio { port: 'B', bit: 1 }),
        "OC1B" => return Some(Gpio { port: 'B', bit: 2 }),
        _ => {}
    }
    let rest = name.strip_prefix('P')?;
    let mut chars = rest.chars();
    let port = chars.next().filter(|c| matches!(c, 'B' | 'C' | 'D'))?;
    let bit: u32 = chars.as_str().parse().ok()?;
    let valid = match port {
        'B' => bit < 6,
        'C' => bit < 6,
        _ => bit < 8,
    };
    valid.then_some(Gpio { port, bit })
}

#[derive(Template)]
#[template(path = "c/atmega328p/main.c")]
struct MainC<'a> {
    banner: Vec<String>,
    name: &'a str,
    t2_matches: u32,
    has_adc: bool,
    setup: Vec<String>,
    reads: Vec<String>,
    writes: Vec<String>,
    /// The model has tunable constants: a RAM parameter block.
    has_params: bool,
    link: bool,
    /// The safe state's lines: every bridge input off.
    off: Vec<String>,
    /// The driver's fault input, if wired.
    trip: Option<TripC>,
    /// With a power-up calibration and PB5 free: the C condition of a failed calibration, which
    /// sets the status pin PB5.
    status: Option<String>,
    /// The serviced watchdog, unless the model turns it off.
    watchdog: Option<Wdt>,
    /// USART0's receive ring, bytes.
    rx_size: u32,
    rx_doc: String,
    /// Other interrupts run during the step (the link's receive, the trip).
    nested: bool,
    nested_doc: String,
}

/// The trip input's ISR.
struct TripC {
    /// `PD2 (Uno D2)`.
    pin_doc: String,
    /// INT0 or INT1.
    int: u32,
    edge_doc: &'static str,
}

/// The watchdog's set-up.
struct Wdt {
    /// avr-libc's `WDTO_*` name for WDP3:0.
    wdto: &'static str,
    doc: String,
}

/// The WDT's time-out for WDP3:0 = `n` (0…9): 2K · 2^n cycles of its 128 kHz oscillator, the
/// datasheet's typical figure at VCC = 5 V (DS40002061A 11.9, WDTCSR, Table 11-2: 16 ms … 8 s).
pub fn wdt_timeout(n: u32) -> f64 {
    2048.0 * f64::from(1u32 << n) / 128_000.0
}

/// The serviced watchdog's WDP3:0 for `period`: the shortest time-out of at least two periods,
/// so one late step does not reset the chip but a stopped one does; `None` if even 8 s is
/// shorter (`rip check` refuses such a model, `rip-model`'s elaborate/hardware.rs).
pub fn watchdog_for(period: f64) -> Option<u32> {
    (0..10).find(|&n| wdt_timeout(n) >= 2.0 * period)
}

/// USART0's receive ring: the bytes of one control period at `baud` (8N1, 10 bits a byte), a
/// power of two from 16 to 128 (its counters are bytes, and a full ring must be told from an
/// empty one). Returns the size and the time it covers, s.
pub fn rx_ring(baud: u32, period: f64) -> (u32, f64) {
    let byte = 10.0 / f64::from(baud);
    let need = (period / byte).ceil().max(1.0) as u32;
    let size = need.next_power_of_two().clamp(16, 128);
    (size, f64::from(size) * byte)
}

#[derive(Template)]
#[template(path = "c/atmega328p/Makefile", ext = "txt")]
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
#[template(path = "c/atmega328p/platformio.ini")]
struct PlatformioIni<'a> {
    name: &'a str,
    version: &'a str,
    build_flags: Vec<&'static str>,
}

/// The PlatformIO project's folder inside the ATmega328P output.
pub const PLATFORMIO_DIR: &str = "platformio";

/// The firmware again as a PlatformIO project for the Uno, in [`PLATFORMIO_DIR`]:
/// `platformio.ini`, `src/` (the firmware's and the PIL build's mains, the core), `include/`
/// (the core's and the PIL port's headers). `files` are the core and [`firmware`]'s files, whose
/// text is reused as is.
pub fn platformio(name: &str, meta: &Meta, files: &[Marked]) -> Vec<Marked> {
    let ini =
        PlatformioIni { name, version: meta.version, build_flags: CFLAGS.iter().chain(LDFLAGS).copied().collect() };
    let mut out = vec![Marked {
        path: format!("{PLATFORMIO_DIR}/platformio.ini"),
        text: ini.render().expect("platformio.ini renders"),
    }];
    let (core_c, core_h) = (format!("{name}.c"), format!("{name}.h"));
    for f in files {
        let folder =
            if f.path == core_h || ["rip_pil_port.h", "rip_link.h", "rip_link_port.h"].contains(&f.path.as_str()) {
                "include"
            } else if f.path == core_c || ["main.c", "rip_pil.c", "rip_link.c"].contains(&f.path.as_str()) {
                "src"
            } else {
                continue;
            };
        out.push(Marked { path: format!("{PLATFORMIO_DIR}/{folder}/{}", f.path), text: f.text.clone() });
    }
    out
}

#[derive(Template)]
#[template(path = "c/atmega328p/README.md")]
struct Readme<'a> {
    name: &'a str,
    title: String,
    version: &'a str,
    file: String,
    sha256: &'a str,
    facts: Vec<String>,
}

fn cs_bits(divider: u32, table: &[u32]) -> u32 {
    table.iter().position(|&d| d == divider).map_or(0, |i| i as u32 + 1)
}

/// The hbridge `id`'s trip input, if the model wires one: (pin, active low).
fn trip_of(model: &Model, id: &str) -> Option<(String, bool)> {
    model.blocks.iter().find(|b| b.id == id).and_then(|b| match &b.kind {
        rip_model::ir::BlockKind::HBridge { params, .. } => params.trip.as_ref().map(|t| (t.pin.clone(), t.active_low)),
        _ => None,
    })
}

/// The firmware files for `prog`.
pub fn firmware(model: &Model, prog: &Program, target: &TargetDesc, meta: &Meta) -> Result<Vec<Marked>, CodegenError> {
    let name = prog.name.as_str();
    let info = Info::new(target);
    let clock = target.cpu.clock_hz as f64;
    let st = step_timer(target.timer.as_ref().map_or(clock, |t| t.clock_hz as f64), prog.period)
        .map_err(CodegenError::invalid)?;
    let err_ppm = (st.actual - prog.period) / prog.period * 1e6;
    let mut facts = vec![format!(
        "Step: Timer2 CTC, N2 = {}, OCR2A = {}, {} matches per step: {} * ({} + 1) * {} / {} = {} ({err_ppm:+.0} ppm)",
        st.divider,
        st.ocr,
        st.matches,
        st.matches,
        st.ocr,
        st.divider,
        frequency(clock),
        duration(st.actual)
    )];
    let mut setup = vec![
        "cli();".to_string(),
        format!("TCCR2A = (uint8_t)(1u << WGM21); /* CTC, TOP = OCR2A */"),
        format!("OCR2A = {}u;", st.ocr),
        format!("TCCR2B = {}u; /* CS22:0: clk / {} */", cs_bits(st.divider, T2_DIVIDERS), st.divider),
        "TIMSK2 = (uint8_t)(1u << OCIE2A);".to_string(),
    ];

    let mut reads = Vec::new();
    if !prog.sensors.is_empty() {
        setup.push("ADCSRA = (uint8_t)((1u << ADEN) | 7u); /* ADC on, clk / 128 = 125 kHz */".to_string());
    }
    let mut didr = 0u32;
    for s in &prog.sensors {
        let field = &prog.inputs[s.field].name;
        let e = |m: String| CodegenError::at_block(&s.origin.id, s.origin.line, m);
        let Some(bits) = s.adc_bits else {
            return Err(e(format!("`{}`: the ATmega328P firmware has no encoder input", s.channel.escape_debug()))
                .with_help("read the encoder on another target, or use a potentiometer on ADC0..ADC5"));
        };
        let ch: u32 = s
            .channel
            .strip_prefix("ADC")
            .and_then(|n| n.parse().ok())
            .filter(|n| *n < 6)
            .ok_or_else(|| e(format!("`{}` is not an ATmega328P ADC input", s.channel.escape_debug())))
            .map_err(|e| e.with_help("use ADC0..ADC5"))?;
        if bits != 10 {
            return Err(e(format!("the ATmega328P ADC has 10 bits, not {bits}")).with_help("set `bits = 10`"));
        }
        didr |= 1 << ch;
        reads.push(format!("inputs.{field} = rip_adc_read({ch}u); /* {}, AVcc reference */", target.label(&s.channel)));
        facts.push(format!(
            "ADC: {} on PC{ch}, AVcc reference (ADMUX = 0x{:02X}), right-adjusted, ADC clock 125 kHz: 13 ADC clocks = 104 us per conversion",
            target.label(&s.channel),
            0x40 | ch
        ));
    }
    if didr != 0 {
        setup.push(format!("DIDR0 = 0x{didr:02X}u; /* digital input buffers off on the ADC pins */"));
    }

    let mut writes = Vec::new();
    let mut used: Vec<(char, u32)> = Vec::new();
    let mut timer1: Option<(f64, UpTiming)> = None;
    let mut com_bits = Vec::new();
    let mut off = Vec::new();
    let mut trip = None;
    for br in &prog.bridges {
        let err = |m: String| CodegenError::at_block(&br.origin.id, br.origin.line, m);
        let t = info.timing(br.pwm_frequency).map_err(err)?;
        if let Some((f, _)) = timer1 {
            if f != br.pwm_frequency {
                return Err(err(format!("Timer1 makes one PWM frequency: every hbridge must use {}", frequency(f))));
            }
        }
        timer1 = Some((br.pwm_frequency, t));
        let (oc, com) = match br.pin_enable.as_str() {
            "OC1A" => ('A', "COM1A1"),
            "OC1B" => ('B', "COM1B1"),
            other => {
                return Err(err(format!("`{}`: the duty must be on OC1A or OC1B (Timer1)", other.escape_debug())));
            }
        };
        let mut pins = Vec::new();
        for p in [&br.pin_a, &br.pin_b, &br.pin_enable] {
            let g = gpio(p).ok_or_else(|| {
                err(format!(
                    "`{}` is not an ATmega328P pin (PB0..PB5, PC0..PC5, PD2..PD7, OC1A, OC1B)",
                    p.escape_debug()
                ))
            })?;
            if (g.port == 'D' && g.bit < 2) || used.contains(&(g.port, g.bit)) {
                return Err(err(format!("{p} is taken (used twice, or PD0/PD1 of the USART)")));
            }
            used.push((g.port, g.bit));
            setup.push(format!("DDR{} |= (uint8_t)(1u << {}); /* {}: output */", g.port, g.bit, target.label(p)));
            pins.push(g);
        }
        com_bits.push(com);
        let out = |i: usize| format!("outputs.{}", prog.outputs[i].name);
        let dir = [(&pins[0], out(br.a), "forward"), (&pins[1], out(br.b), "reverse")];
        // The writes sit inside `if (rip_tripped == 0u)` when there is a trip input: 8 columns.
        writes.extend(super::comment_lines(
            &format!(
                "{}: the direction pin turning off is released before the other is set, so P{}{} and P{}{} are \
                 never high together",
                br.origin.id, pins[0].port, pins[0].bit, pins[1].port, pins[1].bit
            ),
            8,
        ));
        for (g, o, what) in &dir {
            writes.push(format!(
                "if (!{o}) {{ PORT{p} &= (uint8_t)~(1u << {b}); }} /* P{p}{b}: {what} off */",
                p = g.port,
                b = g.bit
            ));
        }
        for (g, o, what) in &dir {
            writes.push(format!(
                "if ({o}) {{ PORT{p} |= (uint8_t)(1u << {b}); }} /* P{p}{b}: {what} */",
                p = g.port,
                b = g.bit
            ));
        }
        for g in &pins[..2] {
            off.push(format!("PORT{p} &= (uint8_t)~(1u << {b}); /* P{p}{b}: direction off */", p = g.port, b = g.bit));
        }
        if let Some(t) = trip_of(model, &br.origin.id) {
            if trip.is_some() {
                return Err(err("one trip input per firmware: the hbridges share it".to_string()));
            }
            trip = Some(t);
        }
        let duty = out(br.duty);
        writes.extend([
            format!("/* {}: duty */", target.label(&br.pin_enable)),
            format!("if ({duty} == 0u) {{"),
            format!("    TCCR1A &= (uint8_t)~(1u << {com});"),
            "} else {".to_string(),
            format!("    OCR1{oc} = (uint16_t)({duty} - 1u);"),
            format!("    TCCR1A |= (uint8_t)(1u << {com});"),
            "}".to_string(),
        ]);
        facts.push(format!(
            "PWM: {}: {} forward, {} reverse (GPIO), duty on {} (Timer1 OCR1{oc} = counts - 1; 0 disconnects the pin)",
            br.origin.id,
            target.label(&br.pin_a),
            target.label(&br.pin_b),
            target.label(&br.pin_enable)
        ));
    }
    if !com_bits.is_empty() {
        let bits: Vec<String> = com_bits.iter().map(|c| format!("(1u << {c})")).collect();
        let mask = if bits.len() == 1 { bits[0].clone() } else { format!("({})", bits.join(" | ")) };
        off.splice(
            0..0,
            [
                "/* Timer1's compare outputs disconnected: PORTB drives them low */".to_string(),
                format!("TCCR1A &= (uint8_t)~{mask};"),
            ],
        );
    }
    if let Some((f, t)) = timer1 {
        setup.push(format!("ICR1 = {}u; /* TOP: {} */", t.counts - 1, frequency(t.actual_hz)));
        setup.push("TCCR1A = (uint8_t)(1u << WGM11); /* fast PWM mode 14 (TOP = ICR1), pins disconnected */".into());
        setup.push(format!(
            "TCCR1B = (uint8_t)((1u << WGM13) | (1u << WGM12) | {}u); /* CS12:0: clk / {} */",
            cs_bits(t.divider, T1_DIVIDERS),
            t.divider
        ));
        facts.push(format!(
            "Timer1: fast PWM mode 14, N1 = {}, ICR1 = {} -> {:.3} Hz for {} ({:+.0} ppm); duty resolution 1/{}",
            t.divider,
            t.counts - 1,
            t.actual_hz,
            frequency(f),
            t.error_ppm(f),
            t.counts
        ));
    }

    let trip = match trip {
        None => None,
        Some((pin, active_low)) => {
            let g = gpio(&pin).filter(|g| g.port == 'D' && (g.bit == 2 || g.bit == 3)).ok_or_else(|| {
                CodegenError::invalid(format!(
                    "`{}`: the ATmega328P trips on INT0 (PD2) or INT1 (PD3)",
                    pin.escape_debug()
                ))
            })?;
            if used.contains(&(g.port, g.bit)) {
                return Err(CodegenError::invalid(format!("{pin} is the trip input and a bridge pin")));
            }
            let int = g.bit - 2;
            let label = target.label(&pin);
            // EICRA's ISCn1:0 (DS 13.2, EICRA, Table 13-2): 10 the falling edge, 11 the rising edge.
            let (isc, edge_doc) = if active_low {
                (format!("(1u << ISC{int}1)"), "falling edge: the fault pulls it low")
            } else {
                (format!("((1u << ISC{int}1) | (1u << ISC{int}0))"), "rising edge: the fault drives it high")
            };
            if active_low {
                // First in the set-up: the pull-up has the rest of it to raise the pin.
                setup.insert(
                    0,
                    format!(
                        "PORTD |= (uint8_t)(1u << {}); /* {label}: input with pull-up (DS 14.2) for the open-drain fault output */",
                        g.bit
                    ),
                );
            }
            setup.push(format!("EICRA = (uint8_t){isc}; /* INT{int}: {edge_doc} (DS 13.2, EICRA) */"));
            setup.push(format!(
                "EIFR = (uint8_t)(1u << INTF{int}); /* a stale flag cleared (written 1, DS 13.2, EIFR) */"
            ));
            setup.push(format!("EIMSK = (uint8_t)(1u << INT{int}); /* DS 13.2, EIMSK */"));
            let level = if active_low { "== 0u" } else { "!= 0u" };
            setup.push(format!(
                "if ((PIND & (1u << {})) {level}) {{ rip_tripped = 1u; }} /* a fault already there at start-up: no edge comes */",
                g.bit
            ));
            facts.push(format!(
                "Trip: {label} (INT{int}, {edge_doc}) turns the bridge off in its interrupt and latches until reset"
            ));
            Some(TripC { pin_doc: label, int, edge_doc })
        }
    };

    // The calibration's status pin: PB5, the Uno's D13 and its on-board LED "L", unless the
    // model has put a bridge pin there.
    let failed = prog.calibration.as_ref().map_or(&[][..], |c| c.failed.as_slice());
    let status = if failed.is_empty() {
        None
    } else if used.contains(&('B', 5)) {
        facts.push(
            "Calibration status: no status pin, as PB5 (Uno D13, the on-board LED) is a bridge pin; the telemetry flag says it"
                .to_string(),
        );
        None
    } else {
        setup.push(format!(
            "DDRB |= (uint8_t)(1u << 5); /* {}: a failed calibration's LED, an output, low (DS 14.2) */",
            target.label("PB5")
        ));
        facts.push(format!(
            "Calibration status: {} (the Uno's on-board LED) goes high, latched, when a power-up calibration fails",
            target.label("PB5")
        ));
        let any: Vec<String> = failed.iter().map(|&f| format!("controller.{}", prog.state[f].name)).collect();
        Some(any.join(" || "))
    };

    let mut rx = (0, 0.0);
    if let Some(link) = &prog.link {
        let serial =
            target.serial.as_ref().ok_or_else(|| CodegenError::invalid("the ATmega328P has no serial port"))?;
        let (ubrr, actual) = serial.divider(link.baud).map_err(CodegenError::invalid)?;
        setup.push(format!("UBRR0 = {ubrr}u; /* {} baud: f_cpu / (8 * (UBRR0 + 1)) = {actual:.0} */", link.baud));
        setup.push("UCSR0A = (uint8_t)(1u << U2X0); /* double speed */".to_string());
        setup.push("UCSR0C = (uint8_t)((1u << UCSZ01) | (1u << UCSZ00)); /* 8N1 */".to_string());
        setup.push("/* the rip link on PD0 (RXD), PD1 (TXD); receive interrupt */".to_string());
        setup.push("UCSR0B = (uint8_t)((1u << RXCIE0) | (1u << RXEN0) | (1u << TXEN0));".to_string());
        rx = rx_ring(link.baud, prog.period);
        facts.push(format!(
            "Link: USART0 at {} baud (UBRR0 = {ubrr}, U2X0: {actual:.0} baud), telemetry every {} steps (rip_link.c)",
            link.baud, link.decimation
        ));
    }
    let (rx_size, rx_cover) = rx;
    let rx_doc = format!(
        "{rx_size} bytes: {} of bytes at {} baud, one every {}",
        duration(rx_cover),
        prog.link.as_ref().map_or(0, |l| l.baud),
        duration(10.0 / f64::from(prog.link.as_ref().map_or(1, |l| l.baud)))
    );
    if prog.link.is_some() {
        facts.push(format!("Receive: USART0's interrupt into a ring of {rx_doc}; the step runs with interrupts on"));
    }
    let serviced = model.target.as_ref().is_none_or(|t| t.watchdog == Watchdog::Serviced);
    let watchdog = if serviced {
        let n = watchdog_for(prog.period).ok_or_else(|| {
            CodegenError::invalid(format!(
                "the watchdog times out after 8 s at most; the period {} is too long to service it every step",
                duration(prog.period)
            ))
            .with_help("set `watchdog = \"off\"` in [target], or use a shorter period")
        })?;
        let doc = format!(
            "WDP3:0 = {n}, {} typical, {:.1} periods (DS 11.9, WDTCSR, Table 11-2)",
            duration(wdt_timeout(n)),
            wdt_timeout(n) / prog.period
        );
        facts.push(format!(
            "Watchdog: system reset, {} cycles of its 128 kHz oscillator = {} typical ({:.1} periods), WDR after each completed step",
            2048u32 << n,
            duration(wdt_timeout(n)),
            wdt_timeout(n) / prog.period
        ));
        Some(Wdt { wdto: regs::WDTO[n as usize].0, doc })
    } else {
        facts.push("Watchdog: off (`watchdog = \"off\"`), turned off before the C run-time".to_string());
        None
    };
    let mut nested = Vec::new();
    if prog.link.is_some() {
        nested.push("USART0's receive".to_string());
    }
    if let Some(t) = &trip {
        nested.push(format!("INT{}, the trip,", t.int));
    }
    let nested_doc = format!("{} interrupt runs during it", nested.join(" and "));
    let banner = super::main_banner(
        &[format!(" main.c - ATmega328P firmware of `{name}`, generated by rip {}.", meta.version)],
        prog,
        meta,
        &facts,
    );
    let has_trip = trip.is_some();
    let main = MainC {
        banner,
        name,
        t2_matches: st.matches,
        has_adc: !prog.sensors.is_empty(),
        setup,
        reads,
        writes,
        has_params: !prog.tunables.is_empty(),
        link: prog.link.is_some(),
        off,
        trip,
        status,
        watchdog,
        rx_size,
        rx_doc,
        nested: !nested.is_empty(),
        nested_doc,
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
    let render = |r: Result<String, askama::Error>| r.expect("ATmega328P templates render");
    let mut files = vec![
        Marked { path: "main.c".into(), text: render(main.render()) },
        Marked { path: "rip_pil.c".into(), text: super::pil_source(prog, meta) },
        Marked { path: "rip_pil_port.h".into(), text: PIL_PORT_H.to_string() },
        Marked { path: "rip_simavr_host.c".into(), text: SIMAVR_HOST_C.to_string() },
        Marked { path: "Makefile".into(), text: render(make.render()) },
        Marked { path: "README.md".into(), text: render(readme.render()) },
    ];
    // main.c's `volatile uint8_t rip_tripped`, for the telemetry's tripped flag.
    files.extend(super::link::files(prog, meta, LINK_PORT_H, has_trip.then_some("uint8_t")));
    Ok(files)
}

#[cfg(test)]
mod tests {
    #[test]
    fn ten_ms_is_exact_with_five_matches() {
        let t = super::step_timer(16e6, 0.01).unwrap();
        assert_eq!((t.divider, t.ocr, t.matches), (128, 249, 5));
        assert_eq!(t.actual, 0.01);
    }

    #[test]
    fn the_watchdog_gets_the_shortest_timeout_of_at_least_two_periods() {
        use super::{watchdog_for, wdt_timeout};
        assert_eq!(wdt_timeout(0), 0.016);
        assert_eq!(wdt_timeout(9), 8.192);
        assert_eq!(watchdog_for(0.008), Some(0), "16 ms is two 8 ms periods");
        assert_eq!(watchdog_for(0.0081), Some(1));
        assert_eq!(watchdog_for(0.010), Some(1), "32 ms for the examples' 10 ms");
        assert_eq!(watchdog_for(4.096), Some(9));
        assert_eq!(watchdog_for(4.1), None);
    }

    #[test]
    fn the_receive_ring_holds_a_period_of_bytes_up_to_128() {
        use super::rx_ring;
        assert_eq!(rx_ring(250_000, 0.010), (128, 128.0 * 40e-6));
        assert_eq!(rx_ring(250_000, 0.002), (64, 64.0 * 40e-6), "50 bytes in 2 ms");
        assert_eq!(rx_ring(9600, 0.010).0, 16, "10 bytes, at least 16");
    }
}
