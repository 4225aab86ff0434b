//! The STM32F407 firmware (STM32F407G-DISC1 Discovery, 8 MHz HSE crystal), at register level.
//!
//! - **Clocks** ([`clock`]): HSE → PLL → 168 MHz SYSCLK, AHB 168, APB1 42, APB2 84 MHz, the flash
//!   wait states set and read back before the switch; computed from the crystal, and the timer
//!   clocks from the bus prescalers (×2 when the prescaler is not 1).
//! - **Step**: TIM6 (basic timer, APB1 timer clock) update interrupt, `(PSC + 1)(ARR + 1)` ticks
//!   a period, exact when the tick count factors into two 16-bit numbers.
//! - **PWM**: TIM1 (APB2 timer clock) up-counting, PWM mode 1 with preload on the channel of the
//!   model's `pin_enable` (PE9 = TIM1_CH1, AF1; see [`STM32F4_TIM1_PINS`]): `f = f_tim / (PSC + 1)
//!   / (ARR + 1)`, the duty in counts of `ARR + 1` written to `CCRn` (0 is 0 %). BDTR.MOE on, as
//!   TIM1 is an advanced timer.
//! - **Direction**: two GPIO outputs written through BSRR, the pin turning off released first,
//!   each write atomic, so the two are never on together.
//! - **ADC**: ADC1, one regular conversion per channel per step, software start, 12-bit
//!   right-aligned, ADCCLK = PCLK2 / 4 = 21 MHz, 84-cycle sampling.
//!
//! Registers are named as in ST's CMSIS header, from the table in [`regs`].

pub mod clock;
pub mod regs;

use super::pwm::{self, UpTiming};
use crate::backend::text::comment;
use crate::backend::{Meta, duration, frequency};
use crate::error::CodegenError;
use crate::lower::{PwmPeriod, TargetInfo};
use crate::program::Program;
use crate::trace::Marked;
use askama::Template;
pub use clock::ClockTree;
pub use rip_model::elaborate::hardware::STM32F4_TIM1_PINS;
use rip_model::elaborate::hardware::{STM32F4_IWDG_PERIODS, STM32F4_LSI_HZ, stm32f4_iwdg};
use rip_model::ir::{Model, Watchdog};
use rip_model::target::TargetDesc;

/// Compiler flags: the Cortex-M4F with its FPU, hard-float ABI (as the `cortex-m4` target).
pub const ARCH_FLAGS: &[&str] = super::cortex_m4::ARCH_FLAGS;
/// Optimisation and strictness, as the `cortex-m4` target.
pub const CFLAGS: &[&str] = super::cortex_m4::CFLAGS;
/// Link flags (after the sources): bare metal, our own start-up and memory map.
pub const LDFLAGS: &[&str] = &["-nostdlib", "-nostartfiles", "-T", "stm32f407.ld", "-Wl,--gc-sections", "-lc", "-lgcc"];
/// The define that selects the PIL build's emulator switches (see `rip_clock.c`).
pub const PIL_DEFINE: &str = "-DRIP_PIL";

/// TIM1's prescaler values used for the PWM (the same set as the `cortex-m4` target and its check).
const DIVIDERS: &[u32] = rip_model::elaborate::hardware::CORTEX_M4_PWM_DIVIDERS;
/// ADC sampling time code: 84 ADC clocks (SMPx = 100, RM0090 §13.13.4).
const SMP_84: u32 = 0b100;

/// The memory map.
pub const LINKER: &str = include_str!("../../../templates/c/stm32f4/stm32f407.ld");
/// The PIL link's USART and timer.
pub const PIL_PORT_H: &str = include_str!("../../../templates/c/stm32f4/rip_pil_port.h");

/// The clock tree of `target`: its `oscillator_hz` crystal to its `clock_hz` SYSCLK.
pub fn clock_tree(target: &TargetDesc) -> Result<ClockTree, String> {
    let hse = target.cpu.oscillator_hz.ok_or("the stm32f4 target names no `oscillator_hz` crystal")?;
    ClockTree::new(hse as f64, target.cpu.clock_hz as f64)
}

/// What lowering needs from the STM32F4: TIM1's period.
pub struct Info {
    clocks: Result<ClockTree, String>,
}

impl Info {
    /// For the STM32F4 description.
    pub fn new(target: &TargetDesc) -> Self {
        Info { clocks: clock_tree(target) }
    }

    /// TIM1's clock, computed from the clock tree.
    pub fn pwm_clock(&self) -> Result<f64, String> {
        self.clocks.as_ref().map(ClockTree::tim_apb2).map_err(Clone::clone)
    }

    /// TIM1's set-up for `f` Hz.
    pub fn timing(&self, f: f64) -> Result<UpTiming, String> {
        pwm::up(self.pwm_clock()?, f, DIVIDERS)
    }
}

impl TargetInfo for Info {
    fn has_link(&self) -> bool {
        true
    }

    fn pwm_period(&self, f: f64) -> Result<PwmPeriod, String> {
        let t = self.timing(f)?;
        Ok(PwmPeriod {
            counts: t.counts,
            overridable: false,
            doc: format!(
                "TIM1 at {} (APB2 timer clock) / {}: {} counts per period (PSC = {}, ARR = {}) -> {:.3} Hz ({:+.0} ppm)",
                frequency(self.pwm_clock()?),
                t.divider,
                t.counts,
                t.divider - 1,
                t.counts - 1,
                t.actual_hz,
                t.error_ppm(f)
            ),
        })
    }
}

/// TIM6's set-up for one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTiming {
    /// TIM6_PSC.
    pub psc: u32,
    /// TIM6_ARR.
    pub arr: u32,
    /// The period this gives, s.
    pub actual: f64,
}

/// TIM6's PSC and ARR for `period` at `clock` Hz: `round(period · clock)` ticks as
/// `(PSC + 1)(ARR + 1)`, exactly when a factor pair fits 16 bits each (the smallest prescaler),
/// else the smallest prescaler that fits and the nearest reload.
pub fn step_timer(clock: f64, period: f64) -> Result<StepTiming, CodegenError> {
    let ticks = (period * clock).round();
    if !(2.0..=65536.0 * 65536.0).contains(&ticks) {
        return Err(CodegenError::invalid(format!(
            "the period {} cannot be timed by TIM6 at {}",
            duration(period),
            frequency(clock)
        ))
        .with_help("TIM6 times 2 to 2^32 ticks of its clock: (PSC + 1)(ARR + 1)"));
    }
    let ticks = ticks as u64;
    let first = ticks.div_ceil(65536).max(1);
    let d = (first..=65536).find(|d| ticks % d == 0 && ticks / d >= 2).unwrap_or(first);
    let n = ((ticks as f64 / d as f64).round() as u64).clamp(2, 65536);
    Ok(StepTiming { psc: d as u32 - 1, arr: n as u32 - 1, actual: (d * n) as f64 / clock })
}

/// ADC1's channel of `name` (`ADC1_IN1` or its pin `PA1`), with its pin.
pub fn adc_channel(name: &str) -> Option<(u32, Gpio)> {
    let pin_of = |ch: u32| match ch {
        0..=7 => Gpio { port: 'A', bit: ch },
        8 | 9 => Gpio { port: 'B', bit: ch - 8 },
        _ => Gpio { port: 'C', bit: ch - 10 },
    };
    if let Some(n) = name.strip_prefix("ADC1_IN") {
        let ch: u32 = n.parse().ok().filter(|c| *c < 16)?;
        return (n == ch.to_string()).then(|| (ch, pin_of(ch)));
    }
    let g = gpio(name)?;
    (0..16).find(|&ch| pin_of(ch) == g).map(|ch| (ch, g))
}

/// A GPIO pin, `PE7`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gpio {
    /// Port letter, A..E.
    pub port: char,
    /// Pin number, 0..15.
    pub bit: u32,
}

impl std::fmt::Display for Gpio {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "P{}{}", self.port, self.bit)
    }
}

/// The pin named `name`: ports A..E (the LQFP100 STM32F407VG), 0..15.
pub fn gpio(name: &str) -> Option<Gpio> {
    let rest = name.strip_prefix('P')?;
    let mut chars = rest.chars();
    let port = chars.next().filter(|c| ('A'..='E').contains(c))?;
    let digits = chars.as_str();
    let bit: u32 = digits.parse().ok().filter(|b| *b < 16)?;
    (digits == bit.to_string()).then_some(Gpio { port, bit })
}

#[derive(Template)]
#[template(path = "c/stm32f4/main.c")]
struct MainC<'a> {
    banner: Vec<String>,
    name: &'a str,
    has_adc: bool,
    /// rip_safe_state()'s comment and body.
    safe_doc: Vec<String>,
    safe: Vec<String>,
    /// The IWDG's start, when the model's `watchdog` is serviced.
    watchdog: Option<Vec<String>>,
    /// The trip input, described, when a bridge has one.
    trip: Option<String>,
    /// With a power-up calibration and PD14 free: the C condition of a failed calibration, which
    /// sets the status pin PD14.
    status: Option<String>,
    /// The USART2 receive ring: its size and why.
    rx_ring: u32,
    rx_doc: String,
    setup: Vec<String>,
    start: Vec<String>,
    reads: Vec<String>,
    writes: Vec<String>,
    has_params: bool,
    link: bool,
}

#[derive(Template)]
#[template(path = "c/stm32f4/rip_clock.h")]
struct ClockH<'a> {
    version: &'a str,
    hse: String,
    tree: Vec<String>,
    hse_hz: u64,
    sysclk_hz: u64,
    hclk_hz: u64,
    pclk1_hz: u64,
    pclk2_hz: u64,
    tim1_hz: u64,
    tim2_hz: u64,
}

#[derive(Template)]
#[template(path = "c/stm32f4/rip_clock.c")]
struct ClockC<'a> {
    version: &'a str,
    summary: String,
    hse: String,
    hclk: String,
    pll_doc: String,
    pllcfgr: String,
    wait_states: u32,
    bus_doc: String,
    hpre: u32,
    ppre1: u32,
    ppre2: u32,
}

#[derive(Template)]
#[template(path = "c/stm32f4/startup.c")]
struct StartupC<'a> {
    version: &'a str,
    weak: Vec<&'static str>,
    irqs: u32,
    vectors: Vec<String>,
}

#[derive(Template)]
#[template(path = "c/stm32f4/Makefile", ext = "txt")]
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
#[template(path = "c/stm32f4/README.md")]
struct Readme<'a> {
    name: &'a str,
    title: String,
    version: &'a str,
    file: String,
    sha256: &'a str,
    facts: Vec<String>,
}

const TIM6_IRQ: u32 = 54;
const USART2_IRQ: u32 = 38;
const TIM1_BRK_IRQ: u32 = 24;
/// The USART2 receive ring's bounds, bytes (a power of two, so the free-running indices wrap).
const RX_RING_MIN: u32 = 16;
const RX_RING_MAX: u32 = 4096;

/// The USART2 receive ring for `baud` and a control interrupt of at most `period`: the bytes
/// that arrive while the main loop is held off, a power of two, with why.
///
/// The main loop empties the ring; the control interrupt holds it off for the step's worst-case
/// time, which is below one period (a step that took longer would miss the next one, and the
/// watchdog would reset the chip). The receive interrupt itself preempts the step (priority 0
/// against TIM6's 1), so no byte is lost in the UART: the ring holds a period's bytes, 10 bits
/// each (8N1), twice over for the main loop's own framing between two steps.
pub fn rx_ring(baud: u32, period: f64) -> (u32, String) {
    let per_period = (f64::from(baud) / 10.0 * period).ceil() as u32;
    let size = (2 * per_period).next_power_of_two().clamp(RX_RING_MIN, RX_RING_MAX);
    let doc = if 2 * per_period > RX_RING_MAX {
        format!(
            "At {baud} baud a {} period brings {per_period} bytes; the ring holds {size} bytes, {} of the link's bytes: the step must take less.",
            duration(period),
            duration(f64::from(size) * 10.0 / f64::from(baud))
        )
    } else {
        format!(
            "At {baud} baud a {} period (the bound on the control interrupt's worst-case time) brings at most {per_period} bytes; the ring holds twice that, rounded up to a power of two: {size} bytes.",
            duration(period)
        )
    };
    (size, doc)
}

/// The IWDG start-up lines for `period` (RM0090 §21.3.2: start, unlock, prescaler, reload, wait
/// for the update, reload), with the fact for the banner.
fn iwdg_lines(period: f64) -> Result<(Vec<String>, String), CodegenError> {
    let w = stm32f4_iwdg(period).ok_or_else(|| {
        CodegenError::invalid(format!(
            "the STM32F4's IWDG lasts {} at most (the LSI at 47 kHz); a {} period needs {} periods",
            duration(4096.0 * 256.0 / STM32F4_LSI_HZ.1),
            duration(period),
            STM32F4_IWDG_PERIODS
        ))
        .with_help("set `watchdog = \"off\"` in [target], or use a shorter period")
    })?;
    let div = 4u32 << w.pr;
    let d = short_duration;
    let lines = vec![
        format!(
            "/* Independent watchdog (RM0090 section 21): a reset {} to {} ({} to {} periods)",
            d(w.shortest),
            d(w.longest),
            sig3(w.shortest / period),
            sig3(w.longest / period)
        ),
        format!(
            " * after the last reload, the LSI between {} and {} (DS8626, table \"LSI oscillator",
            frequency(STM32F4_LSI_HZ.0),
            frequency(STM32F4_LSI_HZ.1)
        ),
        " * characteristics\"). It is reloaded only at the end of a control step that completed.".to_string(),
        " * A debugger halt does not freeze it (DBGMCU_APB1_FZ.DBG_IWDG_STOP = 0): a long halt".to_string(),
        " * resets the chip, and every pin floats. */".to_string(),
        "IWDG->KR = 0xCCCCu; /* start; this also starts the LSI (RM0090 section 21.3.1) */".to_string(),
        "IWDG->KR = 0x5555u; /* unlock IWDG_PR and IWDG_RLR */".to_string(),
        format!("IWDG->PR = {}u; /* LSI / {div} */", w.pr),
        format!("IWDG->RLR = {}u; /* {} ticks of LSI / {div} */", w.rlr, w.rlr + 1),
        "/* PVU, RVU: the new values reach the LSI domain within 5 LSI cycles, at most 0.3 ms; a".to_string(),
        " * million polls take at least 5.9 ms at 168 MHz: an LSI that has not done it by then is".to_string(),
        " * not running. */".to_string(),
        "for (uint32_t n = 0u; IWDG->SR != 0u; n++) {".to_string(),
        "    if (n == 1000000u) {".to_string(),
        "        rip_fault();".to_string(),
        "    }".to_string(),
        "}".to_string(),
        "IWDG->KR = 0xAAAAu; /* reload, with the new value */".to_string(),
    ];
    let fact = format!(
        "Watchdog: IWDG, LSI / {div}, RLR = {}: a reset {} to {} after the last reload (LSI 47 to 17 kHz), reloaded at the end of a completed step",
        w.rlr,
        d(w.shortest),
        d(w.longest)
    );
    Ok((lines, fact))
}

/// The trip of the bridge block `id`: its pin and whether the fault is the low level.
fn trip_of(model: &Model, id: &str) -> Option<(String, bool)> {
    model.blocks.iter().find(|b| b.id == id).and_then(|b| match &b.kind {
        rip_model::ir::BlockKind::HBridge { params, .. } => params.trip.as_ref().map(|t| (t.pin.clone(), t.active_low)),
        _ => None,
    })
}

/// TIM1_BKIN's pins on the STM32F407, each on alternate function 1 (DS8626 Table 9, "Alternate
/// function mapping"); the `trip_pins` of targets/stm32f4.toml.
pub const BKIN_PINS: &[&str] = &["PE15", "PA6", "PB12"];

/// The trip input wired to TIM1's break: the pin's set-up, TIM1_BDTR's break bits, and the text
/// for the banner and the break handler.
#[derive(Debug, Clone, PartialEq)]
pub struct TripPlan {
    /// The pin.
    pub pin: Gpio,
    /// Its GPIO lines: pull, AF1, alternate-function mode.
    pub gpio: Vec<String>,
    /// TIM1_BDTR bits: BKE, and BKP when the fault is the high level.
    pub bdtr: Vec<&'static str>,
    /// The break interrupt's enable, after TIM1 is set up.
    pub enable: Vec<String>,
    /// One line for the break handler's comment.
    pub doc: String,
    /// The banner's line.
    pub fact: String,
}

/// The trip plan for `pin` (TIM1_BKIN) with a fault at the low level when `active_low`.
///
/// RM0090 §17.3.12: with BKE = 1 the break input's active level (BKP) clears MOE asynchronously,
/// the channels going to their idle level (OSSI = 1, OIS = 0: low); with AOE = 0 MOE stays
/// cleared until software sets it, which this firmware never does after start-up: latched until
/// reset. The pin gets the pull that holds it at its idle level when the driver's output is
/// released (the MC33887's FS is open drain, active low: a pull-up).
pub fn trip_plan(pin: &str, active_low: bool) -> Result<TripPlan, String> {
    let g = gpio(pin)
        .filter(|_| BKIN_PINS.contains(&pin))
        .ok_or_else(|| format!("`{}` is not TIM1_BKIN: the trip is on PE15, PA6 or PB12", pin.escape_debug()))?;
    let (afr, shift) = (g.bit / 8, 4 * (g.bit % 8));
    let s = 2 * g.bit;
    let p = g.port;
    let (pull, pull_doc) = if active_low { (1, "pull-up") } else { (2, "pull-down") };
    let level = if active_low { "low" } else { "high" };
    let gpio = vec![
        format!(
            "GPIO{p}->PUPDR = (GPIO{p}->PUPDR & ~(3u << {s}u)) | ({pull}u << {s}u); /* {g}: {pull_doc}, idle when the fault output lets go */"
        ),
        format!(
            "GPIO{p}->AFR[{afr}] = (GPIO{p}->AFR[{afr}] & ~(0xFu << {shift}u)) | (1u << {shift}u); /* {g}: AF1 = TIM1_BKIN */"
        ),
        format!("GPIO{p}->MODER = (GPIO{p}->MODER & ~(3u << {s}u)) | (2u << {s}u); /* {g}: alternate function */"),
    ];
    let mut bdtr = vec!["TIM_BDTR_BKE"];
    if !active_low {
        bdtr.push("TIM_BDTR_BKP");
    }
    let enable = vec![
        "/* The break interrupt latches the trip and drives the direction pins low; a fault already".to_string(),
        " * present at start-up has set BIF, and trips at once. */".to_string(),
        "TIM1->DIER |= TIM_DIER_BIE;".to_string(),
        "NVIC->ISER[TIM1_BRK_TIM9_IRQn / 32] = 1u << (TIM1_BRK_TIM9_IRQn % 32); /* priority 0 */".to_string(),
    ];
    Ok(TripPlan {
        pin: g,
        gpio,
        bdtr,
        enable,
        doc: format!("{g} (TIM1_BKIN, AF1) at its {level} level."),
        fact: format!(
            "Trip: {g} = TIM1_BKIN (AF1), a fault at the {level} level: BDTR.BKE{} clears MOE in hardware, latched until reset (AOE = 0)",
            if active_low { "" } else { " | BKP" }
        ),
    })
}

/// A duration to three significant digits, in ASCII (the generated files are): `30 ms`, `850 us`.
fn short_duration(s: f64) -> String {
    if s >= 1.0 {
        format!("{} s", sig3(s))
    } else if s >= 1e-3 {
        format!("{} ms", sig3(s * 1e3))
    } else {
        format!("{} us", sig3(s * 1e6))
    }
}

fn sig3(x: f64) -> String {
    rip_model::display::sig(x)
}

fn render(r: Result<String, askama::Error>) -> String {
    r.expect("STM32F4 templates render")
}

/// The files every STM32F4 build shares, the PIL build included: the clock tree, the register
/// header, the start-up and the memory map. They depend on the target only.
pub fn board_files(target: &TargetDesc, version: &str) -> Result<Vec<Marked>, CodegenError> {
    let t = clock_tree(target).map_err(CodegenError::invalid)?;
    let mhz = |f: f64| frequency(f);
    let tree = vec![
        format!(
            "HSE {} / PLLM {} = {} VCO input, x PLLN {} = {} VCO, / PLLP {} = SYSCLK {}",
            mhz(t.hse_hz),
            t.pllm,
            mhz(t.vco_in()),
            t.plln,
            mhz(t.vco_out()),
            t.pllp,
            mhz(t.sysclk())
        ),
        format!("  (PLLQ {}: {} USB)", t.pllq, mhz(t.usb())),
        format!(
            "HCLK {} (AHB / {}), PCLK1 {} (APB1 / {}), PCLK2 {} (APB2 / {})",
            mhz(t.hclk()),
            t.ahb_div,
            mhz(t.pclk1()),
            t.apb1_div,
            mhz(t.pclk2()),
            t.apb2_div
        ),
        format!(
            "timer clocks: APB1 {} (TIM6), APB2 {} (TIM1); flash {} wait states",
            mhz(t.tim_apb1()),
            mhz(t.tim_apb2()),
            t.flash_wait_states()
        ),
    ];
    let clock_h = ClockH {
        version,
        hse: mhz(t.hse_hz),
        tree,
        hse_hz: t.hse_hz as u64,
        sysclk_hz: t.sysclk() as u64,
        hclk_hz: t.hclk() as u64,
        pclk1_hz: t.pclk1() as u64,
        pclk2_hz: t.pclk2() as u64,
        tim1_hz: t.tim_apb1() as u64,
        tim2_hz: t.tim_apb2() as u64,
    };
    let clock_c = ClockC {
        version,
        summary: format!("HSE {} -> PLL -> SYSCLK {}", mhz(t.hse_hz), mhz(t.sysclk())),
        hse: mhz(t.hse_hz),
        hclk: mhz(t.hclk()),
        pll_doc: format!("PLLM = {}, PLLN = {}, PLLP = {}, PLLQ = {}, PLLSRC = HSE", t.pllm, t.plln, t.pllp, t.pllq),
        pllcfgr: format!("0x{:08X}u", t.pllcfgr()),
        wait_states: t.flash_wait_states(),
        bus_doc: format!("AHB / {}, APB1 / {}, APB2 / {}", t.ahb_div, t.apb1_div, t.apb2_div),
        hpre: t.hpre(),
        ppre1: t.ppre1(),
        ppre2: t.ppre2(),
    };
    let exceptions = [
        ("Reset_Handler", "Reset"),
        ("rip_fault", "NMI"),
        ("rip_fault", "HardFault"),
        ("rip_fault", "MemManage"),
        ("rip_fault", "BusFault"),
        ("rip_fault", "UsageFault"),
        ("0", "reserved"),
        ("0", "reserved"),
        ("0", "reserved"),
        ("0", "reserved"),
        ("rip_fault", "SVCall"),
        ("rip_fault", "DebugMon"),
        ("0", "reserved"),
        ("rip_fault", "PendSV"),
        ("SysTick_Handler", "SysTick"),
    ];
    let mut vectors: Vec<String> =
        exceptions.iter().map(|(h, what)| format!("{{.handler = {h}}}, /* {what} */")).collect();
    for irq in 0..regs::DEVICE_IRQS {
        let h = match irq {
            TIM6_IRQ => "TIM6_DAC_IRQHandler",
            USART2_IRQ => "USART2_IRQHandler",
            TIM1_BRK_IRQ => "TIM1_BRK_TIM9_IRQHandler",
            _ => "rip_fault",
        };
        vectors.push(format!("{{.handler = {h}}}, /* IRQ {irq} */"));
    }
    let startup = StartupC {
        version,
        weak: vec!["SysTick_Handler", "TIM1_BRK_TIM9_IRQHandler", "USART2_IRQHandler", "TIM6_DAC_IRQHandler"],
        irqs: regs::DEVICE_IRQS,
        vectors,
    };
    Ok(vec![
        Marked { path: "rip_stm32f4.h".into(), text: regs::header(version) },
        Marked { path: "rip_clock.h".into(), text: render(clock_h.render()) },
        Marked { path: "rip_clock.c".into(), text: render(clock_c.render()) },
        Marked { path: "startup.c".into(), text: render(startup.render()) },
        Marked { path: "stm32f407.ld".into(), text: LINKER.to_string() },
    ])
}

fn rcc_bits(bits: &[&str]) -> String {
    bits.join(" | ")
}

/// The firmware files for `prog`, of `model` (its `[target]` settings).
pub fn firmware(model: &Model, prog: &Program, target: &TargetDesc, meta: &Meta) -> Result<Vec<Marked>, CodegenError> {
    let name = prog.name.as_str();
    let info = Info::new(target);
    let tree = clock_tree(target).map_err(CodegenError::invalid)?;
    let tim6_clock = tree.tim_apb1();
    let st = step_timer(tim6_clock, prog.period)?;
    let err_ppm = (st.actual - prog.period) / prog.period * 1e6;
    let mut facts = vec![
        format!(
            "Clocks: HSE {} -> PLL (M {}, N {}, P {}, Q {}) -> SYSCLK {}; AHB {}, APB1 {}, APB2 {}; flash {} wait states",
            frequency(tree.hse_hz),
            tree.pllm,
            tree.plln,
            tree.pllp,
            tree.pllq,
            frequency(tree.sysclk()),
            frequency(tree.hclk()),
            frequency(tree.pclk1()),
            frequency(tree.pclk2()),
            tree.flash_wait_states()
        ),
        format!(
            "Step: TIM6 update interrupt at {} (2 x PCLK1): (PSC {} + 1) * (ARR {} + 1) = {} ({err_ppm:+.0} ppm)",
            frequency(tim6_clock),
            st.psc,
            st.arr,
            duration(st.actual)
        ),
    ];
    let mut ahb1: Vec<String> = Vec::new();
    let mut apb2: Vec<&str> = Vec::new();
    let mut pins_setup = Vec::new();
    let mut adc_setup = Vec::new();
    let mut used: Vec<Gpio> = Vec::new();
    let port_on = |g: Gpio, ahb1: &mut Vec<String>| {
        let bit = format!("RCC_AHB1ENR_GPIO{}EN", g.port);
        if !ahb1.contains(&bit) {
            ahb1.push(bit);
        }
    };

    let mut reads = Vec::new();
    let (mut smpr1, mut smpr2) = (0u32, 0u32);
    for s in &prog.sensors {
        let field = &prog.inputs[s.field].name;
        let e = |m: String| CodegenError::at_block(&s.origin.id, s.origin.line, m);
        let Some(bits) = s.adc_bits else {
            return Err(e(format!("`{}`: the STM32F4 firmware has no encoder input yet", s.channel.escape_debug()))
                .with_help("use a potentiometer on an ADC1 input, or the cortex-m4 target's board layer"));
        };
        let (ch, pin) = adc_channel(&s.channel).ok_or_else(|| {
            e(format!("`{}` is not an STM32F4 ADC1 input", s.channel.escape_debug()))
                .with_help("use ADC1_IN0..ADC1_IN15 or its pin (PA0..PA7, PB0, PB1, PC0..PC5)")
        })?;
        if bits != 12 {
            return Err(e(format!("the STM32F4's ADC1 converts 12 bits, not {bits}")).with_help("set `bits = 12`"));
        }
        if used.contains(&pin) {
            return Err(e(format!("{pin} is used twice")));
        }
        used.push(pin);
        port_on(pin, &mut ahb1);
        pins_setup.push(format!(
            "GPIO{}->MODER |= 3u << {}u; /* {pin}: analog (ADC1_IN{ch}) */",
            pin.port,
            2 * pin.bit
        ));
        if ch < 10 {
            smpr2 |= SMP_84 << (3 * ch);
        } else {
            smpr1 |= SMP_84 << (3 * (ch - 10));
        }
        let both = format!("ADC1_IN{ch} ({pin})");
        reads.push(format!("inputs.{field} = rip_adc_read({ch}u); /* {both}, 0-3.3 V */"));
        let named = if s.channel.starts_with("ADC1_IN") { both.clone() } else { format!("{} = {both}", s.channel) };
        facts.push(format!(
            "ADC: {named}, 12-bit right-aligned, ADCCLK {} (PCLK2 / 4), 84 + 12 cycles = {:.2} us per conversion",
            frequency(tree.pclk2() / 4.0),
            96.0 / (tree.pclk2() / 4.0) * 1e6
        ));
    }
    if !prog.sensors.is_empty() {
        apb2.push("RCC_APB2ENR_ADC1EN");
        adc_setup
            .push("ADC123_COMMON->CCR = 1u << ADC_CCR_ADCPRE_Pos; /* ADCCLK = PCLK2 / 4 (at most 36 MHz) */".into());
        if smpr1 != 0 {
            adc_setup.push(format!("ADC1->SMPR1 = 0x{smpr1:08X}u; /* 84-cycle sampling */"));
        }
        if smpr2 != 0 {
            adc_setup.push(format!("ADC1->SMPR2 = 0x{smpr2:08X}u; /* 84-cycle sampling */"));
        }
        adc_setup.push("ADC1->SQR1 = 0u; /* one regular conversion (L = 0) */".into());
        adc_setup.push("ADC1->CR2 = ADC_CR2_ADON; /* on, right-aligned, single conversion */".into());
    }

    let mut writes = Vec::new();
    let mut safe: Vec<String> = Vec::new();
    let mut trip: Option<TripPlan> = None;
    let mut tim1_setup = Vec::new();
    let mut timer1: Option<(f64, UpTiming)> = None;
    let mut channels: Vec<u32> = Vec::new();
    for br in &prog.bridges {
        let err = |m: String| CodegenError::at_block(&br.origin.id, br.origin.line, m);
        let t = info.timing(br.pwm_frequency).map_err(err)?;
        if let Some((f, _)) = timer1 {
            if f != br.pwm_frequency {
                return Err(err(format!("TIM1 makes one PWM frequency: every hbridge must use {}", frequency(f))));
            }
        }
        timer1 = Some((br.pwm_frequency, t));
        let ch = STM32F4_TIM1_PINS.iter().find(|(p, _)| *p == br.pin_enable).map(|(_, c)| *c).ok_or_else(|| {
            err(format!("`{}`: the duty must be on a TIM1 channel pin", br.pin_enable.escape_debug())).with_help(
                "use PE9 (TIM1_CH1), PE11, PE13, PE14 or PA8..PA11; on the Discovery PA9..PA11 are taken by USB",
            )
        })?;
        if channels.contains(&ch) {
            return Err(err(format!("TIM1_CH{ch} is used twice")));
        }
        channels.push(ch);
        if let Some((pin, active_low)) = trip_of(model, &br.origin.id) {
            let plan = trip_plan(&pin, active_low).map_err(err)?;
            match &trip {
                Some(t) if *t != plan => {
                    return Err(err(format!("TIM1 has one break input: every hbridge's trip must be {}", t.pin)));
                }
                Some(_) => {}
                None => {
                    if used.contains(&plan.pin) {
                        return Err(err(format!("{} is taken (used twice)", plan.pin)));
                    }
                    used.push(plan.pin);
                    port_on(plan.pin, &mut ahb1);
                    pins_setup.extend(plan.gpio.iter().cloned());
                    facts.push(plan.fact.clone());
                    trip = Some(plan);
                }
            }
        }
        let mut pins = Vec::new();
        for p in [&br.pin_a, &br.pin_b, &br.pin_enable] {
            let g =
                gpio(p).ok_or_else(|| err(format!("`{}` is not an STM32F407 pin (PA0..PE15)", p.escape_debug())))?;
            if used.contains(&g) || (g.port == 'A' && (g.bit == 13 || g.bit == 14)) {
                return Err(err(format!("{p} is taken (used twice, or PA13/PA14 of the SWD debugger)")));
            }
            used.push(g);
            port_on(g, &mut ahb1);
            pins.push(g);
        }
        for (g, what) in [(pins[0], "forward"), (pins[1], "reverse")] {
            pins_setup.push(format!("GPIO{}->BSRR = 1u << {}u; /* {g}: low ({what} off) */", g.port, g.bit + 16));
            pins_setup.push(format!(
                "GPIO{p}->MODER = (GPIO{p}->MODER & ~(3u << {s}u)) | (1u << {s}u); /* {g}: output */",
                p = g.port,
                s = 2 * g.bit
            ));
        }
        let e = pins[2];
        let (afr, shift) = (e.bit / 8, 4 * (e.bit % 8));
        pins_setup.push(format!(
            "GPIO{p}->AFR[{afr}] = (GPIO{p}->AFR[{afr}] & ~(0xFu << {shift}u)) | (1u << {shift}u); /* {e}: AF1 = TIM1_CH{ch} */",
            p = e.port
        ));
        pins_setup.push(format!(
            "GPIO{p}->MODER = (GPIO{p}->MODER & ~(3u << {s}u)) | (2u << {s}u); /* {e}: alternate function */",
            p = e.port,
            s = 2 * e.bit
        ));
        let ccmr = if ch <= 2 { 1 } else { 2 };
        tim1_setup.push(format!("TIM1->CCR{ch} = 0u;"));
        tim1_setup.push(format!(
            "TIM1->CCMR{ccmr} |= (6u << TIM_CCMR{ccmr}_OC{ch}M_Pos) | TIM_CCMR{ccmr}_OC{ch}PE; /* CH{ch}: PWM mode 1, preload */"
        ));
        tim1_setup.push(format!("TIM1->CCER |= TIM_CCER_CC{ch}E;"));

        if pins[0].port == pins[1].port {
            safe.push(format!(
                "GPIO{}->BSRR = (1u << {}u) | (1u << {}u); /* {}: {} and {} low, forward and reverse off */",
                pins[0].port,
                pins[0].bit + 16,
                pins[1].bit + 16,
                br.origin.id,
                pins[0],
                pins[1]
            ));
        } else {
            for (g, what) in [(pins[0], "forward"), (pins[1], "reverse")] {
                safe.push(format!(
                    "GPIO{}->BSRR = 1u << {}u; /* {}: {g} low, {what} off */",
                    g.port,
                    g.bit + 16,
                    br.origin.id
                ));
            }
        }
        let out = |i: usize| format!("outputs.{}", prog.outputs[i].name);
        let dir = [(pins[0], out(br.a), "forward"), (pins[1], out(br.b), "reverse")];
        writes.extend(super::comment_lines(
            &format!(
                "{}: the direction pin turning off is released before the other is set (BSRR writes are \
                 atomic), so {} and {} are never on together",
                br.origin.id, pins[0], pins[1]
            ),
            4,
        ));
        for (g, o, what) in &dir {
            writes.push(format!("if (!{o}) {{ GPIO{}->BSRR = 1u << {}u; }} /* {g}: {what} off */", g.port, g.bit + 16));
        }
        for (g, o, what) in &dir {
            writes.push(format!("if ({o}) {{ GPIO{}->BSRR = 1u << {}u; }} /* {g}: {what} */", g.port, g.bit));
        }
        writes.push(format!("TIM1->CCR{ch} = {}; /* {}: duty, TIM1_CH{ch} */", out(br.duty), br.pin_enable));
        facts.push(format!(
            "PWM: {}: {} forward, {} reverse (GPIO outputs), duty on {} = TIM1_CH{ch} (AF1), CCR{ch} = counts",
            br.origin.id, br.pin_a, br.pin_b, br.pin_enable
        ));
    }
    let mut bdtr = vec!["TIM_BDTR_OSSI"];
    bdtr.extend(trip.iter().flat_map(|t| t.bdtr.iter().copied()));
    bdtr.push("TIM_BDTR_MOE");
    if timer1.is_some() {
        safe.insert(
            0,
            "TIM1->BDTR &= ~TIM_BDTR_MOE; /* MOE = 0: TIM1's outputs idle, low (OSSI = 1, OIS = 0) */".into(),
        );
    }
    if let Some((f, t)) = timer1 {
        apb2.insert(0, "RCC_APB2ENR_TIM1EN");
        let clk = info.pwm_clock().map_err(CodegenError::invalid)?;
        let mut tim1 = vec![
            format!("TIM1->PSC = {}u; /* {} / {} */", t.divider - 1, frequency(clk), t.divider),
            format!("TIM1->ARR = {}u; /* {} counts: {:.3} Hz */", t.counts - 1, t.counts, t.actual_hz),
        ];
        tim1.extend(tim1_setup);
        for line in [
            "/* Main output enable, and OSSI = 1: whenever MOE is 0 (a fault handler, the trip, a",
            " * debugger halt) the channels drive their idle level OIS = 0, low, instead of floating",
            " * (RM0090 section 17.4.18; section 17.4.9, table \"Output control bits for complementary",
            " * OCx and OCxN channels with break feature\"). */",
        ] {
            tim1.push(line.into());
        }
        tim1.push(format!("TIM1->BDTR = {};", bdtr.join(" | ")));
        tim1.push("TIM1->EGR = TIM_EGR_UG; /* load PSC and ARR */".into());
        tim1.push("TIM1->CR1 = TIM_CR1_ARPE | TIM_CR1_CEN; /* up-counting, ARR preloaded */".into());
        tim1.extend(trip.iter().flat_map(|t| t.enable.iter().cloned()));
        tim1_setup = tim1;
        facts.push(format!(
            "TIM1: {} (APB2 timer clock, 2 x PCLK2) / (PSC {} + 1) / (ARR {} + 1) = {:.3} Hz for {} ({:+.0} ppm); duty resolution 1/{}",
            frequency(clk),
            t.divider - 1,
            t.counts - 1,
            t.actual_hz,
            frequency(f),
            t.error_ppm(f),
            t.counts
        ));
    }

    // The calibration's status pin: PD14, the Discovery's red user LED LD5 (ST UM1472, "LEDs"),
    // unless the model has put another block's pin there.
    let failed = prog.calibration.as_ref().map_or(&[][..], |c| c.failed.as_slice());
    let led = Gpio { port: 'D', bit: 14 };
    let status = if failed.is_empty() {
        None
    } else if used.contains(&led) {
        facts.push(
            "Calibration status: no status pin, as PD14 (the Discovery's red LED) is in use; the telemetry flag says it"
                .to_string(),
        );
        None
    } else {
        used.push(led);
        port_on(led, &mut ahb1);
        pins_setup.push("/* PD14, the red LED LD5, shows a failed calibration: low (BSRR bit 16 + 14, RM0090".into());
        pins_setup.push(" * section 8.4.7), then an output (MODER14 = 01, section 8.4.1). */".into());
        pins_setup.push("GPIOD->BSRR = 1u << 30u;".into());
        pins_setup.push("GPIOD->MODER = (GPIOD->MODER & ~(3u << 28u)) | (1u << 28u);".into());
        facts.push(
            "Calibration status: PD14 (the Discovery's red LED LD5) goes high, latched, when a power-up calibration fails"
                .to_string(),
        );
        let any: Vec<String> = failed.iter().map(|&f| format!("controller.{}", prog.state[f].name)).collect();
        Some(any.join(" || "))
    };

    let mut apb1 = vec!["RCC_APB1ENR_TIM6EN"];
    let mut ring = (0, String::new());
    if let Some(link) = &prog.link {
        // USART2 on PA2 (TX) / PA3 (RX), AF7: the Discovery's ST-LINK/V2-A virtual COM port.
        let (tx, rx) = (Gpio { port: 'A', bit: 2 }, Gpio { port: 'A', bit: 3 });
        if let Some(&g) = used.iter().find(|g| **g == tx || **g == rx) {
            return Err(CodegenError::invalid(format!(
                "{g} carries the rip link (USART2 on PA2/PA3, the Discovery's virtual COM port)"
            ))
            .with_help("move that block to another pin, or remove `[target] telemetry`"));
        }
        let serial = target.serial.as_ref().ok_or_else(|| CodegenError::invalid("the STM32F4 has no serial port"))?;
        let usart2 = rip_model::target::Serial { clock_hz: tree.pclk1() as u64, ..serial.clone() };
        let (brr, actual) = usart2.divider(link.baud).map_err(CodegenError::invalid)?;
        port_on(tx, &mut ahb1);
        apb1.push("RCC_APB1ENR_USART2EN");
        pins_setup.push(
            "GPIOA->AFR[0] = (GPIOA->AFR[0] & ~(0xFFu << 8u)) | (0x77u << 8u); /* PA2, PA3: AF7 = USART2 */".into(),
        );
        pins_setup.push(
            "GPIOA->MODER = (GPIOA->MODER & ~(0xFu << 4u)) | (0xAu << 4u); /* PA2, PA3: alternate function */".into(),
        );
        pins_setup.push(format!(
            "USART2->BRR = {brr}u; /* {} baud: PCLK1 {} / {brr} = {actual:.0} */",
            link.baud,
            frequency(tree.pclk1())
        ));
        pins_setup.push(
            "USART2->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE; /* the rip link, 8N1, receive interrupt */"
                .into(),
        );
        pins_setup.push("NVIC->ISER[USART2_IRQn / 32] = 1u << (USART2_IRQn % 32); /* priority 0 */".into());
        ring = rx_ring(link.baud, prog.period);
        facts.push(format!(
            "Link: USART2 (PA2 TX, PA3 RX) at {} baud (BRR = {brr}: {actual:.0} baud), telemetry every {} steps (rip_link.c)",
            link.baud, link.decimation
        ));
    }
    let mut setup = Vec::new();
    if timer1.is_some() {
        setup.push("/* A debugger halt stops TIM1 and disables its outputs as if MOE were 0 (RM0090".into());
        setup.push(" * section 17.3.21, section 38.16.5 DBG_TIM1_STOP); BDTR.OSSI = 1 drives them low. */".into());
        setup.push("DBGMCU->APB2FZ |= DBGMCU_APB2_FZ_DBG_TIM1_STOP;".into());
    }
    if !ahb1.is_empty() {
        setup.push(format!("RCC->AHB1ENR |= {};", ahb1.join(" | ")));
    }
    setup.push(format!("RCC->APB1ENR |= {};", apb1.join(" | ")));
    if !apb2.is_empty() {
        setup.push(format!("RCC->APB2ENR |= {};", rcc_bits(&apb2)));
    }
    setup.push("(void)RCC->APB2ENR; /* the clocks are on two AHB cycles after the write (ST errata) */".into());
    setup.extend(pins_setup);
    setup.extend(adc_setup);
    setup.extend(tim1_setup);
    setup.push(format!("TIM6->PSC = {}u;", st.psc));
    setup.push(format!("TIM6->ARR = {}u;", st.arr));
    setup.push("TIM6->EGR = TIM_EGR_UG; /* load PSC */".into());
    setup.push("TIM6->SR = 0u;".into());
    setup.push("TIM6->DIER = TIM_DIER_UIE;".into());
    setup.push("/* TIM6 at priority 1 (the upper four bits, RM0090 section 12.1.1; PM0214 section".into());
    setup.push(" * 4.3.7): the trip and the link's receive, at 0, preempt the step. */".into());
    setup.push("NVIC->IPR[TIM6_DAC_IRQn / 4] |= 0x10u << (8u * (TIM6_DAC_IRQn % 4));".into());
    setup.push("NVIC->ISER[TIM6_DAC_IRQn / 32] = 1u << (TIM6_DAC_IRQn % 32);".into());
    let start = vec!["TIM6->CR1 = TIM_CR1_CEN; /* the first step one period from now */".to_string()];
    let watchdog = if model.target.as_ref().is_none_or(|t| t.watchdog == Watchdog::Serviced) {
        let (lines, fact) = iwdg_lines(prog.period)?;
        facts.push(fact);
        Some(lines)
    } else {
        facts.push("Watchdog: off (`watchdog = \"off\"`): the IWDG is never started".into());
        None
    };
    let mut safe_doc = vec![
        "Reset leaves every pin a floating input (RM0090 section 8.3.1) and TIM1 off, so the".to_string(),
        "driver's inputs need pull-downs to read off until main() drives them; a watchdog reset".to_string(),
        "is a reset.".to_string(),
    ];
    if safe.is_empty() {
        safe_doc.push("This model drives no bridge: nothing to turn off.".into());
    }

    let banner = super::main_banner(
        &[
            format!(" main.c - STM32F407 firmware of `{name}`, generated by rip {}.", meta.version),
            " Board: STM32F407G-DISC1 (Discovery), 8 MHz HSE crystal.".to_string(),
        ],
        prog,
        meta,
        &facts,
    );
    let has_trip = trip.is_some();
    let main = MainC {
        banner,
        name,
        has_adc: !prog.sensors.is_empty(),
        safe_doc,
        safe,
        watchdog,
        trip: trip.map(|t| t.doc),
        status,
        rx_ring: ring.0,
        rx_doc: ring.1,
        setup,
        start,
        reads,
        writes,
        has_params: !prog.tunables.is_empty(),
        link: prog.link.is_some(),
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
    let mut files = vec![Marked { path: "main.c".into(), text: render(main.render()) }];
    files.extend(board_files(target, meta.version)?);
    files.extend([
        Marked { path: "rip_pil.c".into(), text: super::pil_source(prog, meta) },
        Marked { path: "rip_pil_port.h".into(), text: PIL_PORT_H.to_string() },
        Marked { path: "Makefile".into(), text: render(make.render()) },
        Marked { path: "README.md".into(), text: render(readme.render()) },
    ]);
    // main.c's `volatile uint32_t rip_tripped`, for the telemetry's tripped flag.
    files.extend(super::link::files(prog, meta, super::cortex_m4::LINK_PORT_H, has_trip.then_some("uint32_t")));
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_serial_clock_of_the_description_is_pclk1() {
        let t = rip_model::target::find("stm32f4").unwrap();
        let tree = clock_tree(t).unwrap();
        assert_eq!(t.serial.as_ref().unwrap().clock_hz as f64, tree.pclk1());
    }

    #[test]
    fn ten_ms_on_tim6_is_exact() {
        let t = step_timer(84e6, 0.01).unwrap();
        assert_eq!((t.psc, t.arr), (13, 59999));
        assert_eq!(t.actual, 0.01);
        assert!(step_timer(84e6, 1.0 / 84e6).is_err());
        assert!(step_timer(84e6, 100.0).is_err());
    }

    #[test]
    fn the_trip_goes_to_tim1_bkin_on_af1_with_the_polarity_of_its_level() {
        // DS8626 Table 9: TIM1_BKIN is AF1 of PA6, PB12 and PE15.
        let low = trip_plan("PE15", true).unwrap();
        assert_eq!(low.pin, Gpio { port: 'E', bit: 15 });
        assert_eq!(low.bdtr, ["TIM_BDTR_BKE"], "BKP = 0: active low (RM0090 section 17.4.18)");
        assert!(low.gpio[0].contains("(1u << 30u)"), "PUPDR15 = 01, pull-up: {}", low.gpio[0]);
        assert!(low.gpio[1].starts_with("GPIOE->AFR[1]") && low.gpio[1].contains("(1u << 28u)"), "{}", low.gpio[1]);
        assert!(low.gpio[2].contains("(2u << 30u)"), "{}", low.gpio[2]);
        let high = trip_plan("PA6", false).unwrap();
        assert_eq!(high.bdtr, ["TIM_BDTR_BKE", "TIM_BDTR_BKP"]);
        assert!(high.gpio[0].contains("(2u << 12u)"), "pull-down: {}", high.gpio[0]);
        assert!(high.gpio[1].starts_with("GPIOA->AFR[0]") && high.gpio[1].contains("(1u << 24u)"));
        assert!(trip_plan("PB12", true).unwrap().gpio[1].starts_with("GPIOB->AFR[1]"));
        for bad in ["PE14", "PA7", "PDPINTA"] {
            assert!(trip_plan(bad, true).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_receive_ring_holds_two_periods_of_bytes() {
        // 115200 baud, 8N1: 11520 bytes/s; a 10 ms period brings 116, twice that rounds up to 256.
        assert_eq!(rx_ring(115_200, 0.01).0, 256);
        assert_eq!(rx_ring(250_000, 0.001).0, 64);
        assert_eq!(rx_ring(9_600, 0.0001).0, 16, "at least 16");
        let (big, doc) = rx_ring(115_200, 1.0);
        assert_eq!(big, 4096);
        assert!(doc.contains("must take less"), "{doc}");
    }

    #[test]
    fn channels_and_pins_parse_both_ways() {
        assert_eq!(adc_channel("ADC1_IN1"), Some((1, Gpio { port: 'A', bit: 1 })));
        assert_eq!(adc_channel("PC5"), Some((15, Gpio { port: 'C', bit: 5 })));
        assert_eq!(adc_channel("PB1"), Some((9, Gpio { port: 'B', bit: 1 })));
        for bad in ["ADC1_IN16", "ADC1_IN01", "PD0", "PA", "ADC0"] {
            assert_eq!(adc_channel(bad), None, "{bad}");
        }
        assert_eq!(gpio("PE15"), Some(Gpio { port: 'E', bit: 15 }));
        assert_eq!(gpio("PF1"), None);
        assert_eq!(gpio("PE16"), None);
    }
}
