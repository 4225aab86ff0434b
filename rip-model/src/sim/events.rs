//! A scenario's disturbances and faults, resolved against the plant once before a run.
//!
//! The scenario type is [`crate::ir::Scenario`], as elaboration produces it; this module turns its
//! channel names into sensor indices and its events into time windows the engine can query.
//!
//! Timing: torque steps are evaluated at every RK4 stage time, so they switch inside a substep
//! rather than at its boundaries (no event location); impulses and plant faults (stall, supply
//! sag) take effect at the first integration substep boundary at or after their time; sensor
//! faults at the first sample at or after it. A fault without a duration lasts to the end.

use crate::ir::{DisturbanceKind, FaultKind, Joint, Scenario};
use crate::plant::params::{PlantParams, SensorKind};

/// Slack for comparing event times with sample/substep times computed as `k·period + j·h`.
pub const TIME_SLACK: f64 = 1e-9;

/// A half-open time window `[start, end)`, s; `end` may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// First instant inside, s.
    pub start: f64,
    /// First instant outside, s.
    pub end: f64,
}

impl Window {
    fn new(at: f64, duration: Option<f64>) -> Self {
        Self { start: at, end: duration.map_or(f64::INFINITY, |d| at + d) }
    }

    /// Whether the sample or substep boundary at `t` lies inside, with [`TIME_SLACK`].
    pub fn contains(&self, t: f64) -> bool {
        t + TIME_SLACK >= self.start && t + TIME_SLACK < self.end
    }
}

/// A sensor fault, on the sensor with index `sensor` in `PlantParams::sensors`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SensorFault {
    Stuck(i32),
    Jump(i32),
    Burst(f64),
}

/// The events of one scenario, resolved against one plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Events {
    /// Impulses `(time, joint, N·m·s)`, sorted by time (stable for equal times).
    pub impulses: Vec<(f64, Joint, f64)>,
    /// Torque steps `(window, joint, N·m)`.
    steps: Vec<(Window, Joint, f64)>,
    /// Motor stalls.
    stalls: Vec<Window>,
    /// Supply sags `(window, remaining fraction)`.
    sags: Vec<(Window, f64)>,
    /// Sensor faults `(window, sensor index, fault)`.
    sensor_faults: Vec<(Window, usize, SensorFault)>,
    /// Number of sensors.
    sensors: usize,
}

fn saturate(counts: i64) -> i32 {
    counts.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
}

impl Events {
    /// Resolves the events of `sc` against `plant`.
    ///
    /// # Errors
    /// A message if a fault names a channel that no sensor of the plant is wired to, or asks for
    /// a noise burst on an encoder (it has no analog signal to disturb).
    pub fn new(sc: &Scenario, plant: &PlantParams) -> Result<Self, String> {
        let index = |channel: &str| {
            plant.sensors.iter().position(|s| s.channel == channel).ok_or_else(|| {
                format!("scenario `{}`: a fault names channel `{channel}`, but no sensor is wired to it", sc.name)
            })
        };
        let mut ev = Events {
            impulses: Vec::new(),
            steps: Vec::new(),
            stalls: Vec::new(),
            sags: Vec::new(),
            sensor_faults: Vec::new(),
            sensors: plant.sensors.len(),
        };
        for d in &sc.disturbances {
            match d.kind {
                DisturbanceKind::Impulse { impulse } => ev.impulses.push((d.at, d.joint, impulse)),
                DisturbanceKind::Step { torque, duration } => {
                    ev.steps.push((Window::new(d.at, duration), d.joint, torque));
                }
            }
        }
        ev.impulses.sort_by(|a, b| a.0.total_cmp(&b.0));
        for f in &sc.faults {
            let w = Window::new(f.at, f.duration);
            match &f.kind {
                FaultKind::MotorStall => ev.stalls.push(w),
                FaultKind::SupplySag { supply } => ev.sags.push((w, *supply)),
                FaultKind::AdcStuck { channel, counts } => {
                    ev.sensor_faults.push((w, index(channel)?, SensorFault::Stuck(saturate(*counts))));
                }
                FaultKind::AdcJump { channel, counts } => {
                    ev.sensor_faults.push((w, index(channel)?, SensorFault::Jump(saturate(*counts))));
                }
                FaultKind::NoiseBurst { channel, noise } => {
                    let i = index(channel)?;
                    if matches!(plant.sensors[i].kind, SensorKind::Encoder { .. }) {
                        return Err(format!(
                            "scenario `{}`: a noise burst on `{channel}`, an encoder, has no analog signal to disturb",
                            sc.name
                        ));
                    }
                    ev.sensor_faults.push((w, i, SensorFault::Burst(*noise)));
                }
            }
        }
        Ok(ev)
    }

    /// No torque steps, motor stalls or supply sags: between impulses the plant sees only the
    /// held bridge voltage.
    pub fn is_quiet(&self) -> bool {
        self.steps.is_empty() && self.stalls.is_empty() && self.sags.is_empty()
    }

    /// Sum of the step torques active at `t`, `[arm, pendulum]`, N·m (exact comparison: `t` is an
    /// RK4 stage time).
    pub fn torque_at(&self, t: f64) -> [f64; 2] {
        let mut tau = [0.0; 2];
        for (w, joint, torque) in &self.steps {
            if t >= w.start && t < w.end {
                tau[usize::from(*joint == Joint::Pendulum)] += torque;
            }
        }
        tau
    }

    /// Supply scale at `t`: 1, or the lowest remaining fraction of the supply sags active then.
    pub fn supply_scale_at(&self, t: f64) -> f64 {
        self.sags.iter().filter(|(w, _)| w.contains(t)).map(|(_, s)| *s).fold(1.0, f64::min)
    }

    /// Whether a motor stall locks the arm at `t`.
    pub fn arm_locked_at(&self, t: f64) -> bool {
        self.stalls.iter().any(|w| w.contains(t))
    }

    /// Extra noise per sensor at sample time `t`, V standard deviation (bursts combine as a root
    /// sum of squares), into `out`.
    pub fn burst_noise_at(&self, t: f64, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.sensors, 0.0);
        for (w, i, f) in &self.sensor_faults {
            if let SensorFault::Burst(v) = f
                && w.contains(t)
            {
                out[*i] = out[*i].hypot(*v);
            }
        }
    }

    /// Applies the sensor faults active at sample time `t` to `counts` (in sensor order): jumps add
    /// to the reading, then a stuck sensor overrides it.
    pub fn corrupt_counts(&self, t: f64, counts: &mut [i32]) {
        for (w, i, f) in &self.sensor_faults {
            if let SensorFault::Jump(c) = f
                && w.contains(t)
            {
                counts[*i] = counts[*i].saturating_add(*c);
            }
        }
        for (w, i, f) in &self.sensor_faults {
            if let SensorFault::Stuck(c) = f
                && w.contains(t)
            {
                counts[*i] = *c;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Disturbance, Fault};
    use crate::plant::fixtures::paper;

    fn scenario() -> Scenario {
        Scenario {
            name: "t".into(),
            description: None,
            line: 1,
            duration: 2.0,
            initial_tilt: 0.0,
            initial_arm: 0.0,
            initial_rate: 0.0,
            noise: false,
            seed: 1,
            substeps: 10,
            delay: false,
            disturbances: vec![],
            faults: vec![],
            requirements: vec![],
        }
    }

    #[test]
    fn windows_are_half_open_and_faults_resolve_channels() {
        let mut sc = scenario();
        sc.disturbances = vec![
            Disturbance {
                joint: Joint::Arm,
                at: 0.5,
                kind: DisturbanceKind::Step { torque: 0.1, duration: Some(0.2) },
            },
            Disturbance {
                joint: Joint::Pendulum,
                at: 1.0,
                kind: DisturbanceKind::Step { torque: 0.3, duration: None },
            },
        ];
        sc.faults = vec![
            Fault { at: 0.1, duration: Some(0.1), kind: FaultKind::AdcJump { channel: "ADCINA0".into(), counts: 5 } },
            Fault { at: 0.15, duration: None, kind: FaultKind::AdcStuck { channel: "ADCINA0".into(), counts: 9 } },
            Fault { at: 0.3, duration: Some(0.5), kind: FaultKind::SupplySag { supply: 0.5 } },
            Fault { at: 0.4, duration: None, kind: FaultKind::SupplySag { supply: 0.7 } },
        ];
        let ev = Events::new(&sc, &paper()).unwrap();
        assert_eq!(ev.torque_at(0.49), [0.0, 0.0]);
        assert_eq!(ev.torque_at(0.5), [0.1, 0.0]);
        assert_eq!(ev.torque_at(0.7), [0.0, 0.0]);
        assert_eq!(ev.torque_at(5.0), [0.0, 0.3]);
        let mut c = [100];
        ev.corrupt_counts(0.1, &mut c);
        assert_eq!(c, [105]);
        let mut c = [100];
        ev.corrupt_counts(0.2, &mut c);
        assert_eq!(c, [9], "the jump has ended, the stuck fault holds");
        assert_eq!(ev.supply_scale_at(0.2), 1.0);
        assert_eq!(ev.supply_scale_at(0.45), 0.5);
        assert_eq!(ev.supply_scale_at(0.8), 0.7);
        assert!(!ev.arm_locked_at(1.0));
    }

    #[test]
    fn unknown_channel_is_refused() {
        let mut sc = scenario();
        sc.faults =
            vec![Fault { at: 0.0, duration: None, kind: FaultKind::AdcStuck { channel: "X".into(), counts: 0 } }];
        let err = Events::new(&sc, &paper()).unwrap_err();
        assert!(err.contains("`X`"), "{err}");
    }
}
