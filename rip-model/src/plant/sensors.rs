//! Sensors: potentiometer into an ADC, and quadrature encoder, turning angles into raw counts.
//!
//! Pendulum sensors measure the tilt `θ2 − π` wrapped to (−π, π] (upright = 0); arm sensors measure
//! θ1 unwrapped. Noise is Gaussian, drawn from a `ChaCha8Rng` seeded explicitly, so a seed fixes
//! the whole noise sequence.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::{PI, TAU};

use crate::plant::dynamics::State;
use crate::plant::params::{Measured, Sensor, SensorKind};

/// The pendulum's tilt from upright, `θ2 − π` wrapped to (−π, π], rad.
pub fn tilt(theta2: f64) -> f64 {
    let a = (theta2 - PI).rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

/// The angle `sensor` measures at state `x`, rad.
pub fn measured_angle(sensor: &Sensor, x: &State) -> f64 {
    match sensor.measures {
        Measured::Pendulum => tilt(x[2]),
        Measured::Arm => x[0],
    }
}

/// Potentiometer + ADC: `volts = zero_voltage + angle·volts_per_rad + noise`, clamped to
/// `[0, adc_range]`, quantised round-to-nearest as `volts/adc_range·2^bits` and clamped to
/// `0..=2^bits−1` (the F2812 convention: 1.5 V of 3 V reads 2048 of 4096).
pub fn pot_counts(
    volts_per_rad: f64,
    zero_voltage: f64,
    adc_range: f64,
    bits: u32,
    angle: f64,
    noise_volts: f64,
) -> i32 {
    let full = f64::from(1u32 << bits.min(30)); // ≤ 30 bits keeps the count inside i32
    let v = (zero_voltage + angle * volts_per_rad + noise_volts).clamp(0.0, adc_range);
    let counts = (v / adc_range * full).round().clamp(0.0, full - 1.0);
    if counts.is_nan() { 0 } else { counts as i32 }
}

/// Quadrature encoder: `floor(angle/(2π)·counts_per_rev)`, saturating at the i32 range.
pub fn encoder_counts(angle: f64, counts_per_rev: u32) -> i32 {
    // `as` saturates out-of-range floats and maps NaN to 0, which is what a counter would show.
    (angle / TAU * f64::from(counts_per_rev)).floor() as i32
}

/// The sensors' noise source. Draws one standard normal per potentiometer per sample whether
/// noise is on or not, so switching noise off does not shift later draws.
#[derive(Debug, Clone)]
pub struct SensorBank {
    rng: ChaCha8Rng,
}

impl SensorBank {
    /// A noise source seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// Samples all `sensors` at state `x` into `out` (cleared first), in model order.
    /// `noise` switches the potentiometers' own Gaussian noise on or off; `extra_volts[i]` (if
    /// present) is the standard deviation of further independent noise on sensor `i`, V (a
    /// noise-burst fault), combined with the sensor's own as `√(σ² + σ_extra²)`.
    pub fn sample(&mut self, sensors: &[Sensor], x: &State, noise: bool, extra_volts: &[f64], out: &mut Vec<i32>) {
        out.clear();
        for (i, s) in sensors.iter().enumerate() {
            let angle = measured_angle(s, x);
            let c = match s.kind {
                SensorKind::Potentiometer { volts_per_rad, zero_voltage, adc_range, bits, noise_std } => {
                    let z: f64 = self.rng.sample(StandardNormal);
                    let own = if noise { noise_std } else { 0.0 };
                    let extra = extra_volts.get(i).copied().unwrap_or(0.0);
                    let std = if extra == 0.0 { own } else { own.hypot(extra) };
                    pot_counts(volts_per_rad, zero_voltage, adc_range, bits, angle, z * std)
                }
                SensorKind::Encoder { counts_per_rev } => encoder_counts(angle, counts_per_rev),
            };
            out.push(c);
        }
    }
}

/// Counts per radian of `sensor` (the slope of its conversion, ignoring quantisation).
pub fn counts_per_rad(sensor: &Sensor) -> f64 {
    match sensor.kind {
        SensorKind::Potentiometer { volts_per_rad, adc_range, bits, .. } => {
            volts_per_rad / adc_range * f64::from(1u32 << bits.min(30))
        }
        SensorKind::Encoder { counts_per_rev } => f64::from(counts_per_rev) / TAU,
    }
}

/// The reading of `sensor` at angle 0 without noise or quantisation, counts (the conversion's offset).
pub fn zero_counts(sensor: &Sensor) -> f64 {
    match sensor.kind {
        SensorKind::Potentiometer { zero_voltage, adc_range, bits, .. } => {
            zero_voltage / adc_range * f64::from(1u32 << bits.min(30))
        }
        SensorKind::Encoder { .. } => 0.0,
    }
}

/// Largest count a sensor can report, if it has one (ADC full scale); `None` for encoders.
pub fn max_count(sensor: &Sensor) -> Option<i32> {
    match sensor.kind {
        SensorKind::Potentiometer { bits, .. } => Some(((1u32 << bits.min(30)) - 1) as i32),
        SensorKind::Encoder { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VPR: f64 = 3.0 / TAU; // 360° over 3 V

    #[test]
    fn tilt_wraps_to_half_open_interval() {
        assert_eq!(tilt(PI), 0.0);
        assert!((tilt(PI + 0.1) - 0.1).abs() < 1e-15);
        assert!((tilt(PI - 0.1) + 0.1).abs() < 1e-15);
        assert_eq!(tilt(0.0), PI); // hanging reads +π, never −π
        assert_eq!(tilt(TAU), PI);
        assert!((tilt(3.0 * PI + 0.2) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn potentiometer_quantises_and_clamps() {
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 12, 0.0, 0.0), 2048); // upright
        // ±10° is ±114 counts (the paper's tolerance gate).
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 12, 10f64.to_radians(), 0.0), 2162);
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 12, -10f64.to_radians(), 0.0), 1934);
        // Round to nearest: half an LSB above 2048 rounds up, a bit less rounds down.
        let lsb = 3.0 / 4096.0;
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 12, 0.0, 0.51 * lsb), 2049);
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 12, 0.0, 0.49 * lsb), 2048);
        // Clamping at both rails, including 3 V exactly (4096 → 4095).
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 12, PI, 0.0), 4095);
        assert_eq!(pot_counts(VPR, 2.9, 3.0, 12, 1.0, 0.0), 4095);
        assert_eq!(pot_counts(VPR, 0.1, 3.0, 12, -1.0, 0.0), 0);
        assert_eq!(pot_counts(VPR, 1.5, 3.0, 10, 0.0, 0.0), 512);
    }

    #[test]
    fn encoder_floors_signed() {
        assert_eq!(encoder_counts(0.0, 4096), 0);
        assert_eq!(encoder_counts(TAU, 4096), 4096);
        assert_eq!(encoder_counts(-1e-9, 4096), -1);
        assert_eq!(encoder_counts(0.5 * TAU / 4096.0, 4096), 0);
        assert_eq!(encoder_counts(-TAU * 2.5, 1000), -2500);
        assert_eq!(encoder_counts(1e12, 4096), i32::MAX);
    }

    #[test]
    fn noise_is_seeded_and_switchable() {
        let p = crate::plant::fixtures::paper();
        let x = [0.0, 0.0, PI + 0.01, 0.0, 0.0];
        let run = |seed, noise| {
            let mut b = SensorBank::new(seed);
            let mut out = Vec::new();
            (0..200)
                .map(|_| {
                    b.sample(&p.sensors, &x, noise, &[], &mut out);
                    out[0]
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7, true), run(7, true));
        assert_ne!(run(7, true), run(8, true));
        let quiet = run(7, false);
        assert!(quiet.iter().all(|&c| c == quiet[0]));
        let noisy = run(7, true);
        assert!(noisy.iter().any(|&c| c != quiet[0]));
    }
}
