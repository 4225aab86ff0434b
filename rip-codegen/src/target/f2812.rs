//! The TMS320F2812 firmware (eZdsp F2812): what the paper set up by hand in Simulink's C281x
//! blocks and Code Composer Studio.
//!
//! `code_start` disables the watchdog before the C run-time, as TI's code-start branch does.
//! Start-up sets every static by code (COFF does not zero them), copies `ramfuncs` from flash to
//! L0 SARAM, sets the flash wait states from RAM, locks the PLL at 150 MHz, clocks EV-A, the ADC
//! and SCI-A, and at its end enables the watchdog (serviced every step) unless the model turns
//! it off. The ADC converts the model's channels continuously on SEQ1;
//! EV-A GP Timer 1 counts up/down at the bridges' PWM frequency; CPU Timer 0 interrupts once per
//! period, and its ISR (in `ramfuncs`) reads the ADC results (`ADCRESULTn >> 4`: the F2812's
//! results are left-justified) and the QEP count, calls `NAME_step`, and writes the compare
//! registers and the pin actions (ACTRA).
//!
//! ## PWM and the paper's Table I
//! GP Timer 1 counts 0 → T1PR → 0 (continuous up/down), so f_pwm = HSPCLK / 2^TPS / (2·T1PR).
//! A compare output set *active high* is high while T1CNT ≥ CMPRx, so a duty d needs
//! CMPRx = T1PR − d·T1PR; the core's output is d·T1PR in counts (rounded), and the ISR writes
//! `CMPRx = T1PR − counts`. Duty 0 is written as *forced low* in ACTRA. Full duty is never
//! *forced high*: a forced level survives a debugger halt, so 100 % is written as CMPRx = 1
//! ((T1PR − 1) / T1PR), which keeps the enable low at T1CNT = 0, where the halted timer stops
//! (see [`facts`]).
//!
//! Table I sets PWM1 active high and PWM2 active low on one compare (CMPR1), with the input W1 at
//! 100 % (PWM1 high, PWM2 low: forward) or 0 % (PWM1 low, PWM2 high: reverse). At those settings
//! the two pins are constant levels, and the firmware writes exactly those levels as forced
//! high/low actions. The third state, both low while the bridge is off, is one Table I cannot
//! express; the firmware adds it (the MC33887 also turns off with its enable low). PWM4, the
//! enable, is CMPR2's second output, active high, carrying the duty (Table I's W2).
//!
//! ## Files
//! `rip_f281x_regs.h` is printed by [`regs`] from the register table; `main.c`, `README.md`,
//! `rip_firmware.h` and `NAME.projectspec` (the CCS project) from their templates;
//! `rip_f281x_regs.c`, `rip_codestart.asm` and `F2812.cmd` are copied as they are.

pub mod regs;
pub mod sources;

use super::pwm::{self, PwmTiming};
use crate::backend::text::comment;
use crate::backend::{Meta, duration, frequency};
use crate::error::CodegenError;
use crate::lower::{PwmPeriod, TargetInfo};
use crate::program::{Program, Scalar};
use crate::trace::{Marked, mark};
use askama::Template;
use rip_model::ir::{Model, Watchdog};
use rip_model::plant::params::Measured;
use rip_model::target::TargetDesc;

/// The watchdog's dividers after OSCCLK / 512, by WDPS (SPRU078: WDPS = 000 and 001 both
/// divide by 1); its 8-bit counter resets the chip after 256 of those clocks.
const WATCHDOG_DIVIDERS: [(u32, &str); 7] =
    [(1, "001"), (2, "010"), (4, "011"), (8, "100"), (16, "101"), (32, "110"), (64, "111")];

/// What lowering needs from the F2812: the GP Timer 1 period.
pub struct Info<'t> {
    target: &'t TargetDesc,
}

impl<'t> Info<'t> {
    /// For the F2812 description.
    pub fn new(target: &'t TargetDesc) -> Self {
        Info { target }
    }

    fn timing(&self, frequency: f64) -> Result<PwmTiming, String> {
        let p = self.target.pwm.as_ref().ok_or("the target has no PWM")?;
        pwm::up_down(p.timer_clock_hz as f64, frequency, p.max_prescale)
    }
}

impl TargetInfo for Info<'_> {
    fn pwm_period(&self, f: f64) -> Result<PwmPeriod, String> {
        let t = self.timing(f)?;
        let clock = self.target.pwm.as_ref().map_or(0, |p| p.timer_clock_hz) as f64;
        let div = if t.prescale == 0 { String::new() } else { format!(" / {}", 1u32 << t.prescale) };
        Ok(PwmPeriod {
            counts: t.period,
            overridable: false,
            doc: format!(
                "EV-A T1PR = HSPCLK{div} / (2 * f_pwm) = {}{div} / (2 * {}) = {} -> {:.3} Hz ({:+.0} ppm)",
                frequency(clock),
                frequency(f),
                t.period,
                t.actual_hz,
                t.error_ppm(f)
            ),
        })
    }
}

/// Where an EV-A PWM pin gets its signal.
struct PwmPin {
    /// 1…6.
    n: u32,
}

impl PwmPin {
    fn parse(name: &str) -> Option<PwmPin> {
        let n: u32 = name.strip_prefix("PWM")?.parse().ok()?;
        (1..=6).contains(&n).then_some(PwmPin { n })
    }
    /// CMPR1…3.
    fn compare(&self) -> u32 {
        self.n.div_ceil(2)
    }
    /// Bit position of its CMPnACT field in ACTRA.
    fn act_shift(&self) -> u32 {
        2 * (self.n - 1)
    }
}

struct Line {
    mark: String,
    text: String,
}

#[derive(Template)]
#[template(path = "c/f2812/main.c")]
struct MainC<'a> {
    banner: Vec<String>,
    name: &'a str,
    watchdog: Option<WatchdogCfg>,
    pll_div: u64,
    hispcp: u64,
    timer_prd: u64,
    adc_channels: Vec<Line>,
    adc_max_conv: usize,
    has_adc: bool,
    has_qep: bool,
    has_pwm: bool,
    pwm_prescale: u32,
    pwm_period: String,
    t1con_stopped: String,
    t1con_running: String,
    enable_pin: String,
    /// The bridge pins, as text, and their GPIO A mask (PWMn is GPIOA(n-1)).
    bridge_pins: String,
    bridge_mask: String,
    /// A bridge's `trip` is wired to PDPINTA.
    trip: bool,
    /// EVAIFRA's flags, from the register table: the value that clears them all.
    evaifra_clear: String,
    gpamux: Vec<Line>,
    reads: Vec<Line>,
    writes: Vec<Line>,
    telemetry: Option<Telemetry>,
    /// A power-up calibration's failure, as a C expression, when the model has one: it drives
    /// the status pin XF (GPIOF14) high.
    status_pin: Option<String>,
    /// The model has tunable constants: a RAM parameter block.
    has_params: bool,
}

/// The serviced watchdog's set-up.
struct WatchdogCfg {
    /// WDCR, as C: WDCHK = 101 and WDPS.
    wdcr: String,
    /// WDPS, three binary digits.
    wdps: &'static str,
    /// The divider after OSCCLK / 512.
    divider: u32,
    /// Time to a reset without service.
    timeout: String,
    /// The control period, as text.
    period: String,
}

/// The serviced watchdog with the shortest timeout that is still at least two periods, so a
/// control step that stops running resets the chip as soon as the step's timing allows.
fn watchdog_for(period: f64, osc: f64) -> Option<WatchdogCfg> {
    let (divider, wdps) = WATCHDOG_DIVIDERS.into_iter().find(|&(d, _)| period <= watchdog_timeout(d, osc) / 2.0)?;
    let bits = u16::from_str_radix(wdps, 2).expect("binary digits");
    Some(WatchdogCfg {
        wdcr: format!("0x{:04X}u", 0x0028 | bits),
        wdps,
        divider,
        timeout: format!("{:.1} ms", watchdog_timeout(divider, osc) * 1e3),
        period: duration(period),
    })
}

/// 256 counts of OSCCLK / 512 / `divider`.
fn watchdog_timeout(divider: u32, osc: f64) -> f64 {
    256.0 * 512.0 * f64::from(divider) / osc
}

struct Telemetry {
    brr: u32,
    steps: u32,
    mark: String,
    value: String,
    /// The line's status field, the rip link's flag bits of what stopped the bridge (8 tripped,
    /// 16 a calibration failed): one C expression per cause, OR-ed together; empty when the
    /// model has neither (the line then carries the reading alone).
    status: Vec<String>,
}

#[derive(Template)]
#[template(path = "c/f2812/rip_firmware.h")]
struct FirmwareH<'a> {
    name: &'a str,
    version: &'a str,
}

#[derive(Template)]
#[template(path = "c/f2812/README.md")]
struct Readme<'a> {
    name: &'a str,
    title: String,
    version: &'a str,
    file: String,
    sha256: &'a str,
    facts: Vec<String>,
    /// The chip behaviour the safety rests on, with TI's documents ([`sources::FACTS`]).
    sources: Vec<String>,
    /// PDPINTA is the bridge's trip.
    trip: bool,
    compiler: &'static [BuildOption],
    linker: &'static [BuildOption],
    /// Fixed point and IQmath, Markdown (empty for a float32 core).
    numbers: String,
}

#[derive(Template)]
#[template(path = "c/f2812/project.projectspec")]
struct ProjectSpec<'a> {
    name: &'a str,
    version: &'a str,
    title: String,
    compiler_options: String,
    linker_options: String,
    files: Vec<ProjectFile>,
}

/// A file the CCS project copies in.
struct ProjectFile {
    path: String,
    /// Opened in the editor on import.
    open: bool,
}

/// One cl2000 option of the CCS project, and why (printed in the README beside it).
#[derive(Clone, Copy)]
pub struct BuildOption {
    /// As written on the cl2000 command line.
    pub option: &'static str,
    /// What it is for.
    pub why: &'static str,
}

/// The compiler options (TI C28x compiler, SPRU514).
pub const COMPILER_OPTIONS: &[BuildOption] = &[
    BuildOption { option: "-v28", why: "C28x CPU (--silicon_version=28)" },
    BuildOption {
        option: "-ml",
        why: "large memory model (--large_memory_model): data pointers reach the whole 22-bit space; links with rts2800_ml.lib",
    },
    BuildOption { option: "--c99", why: "the core is C99: mixed declarations, stdbool.h, stdint.h" },
    BuildOption { option: "-O2", why: "optimisation level 2 (--opt_level=2)" },
    BuildOption {
        option: "-I${PROJECT_ROOT}",
        why: "the project folder, where the headers are: rip_f281x_regs.h, rip_firmware.h and the core's",
    },
    BuildOption {
        option: "--diag_warning=225",
        why: "a call to an undeclared function is a warning, as in TI's examples",
    },
    BuildOption { option: "--display_error_number", why: "diagnostics carry their number" },
];

/// The linker options; the stack and heap sizes are in F2812.cmd.
pub const LINKER_OPTIONS: &[BuildOption] = &[
    BuildOption {
        option: "--rom_model",
        why: "-c: global data initialised from .cinit by the run-time start-up (the program runs from flash)",
    },
    BuildOption {
        option: "--entry_point=code_start",
        why: "a debugger that loads the program starts where the boot ROM does: the watchdog disable in rip_codestart.asm",
    },
    BuildOption { option: "--library=rts2800_ml.lib", why: "the large-memory-model C run-time library" },
    BuildOption { option: "--reread_libs", why: "resolve references between libraries" },
    BuildOption { option: "--warn_sections", why: "warn about sections F2812.cmd does not place" },
    BuildOption { option: "-m${ProjName}.map", why: "the link map" },
];

/// `s` as XML attribute text.
fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The register header: the compiler glue around what [`regs::print`] prints from the table.
#[derive(Template)]
#[template(path = "c/f2812/rip_f281x_regs.h")]
struct RegsH<'a> {
    version: &'a str,
    registers: String,
    externs: String,
    checks: String,
}

/// The register header for the F2812, printed from its table.
pub fn regs_header(version: &str) -> String {
    let p = regs::print(regs::table());
    let h = RegsH { version, registers: p.registers, externs: p.externs, checks: p.checks };
    h.render().expect("the register header renders")
}

/// The register definitions and the linker command file, copied as they are.
const REGS_C: &str = include_str!("../../../templates/c/f2812/rip_f281x_regs.c");
const LINKER: &str = include_str!("../../../templates/c/f2812/F2812.cmd");
const CODESTART: &str = include_str!("../../../templates/c/f2812/rip_codestart.asm");

/// The project's files besides the core, in the order the CCS project lists them.
const PROJECT_FILES: &[&str] = &[
    "main.c",
    "rip_firmware.h",
    "rip_f281x_regs.h",
    "rip_f281x_regs.c",
    "rip_codestart.asm",
    "F2812.cmd",
    "README.md",
];

fn channel_number(ch: &str) -> Option<u32> {
    let (bank, n) = if let Some(n) = ch.strip_prefix("ADCINA") { (0, n) } else { (8, ch.strip_prefix("ADCINB")?) };
    let n: u32 = n.parse().ok()?;
    (n < 8).then_some(bank + n)
}

/// The firmware files for `prog`.
pub fn firmware(model: &Model, prog: &Program, target: &TargetDesc, meta: &Meta) -> Result<Vec<Marked>, CodegenError> {
    let name = prog.name.as_str();
    let info = Info::new(target);
    let sysclk = target.cpu.clock_hz;
    let osc = target.cpu.oscillator_hz.unwrap_or(sysclk);
    let pll_div = 2 * sysclk / osc;
    let hsp = target.pwm.as_ref().map_or(sysclk / 2, |p| p.timer_clock_hz);
    let hispcp = sysclk / (2 * hsp);
    let mut facts = vec![format!(
        "Clocks: {} oscillator, PLLCR = {pll_div}: SYSCLKOUT = {}; HSPCLK = {} (HISPCP = {hispcp})",
        frequency(osc as f64),
        frequency(sysclk as f64),
        frequency(hsp as f64)
    )];

    // CPU Timer 0: period (PRD + 1) / SYSCLKOUT.
    let ticks = (prog.period * sysclk as f64).round();
    if !(1.0..=f64::from(u32::MAX) + 1.0).contains(&ticks) {
        return Err(CodegenError::invalid(format!(
            "the period {} cannot be timed by CPU Timer 0 at {}",
            duration(prog.period),
            frequency(sysclk as f64)
        )));
    }
    let timer_prd = ticks as u64 - 1;
    let actual = ticks / sysclk as f64;
    facts.push(format!(
        "Step: CPU Timer 0, PRD = {timer_prd}: every {} ({:+.0} ppm); ISR rip_timer0_isr() in ramfuncs",
        duration(actual),
        (actual - prog.period) / prog.period * 1e6
    ));

    // Watchdog: serviced unless the model turns it off.
    let cfg = model.target.as_ref();
    let watchdog = if cfg.is_none_or(|t| t.watchdog == Watchdog::Serviced) {
        let Some(w) = watchdog_for(prog.period, osc as f64) else {
            return Err(CodegenError::invalid(format!(
                "the watchdog times out after {} at most; the period {} is too long to service it every step",
                duration(watchdog_timeout(64, osc as f64)),
                duration(prog.period)
            ))
            .with_help("set `watchdog = \"off\"` in [target], or use a shorter period"));
        };
        facts.push(format!(
            "Watchdog: off from code_start until the end of start-up, then on: OSCCLK/512/{} (a reset {} after the last service), serviced every step",
            w.divider, w.timeout
        ));
        Some(w)
    } else {
        facts.push("Watchdog: disabled by code_start before the C run-time and kept off (WDCR = 0x0068)".to_string());
        None
    };

    // Sensors.
    let mut adc_channels = Vec::new();
    let mut reads = Vec::new();
    let mut has_qep = false;
    for s in &prog.sensors {
        let field = &prog.inputs[s.field].name;
        let m = mark(&[s.origin.block]);
        match s.adc_bits {
            Some(bits) => {
                let Some(ch) = channel_number(&s.channel) else {
                    return Err(CodegenError::at_block(
                        &s.origin.id,
                        s.origin.line,
                        format!("`{}` is not an F2812 ADC input", s.channel.escape_debug()),
                    )
                    .with_help("use ADCINA0..ADCINA7 or ADCINB0..ADCINB7"));
                };
                let k = adc_channels.len();
                if k == 16 {
                    return Err(CodegenError::invalid("the F2812 sequencer converts at most 16 channels"));
                }
                if bits != 12 {
                    return Err(CodegenError::at_block(
                        &s.origin.id,
                        s.origin.line,
                        format!("the F2812 ADC has 12 bits, not {bits}"),
                    )
                    .with_help("set `bits = 12`"));
                }
                adc_channels.push(Line {
                    mark: m.clone(),
                    text: format!(
                        "AdcRegs.ADCCHSELSEQ{}.bit.CONV{k:02} = {ch}u; /* {}: {} */",
                        k / 4 + 1,
                        s.origin.id,
                        s.channel
                    ),
                });
                reads.push(Line {
                    mark: m,
                    text: format!(
                        "inputs.{field} = (uint16_t)(AdcRegs.ADCRESULT{k} >> 4); /* {}, left-justified */",
                        s.channel
                    ),
                });
                facts.push(format!("ADC: {} on SEQ1 CONV{k:02}, read as ADCRESULT{k} >> 4 into {field}", s.channel));
            }
            None => {
                if s.channel != "QEP1" || has_qep {
                    return Err(CodegenError::at_block(
                        &s.origin.id,
                        s.origin.line,
                        format!(
                            "`{}`: the firmware reads one encoder, on QEP1 (EV-A, GP Timer 2)",
                            s.channel.escape_debug()
                        ),
                    )
                    .with_help("wire the encoder to QEP1/QEP2 and name its channel `QEP1`"));
                }
                has_qep = true;
                reads.push(Line {
                    mark: m.clone(),
                    text: format!("const uint16_t qep = EvaRegs.T2CNT; /* {}: read once */", s.channel),
                });
                reads.push(Line {
                    mark: m.clone(),
                    text: "rip_qep_count += (int16_t)(uint16_t)(qep - rip_qep_last); /* wraps modulo 2^16 */".into(),
                });
                reads.push(Line { mark: m.clone(), text: "rip_qep_last = qep;".to_string() });
                reads.push(Line { mark: m, text: format!("inputs.{field} = rip_qep_count;") });
                facts.push(format!(
                    "Encoder: QEP1/QEP2 on GP Timer 2 (x4, 16-bit), extended to 32 bits each step into {field}"
                ));
            }
        }
    }

    // Bridges: PWM pins, compare registers and pin actions.
    let mut gpamux = Vec::new();
    let mut writes = Vec::new();
    let mut used_pins: Vec<u32> = Vec::new();
    let mut used_compares: Vec<u32> = Vec::new();
    let mut timing: Option<(f64, PwmTiming)> = None;
    let pin_err =
        |b: &crate::program::BridgeOutput, msg: String| CodegenError::at_block(&b.origin.id, b.origin.line, msg);
    if !prog.bridges.is_empty() {
        writes.push(Line { mark: String::new(), text: "uint16_t actra = 0x0000u; /* every pin forced low */".into() });
    }
    for br in &prog.bridges {
        let t = info.timing(br.pwm_frequency).map_err(|e| pin_err(br, e))?;
        match timing {
            Some((f, _)) if f != br.pwm_frequency => {
                return Err(pin_err(br, format!("EV-A has one PWM timer: every hbridge must use {}", frequency(f))));
            }
            _ => timing = Some((br.pwm_frequency, t)),
        }
        let m = mark(&[br.origin.block]);
        let pins = [&br.pin_a, &br.pin_b, &br.pin_enable];
        let mut parsed = Vec::new();
        for p in pins {
            let pin = PwmPin::parse(p)
                .ok_or_else(|| pin_err(br, format!("`{}` is not an EV-A PWM pin (PWM1..PWM6)", p.escape_debug())))?;
            if used_pins.contains(&pin.n) {
                return Err(pin_err(br, format!("PWM{} is used twice", pin.n)));
            }
            used_pins.push(pin.n);
            gpamux.push(Line {
                mark: m.clone(),
                text: format!(
                    "GpioMuxRegs.GPAMUX.bit.PWM{n}_GPIOA{} = 1u; /* PWM{n}: {} */",
                    pin.n - 1,
                    br.origin.id,
                    n = pin.n
                ),
            });
            parsed.push(pin);
        }
        let (a, b, en) = (&parsed[0], &parsed[1], &parsed[2]);
        if used_compares.contains(&en.compare()) {
            return Err(pin_err(br, format!("CMPR{} already carries another duty", en.compare())));
        }
        used_compares.push(en.compare());
        let out = |i: usize| format!("outputs.{}", prog.outputs[i].name);
        let period = format!("{}_{}", name.to_uppercase(), prog.params[br.period].name);
        let (duty, fa, fb) = (out(br.duty), out(br.a), out(br.b));
        let id = &br.origin.id;
        let lines = [
            format!(
                "/* {id}: direction on {} / {} as forced levels, duty on {} (CMPR{}, active high) */",
                br.pin_a,
                br.pin_b,
                br.pin_enable,
                en.compare()
            ),
            format!("if ({fa}) {{"),
            format!("    actra |= (uint16_t)(3u << {}); /* {}: forced high */", a.act_shift(), br.pin_a),
            "}".to_string(),
            format!("if ({fb}) {{"),
            format!("    actra |= (uint16_t)(3u << {}); /* {}: forced high */", b.act_shift(), br.pin_b),
            "}".to_string(),
            format!("if ({duty} > 0u) {{"),
            format!(
                "    actra |= (uint16_t)(2u << {}); /* {}: active high, high while T1CNT >= CMPR{} */",
                en.act_shift(),
                br.pin_enable,
                en.compare()
            ),
            format!(
                "    /* CMPR{c} >= 1 keeps {pin} low at T1CNT = 0, where a debugger halt stops the timer:",
                c = en.compare(),
                pin = br.pin_enable
            ),
            "     * 100 % is (T1PR - 1) / T1PR */".to_string(),
            format!("    EvaRegs.CMPR{} = ({duty} < {period})", en.compare()),
            format!("        ? (uint16_t)({period} - {duty})"),
            "        : 1u;".to_string(),
            "}".to_string(),
        ];
        writes.extend(lines.into_iter().map(|text| Line { mark: m.clone(), text }));
        facts.push(format!(
            "PWM: {id}: {} forward, {} reverse, {} duty (CMPR{}); {} (T1PR = {}, TPS = {}, {:.3} Hz)",
            br.pin_a,
            br.pin_b,
            br.pin_enable,
            en.compare(),
            frequency(br.pwm_frequency),
            t.period,
            t.prescale,
            t.actual_hz
        ));
    }
    if !prog.bridges.is_empty() {
        writes.push(Line { mark: String::new(), text: "EvaRegs.ACTRA.all = actra;".into() });
    }

    // Telemetry of the tilt.
    let mut telemetry = match cfg.and_then(|t| t.telemetry) {
        None => None,
        Some(rate) => {
            let tilt = tilt_sensor(model, prog).ok_or_else(|| {
                CodegenError::invalid("telemetry sends the tilt sensor's reading, but the model reads no sensor")
            })?;
            let steps = (1.0 / (rate * prog.period)).round();
            if !(1.0..=65535.0).contains(&steps) {
                return Err(CodegenError::invalid(format!(
                    "telemetry at {} cannot be sent from a {} step",
                    frequency(rate),
                    duration(prog.period)
                ))
                .with_help("choose a rate at most 1 / period"));
            }
            let baud = cfg.map_or(9600, |t| t.baud);
            // baud = LSPCLK / ((BRR + 1) · 8): the description's [serial], as `rip check` uses it.
            let serial = target
                .serial
                .as_ref()
                .ok_or_else(|| CodegenError::invalid("the F2812 target description has no [serial] (SCI-A)"))?;
            let (brr, actual) = serial.divider(baud).map_err(CodegenError::invalid)?;
            let err = (actual - f64::from(baud)) / f64::from(baud);
            let s = &prog.sensors[tilt];
            let field = &prog.inputs[s.field].name;
            let value = match prog.inputs[s.field].ty {
                Scalar::I32 => format!("inputs.{field}"),
                _ => format!("(int32_t)inputs.{field}"),
            };
            let sent = 1.0 / (steps * prog.period);
            facts.push(format!(
                "Telemetry: SCI-A {baud} baud 8N1 (BRR = {brr}: {actual:.1} baud, {:+.2} %), {field} as decimal text every {steps} steps ({})",
                err * 100.0,
                frequency(sent)
            ));
            Some(Telemetry { brr, steps: steps as u32, mark: mark(&[s.origin.block]), value, status: Vec::new() })
        }
    };

    let (pwm_prescale, pwm_period) = match (timing, prog.bridges.first()) {
        (Some((_, t)), Some(br)) => (t.prescale, format!("{}_{}", name.to_uppercase(), prog.params[br.period].name)),
        _ => (0, "0u".to_string()),
    };
    // T1CON (SPRU065): FREE = 0, SOFT = 1 (bit 14), TMODE = 01 (bits 12:11), TPS (bits 10:8).
    let t1con = 0x4800 | (pwm_prescale << 8);
    let enable_pin = prog.bridges.iter().map(|b| b.pin_enable.as_str()).collect::<Vec<_>>().join(", ");
    let bridge_pins = prog
        .bridges
        .iter()
        .flat_map(|b| [b.pin_a.as_str(), b.pin_b.as_str(), b.pin_enable.as_str()])
        .collect::<Vec<_>>()
        .join(", ");
    let bridge_mask = used_pins.iter().fold(0u32, |m, n| m | 1 << (n - 1));
    let trip = bridge_trip(model)?;
    if trip {
        facts.push(
            "Trip: PDPINTA enabled; a low puts PWM1..6 in high impedance in hardware, and rip_pdpinta_isr() latches the bridge off until reset"
                .to_string(),
        );
    }
    // The telemetry line's status field: the link's TRIPPED (8) and CALIBRATION_FAILED (16).
    let mut status: Vec<String> = Vec::new();
    if trip {
        status.push(format!("(rip_tripped != 0u ? {}u : 0u)", rip_model::link::flags::TRIPPED));
    }
    let failed = prog.calibration.as_ref().map_or(&[][..], |c| c.failed.as_slice());
    for &f in failed {
        status.push(format!(
            "(controller.{} ? {}u : 0u)",
            prog.state[f].name,
            rip_model::link::flags::CALIBRATION_FAILED
        ));
    }
    let status_pin = (!failed.is_empty()).then(|| {
        facts.push(
            "Calibration status: XF (GPIOF14; the eZdsp's LED DS2) goes high, latched, when a power-up calibration fails"
                .to_string(),
        );
        failed.iter().map(|&f| format!("controller.{}", prog.state[f].name)).collect::<Vec<_>>().join(" || ")
    });
    if let Some(t) = telemetry.as_mut().filter(|_| !status.is_empty()) {
        t.status = status;
        facts.push(
            "Telemetry status: after the reading, a space and the link's flag bits (8 tripped, 16 a calibration failed) once either holds"
                .to_string(),
        );
    }

    let mut banner = super::main_banner(
        &[format!(" main.c - F2812 firmware of `{name}`, generated by rip {}.", meta.version)],
        prog,
        meta,
        &facts,
    );
    banner.extend([
        String::new(),
        " Build in Code Composer Studio (see README.md), or on the host with -DRIP_HOST, where".to_string(),
        " the registers are plain structs and a test harness calls rip_firmware_init() and".to_string(),
        " rip_timer0_isr() itself.".to_string(),
    ]);

    let main = MainC {
        banner,
        name,
        watchdog,
        pll_div,
        hispcp,
        timer_prd,
        adc_max_conv: adc_channels.len().saturating_sub(1),
        has_adc: !adc_channels.is_empty(),
        adc_channels,
        has_qep,
        has_pwm: !prog.bridges.is_empty(),
        pwm_prescale,
        pwm_period,
        t1con_stopped: format!("0x{t1con:04X}u"),
        t1con_running: format!("0x{:04X}u", t1con | 0x0040),
        enable_pin,
        bridge_pins,
        bridge_mask: format!("0x{bridge_mask:04X}u"),
        trip,
        evaifra_clear: format!("0x{:04X}u", flag_mask("EVAINTA")),
        gpamux,
        reads,
        writes,
        telemetry,
        status_pin,
        has_params: !prog.tunables.is_empty(),
    };
    let readme = Readme {
        name,
        title: comment(prog.description.as_deref().unwrap_or(name), 120),
        version: meta.version,
        file: comment(&prog.file, 90),
        sha256: &meta.sha256,
        facts: facts.iter().map(|f| comment(f, 200)).collect(),
        sources: sources::readme_lines(),
        trip,
        compiler: COMPILER_OPTIONS,
        linker: LINKER_OPTIONS,
        numbers: crate::backend::c::iqmath::readme_note(prog),
    };
    let fw = FirmwareH { name, version: meta.version };
    let join = |opts: &[BuildOption]| xml_attr(&opts.iter().map(|o| o.option).collect::<Vec<_>>().join(" "));
    let core = [format!("{name}.c"), format!("{name}.h")];
    let project = ProjectSpec {
        name,
        version: meta.version,
        title: xml_attr(&comment(prog.description.as_deref().unwrap_or(name), 120)),
        compiler_options: join(COMPILER_OPTIONS),
        linker_options: join(LINKER_OPTIONS),
        files: core
            .iter()
            .map(String::as_str)
            .chain(PROJECT_FILES.iter().copied())
            .map(|p| ProjectFile { path: p.to_string(), open: p == "main.c" || p == "README.md" })
            .collect(),
    };
    let render = |r: Result<String, askama::Error>| r.expect("F2812 templates render");
    Ok(vec![
        Marked { path: "main.c".into(), text: render(main.render()) },
        Marked { path: "rip_firmware.h".into(), text: render(fw.render()) },
        Marked { path: "rip_f281x_regs.h".into(), text: regs_header(meta.version) },
        Marked { path: "rip_f281x_regs.c".into(), text: REGS_C.to_string() },
        Marked { path: "rip_codestart.asm".into(), text: CODESTART.to_string() },
        Marked { path: "F2812.cmd".into(), text: LINKER.to_string() },
        Marked { path: "README.md".into(), text: render(readme.render()) },
        Marked { path: format!("{name}.projectspec"), text: render(project.render()) },
    ])
}

/// Whether a bridge's `trip` is wired to PDPINTA, the one trip input the firmware takes
/// (elaboration checks the pin against the target's list).
fn bridge_trip(model: &Model) -> Result<bool, CodegenError> {
    let mut trip = false;
    for b in &model.blocks {
        if let rip_model::ir::BlockKind::HBridge { params, .. } = &b.kind
            && let Some(t) = &params.trip
        {
            if t.pin != "PDPINTA" || !t.active_low {
                return Err(CodegenError::at_block(
                    &b.id,
                    b.line,
                    format!(
                        "the F2812 trips on PDPINTA, low active, not on {} {}",
                        t.pin,
                        if t.active_low { "low" } else { "high" }
                    ),
                )
                .with_help(
                    "wire the driver's fault output to PDPINTA with `trip = \"PDPINTA\"` and `trip_level = \"low\"`",
                ));
            }
            trip = true;
        }
    }
    Ok(trip)
}

/// The mask of every flag of an EV interrupt field set in the register table (reserved bits
/// left out, as TI's header reserves them).
pub fn flag_mask(fieldset: &str) -> u32 {
    regs::table().fieldset.get(fieldset).map_or(0, |s| s.fields.iter().fold(0, |m, f| m | f.mask()))
}

/// The sensor input measuring the pendulum (from the plant's wiring), else the first one.
fn tilt_sensor(model: &Model, prog: &Program) -> Option<usize> {
    let pendulum = model
        .plant
        .as_ref()
        .and_then(|p| p.sensors.iter().find(|s| s.measures == Measured::Pendulum))
        .map(|s| s.channel.as_str());
    prog.sensors.iter().position(|s| Some(s.channel.as_str()) == pendulum).or(if prog.sensors.is_empty() {
        None
    } else {
        Some(0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_watchdog_gets_the_shortest_timeout_of_at_least_two_periods() {
        let osc = 30e6;
        // 256 * 512 * d / 30 MHz: 4.4, 8.7, 17.5, 35.0, 69.9, 139.8, 279.6 ms for d = 1 .. 64.
        let pick = |period: f64| watchdog_for(period, osc).map(|w| (w.divider, w.wdps, w.wdcr));
        assert_eq!(pick(0.002), Some((1, "001", "0x0029u".to_string())));
        assert_eq!(pick(0.005), Some((4, "011", "0x002Bu".to_string())));
        assert_eq!(pick(0.010), Some((8, "100", "0x002Cu".to_string())));
        assert_eq!(pick(0.139), Some((64, "111", "0x002Fu".to_string())));
        assert_eq!(pick(0.140), None, "no timeout of 280 ms or more");
        assert_eq!(watchdog_for(0.010, osc).map(|w| w.timeout), Some("35.0 ms".to_string()));
    }
}
