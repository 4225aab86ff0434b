//! The generated code as a [`rip_model::sim::Controller`]: SIL-C, SIL-Rust and SIL-firmware.

use super::SilError;
use super::ffi::Core;
use super::shim::FW_REGS;
use crate::program::{BridgeOutput, Program, Value};
use libloading::Library;
use rip_model::ir::Model;
use rip_model::plant::bridge::Actuation;
use rip_model::sim::{Controller, Probe};
use std::path::Path;

/// Which generated code runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// The portable C core (`--target c`).
    C,
    /// The no_std Rust crate (`--target rust`).
    Rust,
    /// The F2812 firmware in host mode, on virtual registers (`--target f2812`).
    Firmware,
}

impl Kind {
    /// The name in reports: `SIL-C`, `SIL-Rust`, `SIL-firmware`.
    pub fn label(self) -> &'static str {
        match self {
            Kind::C => "SIL-C",
            Kind::Rust => "SIL-Rust",
            Kind::Firmware => "SIL-firmware",
        }
    }

    /// The code-generation target it runs.
    pub fn target(self) -> &'static str {
        match self {
            Kind::C => "c",
            Kind::Rust => "rust",
            Kind::Firmware => "f2812",
        }
    }
}

/// One bridge after a step, decoded from the outputs (cores) or the registers (firmware).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BridgeState {
    /// Duty in compare counts, 0 … `period`.
    pub duty: u32,
    /// Forward pin driven.
    pub a: bool,
    /// Reverse pin driven.
    pub b: bool,
    /// The PWM period in counts.
    pub period: u32,
    /// Every compare register lay within the PWM period (cores: the duty did).
    pub compares_in_range: bool,
}

struct Firmware {
    reset: unsafe extern "C" fn(),
    step: unsafe extern "C" fn(*const i32, *mut u16),
    input: Vec<i32>,
    regs: [u16; 5],
    _lib: Library,
}

enum Engine {
    Core(Core),
    Firmware(Firmware),
}

/// Generated code behind the plant's [`Controller`] interface. Sensor counts are reordered from
/// the plant's sensor order into the program's inputs (by channel); the first bridge drives the
/// plant (pin a → IN1, pin b → IN2, duty/period → enable).
pub struct SilController {
    kind: Kind,
    prog: Program,
    engine: Engine,
    order: Vec<usize>,
    raw: Vec<i64>,
    bridges: Vec<BridgeState>,
}

impl std::fmt::Debug for SilController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SilController").field("kind", &self.kind).field("program", &self.prog.name).finish()
    }
}

fn pin(name: &str) -> Option<u32> {
    name.strip_prefix("PWM")?.parse().ok()
}

impl SilController {
    /// Loads the library `lib` built for `prog` (see [`super::build`]) as a controller of `model`'s
    /// plant.
    ///
    /// # Errors
    /// [`SilError::Load`] when the library or its symbols are missing, or a program input has no
    /// plant sensor.
    pub fn load(kind: Kind, lib: &Path, prog: &Program, model: &Model) -> Result<Self, SilError> {
        let plant =
            model.plant.as_ref().ok_or_else(|| SilError::Load(format!("model `{}` has no [plant]", model.name)))?;
        let mut order = vec![usize::MAX; prog.inputs.len()];
        for s in &prog.sensors {
            order[s.field] = plant
                .sensors
                .iter()
                .position(|p| p.channel == s.channel)
                .ok_or_else(|| SilError::Load(format!("no plant sensor is wired to `{}`", s.channel)))?;
        }
        let engine = match kind {
            Kind::C | Kind::Rust => Engine::Core(Core::load(lib, prog).map_err(SilError::Load)?),
            Kind::Firmware => {
                // The firmware keeps its state in globals: one private copy per controller.
                let l = super::cache::load_private_copy(lib).map_err(SilError::Load)?;
                // SAFETY: the driver's functions have exactly these signatures (see `shim`).
                let (reset, step) = unsafe {
                    let r = *l
                        .get::<unsafe extern "C" fn()>(b"rip_sil_fw_reset")
                        .map_err(|e| SilError::Load(e.to_string()))?;
                    let s = *l
                        .get::<unsafe extern "C" fn(*const i32, *mut u16)>(b"rip_sil_fw_step")
                        .map_err(|e| SilError::Load(e.to_string()))?;
                    (r, s)
                };
                Engine::Firmware(Firmware {
                    reset,
                    step,
                    input: vec![0; prog.inputs.len().max(1)],
                    regs: [0; 5],
                    _lib: l,
                })
            }
        };
        let mut c = SilController {
            kind,
            raw: vec![0; prog.inputs.len()],
            bridges: vec![BridgeState::default(); prog.bridges.len()],
            prog: prog.clone(),
            engine,
            order,
        };
        c.reset();
        Ok(c)
    }

    /// Which code this is.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// The program it was generated from.
    pub fn program(&self) -> &Program {
        &self.prog
    }

    /// One step on raw readings in the program's input order.
    pub fn step_raw(&mut self, raw: &[i64]) -> &[BridgeState] {
        match &mut self.engine {
            Engine::Core(core) => {
                core.step(raw);
                for (st, br) in self.bridges.iter_mut().zip(&self.prog.bridges) {
                    let period = match self.prog.params[br.period].value {
                        Value::U16(p) => u32::from(p),
                        _ => 0,
                    };
                    let duty = core.output(br.duty);
                    *st = BridgeState {
                        duty,
                        a: core.output(br.a) != 0,
                        b: core.output(br.b) != 0,
                        period,
                        compares_in_range: duty <= period,
                    };
                }
            }
            Engine::Firmware(fw) => {
                for (slot, &r) in fw.input.iter_mut().zip(raw) {
                    *slot = r.clamp(i32::MIN.into(), i32::MAX.into()) as i32;
                }
                // SAFETY: `input` holds one value per program input; `regs` has FW_REGS.len() slots.
                unsafe { (fw.step)(fw.input.as_ptr(), fw.regs.as_mut_ptr()) };
                for (st, br) in self.bridges.iter_mut().zip(&self.prog.bridges) {
                    *st = decode(&fw.regs, br);
                }
            }
        }
        &self.bridges
    }

    /// The latest step's raw readings, in the program's input order.
    pub fn last_raw(&self) -> &[i64] {
        &self.raw
    }

    /// The latest step's bridges.
    pub fn bridges(&self) -> &[BridgeState] {
        &self.bridges
    }

    /// The state struct's fields as raw bits (cores only; the firmware keeps its state private).
    pub fn state_bits(&self) -> Option<Vec<u32>> {
        match &self.engine {
            Engine::Core(c) => Some(c.state_bits()),
            Engine::Firmware(_) => None,
        }
    }

    /// The output struct's fields as raw bits (cores only).
    pub fn output_bits(&self) -> Option<Vec<u32>> {
        match &self.engine {
            Engine::Core(c) => Some((0..self.prog.outputs.len()).map(|i| c.output(i)).collect()),
            Engine::Firmware(_) => None,
        }
    }
}

/// Decodes a bridge from the EV-A registers: each PWMn has a 2-bit action at ACTRA bits
/// 2(n−1): 00 forced low, 01 active low, 10 active high, 11 forced high. A direction pin is driven
/// unless forced low. The enable pin's duty is T1PR when forced high, 0 when forced low,
/// T1PR − CMPRx when active high (high while T1CNT ≥ CMPRx) and CMPRx when active low.
pub fn decode(regs: &[u16; 5], br: &BridgeOutput) -> BridgeState {
    debug_assert_eq!(FW_REGS[4], "T1PR");
    let actra = u32::from(regs[0]);
    let period = u32::from(regs[4]);
    let action = |n: u32| (actra >> (2 * (n - 1))) & 3;
    let level = |name: &str| pin(name).is_some_and(|n| action(n) != 0);
    let duty = match pin(&br.pin_enable) {
        Some(n) => {
            let cmpr = u32::from(regs[n.div_ceil(2) as usize]);
            match action(n) {
                0 => 0,
                3 => period,
                2 => period.saturating_sub(cmpr),
                _ => cmpr,
            }
        }
        None => 0,
    };
    let compares_in_range = regs[1..4].iter().all(|&c| u32::from(c) <= period);
    BridgeState { duty, a: level(&br.pin_a), b: level(&br.pin_b), period, compares_in_range }
}

impl Controller for SilController {
    fn reset(&mut self) {
        match &mut self.engine {
            Engine::Core(c) => c.reset(),
            // SAFETY: the driver's reset takes no arguments.
            Engine::Firmware(fw) => unsafe { (fw.reset)() },
        }
        self.bridges.fill(BridgeState::default());
    }

    fn step(&mut self, counts: &[i32]) -> Actuation {
        for (r, &i) in self.raw.iter_mut().zip(&self.order) {
            *r = i64::from(counts[i]);
        }
        let raw = std::mem::take(&mut self.raw);
        self.step_raw(&raw);
        self.raw = raw;
        match self.bridges.first() {
            Some(b) if b.period > 0 => Actuation { in1: b.a, in2: b.b, duty: f64::from(b.duty) / f64::from(b.period) },
            _ => Actuation::OFF,
        }
    }

    fn probe(&self) -> Probe {
        Probe::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::{BridgeOutput, Origin};

    fn bridge() -> BridgeOutput {
        let origin = Origin { block: 0, id: "motor".into(), kind: "hbridge", line: 1, description: None };
        BridgeOutput {
            origin,
            pin_a: "PWM1".into(),
            pin_b: "PWM2".into(),
            pin_enable: "PWM4".into(),
            pwm_frequency: 20e3,
            duty: 0,
            a: 1,
            b: 2,
            period: 0,
        }
    }

    #[test]
    fn registers_decode_into_pins_and_duty() {
        let br = bridge();
        // PWM1 forced high, PWM4 active high with CMPR2 = 1875 - 1200: forward at 1200 counts.
        let d = decode(&[0x0003 | (2 << 6), 1875, 675, 1875, 1875], &br);
        assert_eq!(d, BridgeState { duty: 1200, a: true, b: false, period: 1875, compares_in_range: true });
        // PWM2 forced high, PWM4 forced high: reverse at 100 %.
        let d = decode(&[0x000C | (3 << 6), 1875, 0, 1875, 1875], &br);
        assert_eq!((d.duty, d.a, d.b), (1875, false, true));
        // Everything forced low: off, whatever CMPR2 holds; a compare beyond T1PR is flagged.
        let d = decode(&[0, 1875, 9999, 1875, 1875], &br);
        assert_eq!((d.duty, d.a, d.b, d.compares_in_range), (0, false, false, false));
    }
}
