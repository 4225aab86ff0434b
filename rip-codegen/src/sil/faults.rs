//! Fault-injection scenarios that the harness adds for every model, whatever its own scenarios:
//! the ADC stuck at 0, at full scale and at mid-scale, a noise burst, a full-scale jump, a motor
//! stall and a supply sag to 50 %. Each starts from 2° of tilt, lets the controller act for
//! 0.5 s, then applies the fault for 1 s (the stall and the sag to the end), over 2.5 s.

use rip_model::ir::{Fault, FaultKind, Model, Scenario};
use rip_model::plant::sensors;

/// The fault scenarios of `model` (none without a plant). Sensor faults go on the first ADC
/// channel (or the first sensor).
pub fn scenarios(model: &Model) -> Vec<Scenario> {
    let Some(plant) = &model.plant else { return Vec::new() };
    let Some(sensor) = plant.sensors.iter().find(|s| sensors::max_count(s).is_some()).or(plant.sensors.first()) else {
        return Vec::new();
    };
    let full = i64::from(sensors::max_count(sensor).unwrap_or(4095));
    let ch = || sensor.channel.clone();
    let base = Scenario {
        initial_tilt: 2f64.to_radians(),
        description: Some("fault injected by the SIL harness".into()),
        ..rip_model::sim::plain_scenario("fault", 2.5)
    };
    let window = Some(1.0);
    let kinds: Vec<(&str, Option<f64>, FaultKind)> = vec![
        ("fault-adc-stuck-0", window, FaultKind::AdcStuck { channel: ch(), counts: 0 }),
        ("fault-adc-stuck-full", window, FaultKind::AdcStuck { channel: ch(), counts: full }),
        ("fault-adc-stuck-mid", window, FaultKind::AdcStuck { channel: ch(), counts: (full + 1) / 2 }),
        ("fault-noise-burst", window, FaultKind::NoiseBurst { channel: ch(), noise: 0.05 }),
        ("fault-adc-jump-full", window, FaultKind::AdcJump { channel: ch(), counts: full }),
        ("fault-motor-stall", None, FaultKind::MotorStall),
        ("fault-supply-sag-50", None, FaultKind::SupplySag { supply: 0.5 }),
    ];
    kinds
        .into_iter()
        .map(|(name, duration, kind)| Scenario {
            name: name.into(),
            faults: vec![Fault { at: 0.5, duration, kind }],
            ..base.clone()
        })
        .collect()
}
