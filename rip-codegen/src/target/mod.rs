//! Targets: what each adds to the portable core.
//!
//! A target description (`targets/*.toml`, loaded by [`rip_model::target`]) names the template
//! sets that make up its output. `core` is the portable C99 controller; `f2812` adds the
//! firmware of [`f2812`]. Targets whose templates are not written yet are refused with
//! [`ErrorKind::NotYetSupported`](crate::ErrorKind::NotYetSupported).

pub mod f2812;
pub mod pwm;

use crate::error::CodegenError;
use crate::lower::{PwmPeriod, TargetInfo};
use rip_model::target::TargetDesc;

/// PWM resolution of the portable core, in counts per period, unless the user overrides it.
pub const PORTABLE_PWM_PERIOD: u16 = 10_000;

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
}

impl<'t> Plan<'t> {
    /// The plan for `target`, or why it cannot be generated yet.
    pub fn for_target(target: &'t TargetDesc) -> Result<Self, CodegenError> {
        match target.name.as_str() {
            "c" => Ok(Plan::Portable),
            "f2812" => Ok(Plan::F2812(target)),
            other => Err(CodegenError::not_yet_supported(format!(
                "code generation for target `{other}` is not supported yet; today: f2812, c, rust"
            ))
            .with_help("generate `--target c` and add your own glue, or wait for the release that brings it")),
        }
    }

    /// What lowering needs to know.
    pub fn info(&self) -> Box<dyn TargetInfo + 't> {
        match self {
            Plan::Portable => Box::new(Portable),
            Plan::F2812(t) => Box::new(f2812::Info::new(t)),
        }
    }
}
