//! The H-bridge drivers an `hbridge` block can name, with the limits their datasheets state.
//!
//! `rip check` holds a model to these: the PWM frequency, the shortest pulse the dead-zone
//! compensation commands, the plant's current limit and its dead time. A value a datasheet does not
//! state is `None` and is not checked; the `generic` driver takes every limit from the model.

/// One driver's datasheet limits, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverLimits {
    /// Highest PWM frequency the driver is rated for, Hz.
    pub max_pwm_frequency: Option<f64>,
    /// Shortest input pulse the driver reproduces at its output, s.
    pub min_pulse: Option<f64>,
    /// Continuous output current it is rated for, A.
    pub current_limit: Option<f64>,
    /// Dead time it inserts (or needs) per switching edge, s.
    pub dead_time: Option<f64>,
}

impl DriverLimits {
    /// No limits: what `generic` starts from.
    pub const NONE: DriverLimits =
        DriverLimits { max_pwm_frequency: None, min_pulse: None, current_limit: None, dead_time: None };
}

/// A named driver part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driver {
    /// The value of `driver = "…"`.
    pub name: &'static str,
    /// The part as its maker writes it, for messages.
    pub part: &'static str,
    /// The document the limits come from.
    pub source: &'static str,
    /// Its limits.
    pub limits: DriverLimits,
}

/// The value of `driver` that states its limits in the model.
pub const GENERIC: &str = "generic";

/// The named drivers.
pub const DRIVERS: &[Driver] = &[
    // The paper's EMS 5A board. NXP data sheet MC33887 Rev. 17 (2018), §1 and §2: "PWM frequencies
    // up to 10 kHz"; "continuous DC load currents up to 5.0 A", peak current limiting from 5.2 A.
    Driver {
        name: "mc33887",
        part: "MC33887",
        source: "NXP MC33887 data sheet, Rev. 17 (2018), §1–2",
        limits: DriverLimits {
            max_pwm_frequency: Some(10e3),
            min_pulse: None,
            current_limit: Some(5.0),
            dead_time: None,
        },
    },
    // ST L298 datasheet (Jan 2000), electrical characteristics: commutation frequency fc 25 kHz
    // typical (the 40 kHz in the table's max column is not guaranteed, so the typical value is the
    // limit); absolute maximum DC output current 2 A per bridge.
    Driver {
        name: "l298n",
        part: "L298N",
        source: "ST L298 datasheet (Jan. 2000), absolute maximum ratings and electrical characteristics",
        limits: DriverLimits {
            max_pwm_frequency: Some(25e3),
            min_pulse: None,
            current_limit: Some(2.0),
            dead_time: None,
        },
    },
    // TI DRV8871 data sheet SLVSCY9B (2016), §1 and §6.3: 3.6 A peak drive, applied PWM up to
    // 200 kHz.
    Driver {
        name: "drv8871",
        part: "DRV8871",
        source: "TI DRV8871 data sheet SLVSCY9B (2016), §1 and §6.3",
        limits: DriverLimits {
            max_pwm_frequency: Some(200e3),
            min_pulse: None,
            current_limit: Some(3.6),
            dead_time: None,
        },
    },
];

/// Every accepted value of `driver`, `generic` first.
pub const DRIVER_NAMES: &[&str] = &[GENERIC, "mc33887", "l298n", "drv8871"];

/// The named driver `name`, if it is one (not `generic`).
pub fn named(name: &str) -> Option<&'static Driver> {
    DRIVERS.iter().find(|d| d.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_named_driver_is_a_choice_and_states_its_frequency_and_current() {
        assert_eq!(DRIVER_NAMES.len(), DRIVERS.len() + 1);
        for d in DRIVERS {
            assert!(DRIVER_NAMES.contains(&d.name), "{}", d.name);
            assert!(d.limits.max_pwm_frequency.is_some_and(|f| f > 0.0), "{}", d.name);
            assert!(d.limits.current_limit.is_some_and(|i| i > 0.0), "{}", d.name);
            assert!(!d.source.is_empty());
        }
        assert_eq!(named("mc33887").and_then(|d| d.limits.max_pwm_frequency), Some(10e3));
        assert!(named(GENERIC).is_none());
    }
}
