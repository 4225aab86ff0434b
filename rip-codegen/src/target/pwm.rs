//! PWM and timer arithmetic.

/// A GP timer set-up for one PWM frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmTiming {
    /// Period register value (counts per half period in up/down mode, per period in up mode).
    pub period: u16,
    /// Prescaler exponent: the timer counts the clock divided by 2^prescale.
    pub prescale: u32,
    /// The frequency this gives, Hz.
    pub actual_hz: f64,
}

impl PwmTiming {
    /// Relative error of the frequency, in parts per million.
    pub fn error_ppm(&self, requested: f64) -> f64 {
        (self.actual_hz - requested) / requested * 1e6
    }
}

/// Largest relative frequency error accepted, 1 %.
pub const MAX_ERROR: f64 = 0.01;

/// Timer set-up for continuous up/down counting (symmetric PWM): the counter runs 0 → PR → 0,
/// so f_pwm = clock / 2^prescale / (2 · PR) and PR = round(clock / 2^prescale / (2 · f_pwm)). The
/// smallest prescaler whose PR fits in `max_prescale` and 16 bits is chosen, for the finest duty
/// resolution.
pub fn up_down(clock_hz: f64, pwm_hz: f64, max_prescale: u32) -> Result<PwmTiming, String> {
    if pwm_hz.is_nan() || pwm_hz <= 0.0 {
        return Err("the PWM frequency must be positive".into());
    }
    for prescale in 0..=max_prescale {
        let tick = clock_hz / f64::from(1u32 << prescale);
        let pr = (tick / (2.0 * pwm_hz)).round();
        if pr > f64::from(u16::MAX) {
            continue;
        }
        if pr < 2.0 {
            return Err(format!(
                "{} is too fast for a {} timer clock: the period would be {pr} counts",
                crate::backend::frequency(pwm_hz),
                crate::backend::frequency(clock_hz)
            ));
        }
        let t = PwmTiming { period: pr as u16, prescale, actual_hz: tick / (2.0 * pr) };
        if t.error_ppm(pwm_hz).abs() > MAX_ERROR * 1e6 {
            return Err(format!(
                "{} cannot be made within 1 %: the nearest is {:.1} Hz",
                crate::backend::frequency(pwm_hz),
                t.actual_hz
            ));
        }
        return Ok(t);
    }
    Err(format!("{} is too slow for the PWM timer even with its largest prescaler", crate::backend::frequency(pwm_hz)))
}

/// An up-counting (sawtooth) PWM timer set-up: the counter runs 0 → `counts` − 1 and wraps, so
/// f_pwm = clock / divider / counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpTiming {
    /// Counts per PWM period (the top register holds `counts − 1`).
    pub counts: u16,
    /// Clock divider (prescaler) of the timer.
    pub divider: u32,
    /// The frequency this gives, Hz.
    pub actual_hz: f64,
}

impl UpTiming {
    /// Relative error of the frequency, in parts per million.
    pub fn error_ppm(&self, requested: f64) -> f64 {
        (self.actual_hz - requested) / requested * 1e6
    }
}

/// Timer set-up for up counting: the smallest of `dividers` (ascending) whose period
/// `round(clock / divider / f_pwm)` fits 16 bits, for the finest duty resolution.
pub fn up(clock_hz: f64, pwm_hz: f64, dividers: &[u32]) -> Result<UpTiming, String> {
    if pwm_hz.is_nan() || pwm_hz <= 0.0 {
        return Err("the PWM frequency must be positive".into());
    }
    for &d in dividers {
        let tick = clock_hz / f64::from(d);
        let n = (tick / pwm_hz).round();
        if n > f64::from(u16::MAX) {
            continue;
        }
        if n < 2.0 {
            return Err(format!(
                "{} is too fast for a {} timer clock: the period would be {n} counts",
                crate::backend::frequency(pwm_hz),
                crate::backend::frequency(clock_hz)
            ));
        }
        let t = UpTiming { counts: n as u16, divider: d, actual_hz: tick / n };
        if t.error_ppm(pwm_hz).abs() > MAX_ERROR * 1e6 {
            return Err(format!(
                "{} cannot be made within 1 %: the nearest is {:.1} Hz",
                crate::backend::frequency(pwm_hz),
                t.actual_hz
            ));
        }
        return Ok(t);
    }
    Err(format!("{} is too slow for the PWM timer even with its largest prescaler", crate::backend::frequency(pwm_hz)))
}

/// The clock of a target's PWM timer, Hz: its `[pwm] timer_clock_hz`, else the CPU clock.
pub fn timer_clock_hz(target: &rip_model::target::TargetDesc) -> f64 {
    target.pwm.as_ref().map_or(target.cpu.clock_hz, |p| p.timer_clock_hz) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_pwm_is_exact() {
        let t = up_down(75e6, 20e3, 7).unwrap();
        assert_eq!((t.period, t.prescale), (1875, 0));
        assert_eq!(t.error_ppm(20e3), 0.0);
    }

    #[test]
    fn up_counting_picks_the_smallest_divider() {
        let t = up(16e6, 20e3, &[1, 8, 64, 256, 1024]).unwrap();
        assert_eq!((t.counts, t.divider), (800, 1));
        let t = up(16e6, 50.0, &[1, 8, 64, 256, 1024]).unwrap();
        assert_eq!((t.counts, t.divider), (40000, 8));
        assert!(up(16e6, 10e6, &[1]).is_err());
    }

    #[test]
    fn slow_pwm_uses_the_prescaler_and_fast_pwm_is_refused() {
        let t = up_down(75e6, 100.0, 7).unwrap();
        assert_eq!((t.period, t.prescale), (46875, 3));
        assert!(up_down(75e6, 30e6, 7).is_err());
        assert!(up_down(75e6, 1.0, 7).is_err());
    }
}
