//! The controller's block diagram, linearised about an operating point into a discrete
//! state-space system from sensor counts to the driver's command.
//!
//! Every signal is written as `value₀ + row·z`, where `value₀` is its value at the operating point
//! and `z = [s; y]` stacks the deviations of the controller's states `s` and of the sensor counts
//! `y` (in `PlantParams::sensors` order). Blocks are evaluated in the model's schedule, with the
//! semantics documented in [`crate::spec::blocks`]; the result is
//!
//! ```text
//! s_{k+1} = Ac·s_k + Bc·y_k,    command_k = Cc·s_k + Dc·y_k
//! ```
//!
//! Nonlinear blocks are replaced by their slope at the operating point: a saturation or a PID's
//! output limits pass the signal inside their range and block it outside; a dead zone blocks it
//! inside its band; a tolerance gate or an `enable` takes its operating-point state. Each such
//! replacement that changes the loop is recorded as a [`Note`].

use nalgebra::{DMatrix, DVector};

use crate::ir::{BlockId, BlockKind, DerivativeOn, Model, PidForm};
use crate::plant::params::PlantParams;
use crate::plant::sensors;

/// A signal near the operating point: `value + row·z`.
#[derive(Debug, Clone, PartialEq)]
struct Affine {
    value: f64,
    row: DVector<f64>,
}

/// Something the linearisation had to assume or cut.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// A stable, kebab-case code.
    pub code: &'static str,
    /// The block concerned.
    pub block: String,
    /// What it means, in plain words.
    pub message: String,
}

/// The linearised controller.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearController {
    /// State matrix, n_s × n_s.
    pub a: DMatrix<f64>,
    /// Input matrix, n_s × n_y (per sensor count).
    pub b: DMatrix<f64>,
    /// Output row, 1 × n_s.
    pub c: DMatrix<f64>,
    /// Feedthrough, 1 × n_y.
    pub d: DMatrix<f64>,
    /// The command at the operating point (dimensionless, +1 full forward).
    pub command0: f64,
    /// The driver is enabled at the operating point.
    pub enabled: bool,
    /// Assumptions and cuts, in schedule order.
    pub notes: Vec<Note>,
    /// For each block, its linearised output: value at the operating point and its row over
    /// `[s; y]` (logic signals: 1 or 0 and a zero row).
    signals: Vec<Option<Affine>>,
    /// Number of controller states.
    states: usize,
}

/// Where each stateful block keeps its states in `s`.
fn allocate(model: &Model) -> (Vec<usize>, usize) {
    let mut first = vec![0; model.blocks.len()];
    let mut n = 0;
    for (i, b) in model.blocks.iter().enumerate() {
        first[i] = n;
        n += match &b.kind {
            BlockKind::Pid { params, .. } => match params.form {
                // I_{k−1}, d_{k−1}, filtered D_{k−1}
                PidForm::Positional => 3,
                // u_{k−1}, e_{k−1}, d_{k−1}, d_{k−2}, filtered ΔD_{k−1}
                PidForm::Velocity => 5,
            },
            BlockKind::Lowpass { .. } | BlockKind::UnitDelay { .. } => 1,
            _ => 0,
        };
    }
    (first, n)
}

/// The sensor index a controller input block reads.
fn sensor_of(plant: &PlantParams, channel: &str) -> Option<usize> {
    plant.sensors.iter().position(|s| s.channel == channel)
}

impl LinearController {
    /// Linearises `model`'s controller about the plant at rest with the pendulum upright and the
    /// arm at 0. The stateful blocks start at their steady state for that input (found by
    /// iterating the diagram with its delays until it settles).
    pub fn upright(model: &Model, plant: &PlantParams) -> Self {
        let y0: Vec<f64> = plant.sensors.iter().map(sensors::zero_counts).collect();
        Self::at(model, plant, &y0)
    }

    /// Linearises about sensor readings `y0` (counts, in sensor order).
    pub fn at(model: &Model, plant: &PlantParams, y0: &[f64]) -> Self {
        let ny = plant.sensors.len();
        let (first, ns) = allocate(model);
        let nz = ns + ny;
        // Operating-point values of the states that hold a copy of a signal (delays, filters,
        // previous errors): iterate until they settle.
        let mut held = vec![0.0; ns];
        for (i, b) in model.blocks.iter().enumerate() {
            match &b.kind {
                BlockKind::UnitDelay { initial, .. } | BlockKind::Lowpass { initial, .. } => held[first[i]] = *initial,
                _ => {}
            }
        }
        let mut lin = Self::evaluate(model, plant, y0, &first, ns, nz, &held);
        for _ in 0..=model.blocks.len() {
            let next = lin.held_values(model, &first, ns);
            if next == held {
                break;
            }
            held = next;
            lin = Self::evaluate(model, plant, y0, &first, ns, nz, &held);
        }
        lin
    }

    /// The operating-point values of the state variables that copy a signal, given the signals.
    fn held_values(&self, model: &Model, first: &[usize], ns: usize) -> Vec<f64> {
        let mut held = vec![0.0; ns];
        let value = |id: BlockId| self.signals[id].as_ref().map_or(0.0, |s| s.value);
        for (i, b) in model.blocks.iter().enumerate() {
            let k = first[i];
            match &b.kind {
                BlockKind::UnitDelay { input, .. } | BlockKind::Lowpass { input, .. } => held[k] = value(*input),
                BlockKind::Pid { input, measurement, params, .. } => {
                    let e = value(*input);
                    let d = match (params.derivative_on, measurement) {
                        (DerivativeOn::Measurement, Some(m)) => -value(*m),
                        _ => e,
                    };
                    match params.form {
                        PidForm::Positional => held[k + 1] = d,
                        PidForm::Velocity => {
                            // u_{k−1} stays at its reset value, 0: with e = 0 any output is a steady
                            // state of the velocity form, and the interpreter starts from 0.
                            held[k + 1] = e;
                            held[k + 2] = d;
                            held[k + 3] = d;
                        }
                    }
                }
                _ => {}
            }
        }
        held
    }

    #[allow(clippy::too_many_lines)]
    fn evaluate(
        model: &Model,
        plant: &PlantParams,
        y0: &[f64],
        first: &[usize],
        ns: usize,
        nz: usize,
        held: &[f64],
    ) -> Self {
        let t = model.period;
        let unit = |j: usize| {
            let mut r = DVector::zeros(nz);
            r[j] = 1.0;
            r
        };
        let zero = || DVector::<f64>::zeros(nz);
        let mut signals: Vec<Option<Affine>> = vec![None; model.blocks.len()];
        let mut next: Vec<Option<Affine>> = vec![None; ns];
        let mut notes = Vec::new();
        let mut command0 = 0.0;
        let mut command_row = zero();
        let mut enabled = true;
        // Outputs that do not depend on this step's inputs (delays) are known before the schedule.
        for (i, b) in model.blocks.iter().enumerate() {
            if let BlockKind::UnitDelay { .. } = b.kind {
                signals[i] = Some(Affine { value: held[first[i]], row: unit(first[i]) });
            }
        }
        let get = |signals: &[Option<Affine>], id: BlockId| {
            signals[id].clone().unwrap_or(Affine { value: 0.0, row: DVector::zeros(nz) })
        };
        let logic = |signals: &[Option<Affine>], id: Option<BlockId>| id.is_none_or(|g| get(signals, g).value != 0.0);
        for &i in &model.schedule {
            let b = &model.blocks[i];
            let k = first[i];
            let out = match &b.kind {
                BlockKind::Adc { channel, .. } | BlockKind::Encoder { channel, .. } => {
                    match sensor_of(plant, channel) {
                        Some(j) => Affine { value: y0[j], row: unit(ns + j) },
                        None => Affine { value: 0.0, row: zero() },
                    }
                }
                BlockKind::Constant { value, .. } => Affine { value: *value, row: zero() },
                BlockKind::Sum { terms } => terms.iter().fold(Affine { value: 0.0, row: zero() }, |acc, term| {
                    let s = get(&signals, term.source);
                    let sign = if term.negate { -1.0 } else { 1.0 };
                    Affine { value: acc.value + sign * s.value, row: acc.row + s.row * sign }
                }),
                BlockKind::Gain { input, k } => {
                    let s = get(&signals, *input);
                    Affine { value: k * s.value, row: s.row * *k }
                }
                BlockKind::Saturation { input, min, max } => {
                    let s = get(&signals, *input);
                    if s.value > *min && s.value < *max {
                        s
                    } else {
                        notes.push(Note {
                            code: "saturated-at-operating-point",
                            block: b.id.clone(),
                            message: format!(
                                "saturation `{}` sits at its limit at the operating point (input {}), so it passes no change: the loop is open there",
                                b.id, s.value
                            ),
                        });
                        Affine { value: s.value.clamp(*min, *max), row: zero() }
                    }
                }
                BlockKind::Deadzone { input, start, end } => {
                    let s = get(&signals, *input);
                    if s.value > *end {
                        Affine { value: s.value - end, row: s.row }
                    } else if s.value < *start {
                        Affine { value: s.value - start, row: s.row }
                    } else {
                        notes.push(Note {
                            code: "deadzone-at-operating-point",
                            block: b.id.clone(),
                            message: format!(
                                "dead zone `{}` outputs 0 for small inputs around the operating point: the loop is open for errors inside its band [{start}, {end}]",
                                b.id
                            ),
                        });
                        Affine { value: 0.0, row: zero() }
                    }
                }
                BlockKind::ToleranceGate { input, limit, center, .. } => {
                    let s = get(&signals, *input);
                    let armed = (s.value - center).abs() <= *limit;
                    Affine { value: f64::from(u8::from(armed)), row: zero() }
                }
                BlockKind::Lowpass { input, time_constant, .. } => {
                    let s = get(&signals, *input);
                    let a = 1.0 - (-t / time_constant).exp();
                    let value = held[k] + a * (s.value - held[k]);
                    let row = unit(k) * (1.0 - a) + s.row * a;
                    let y = Affine { value, row };
                    next[k] = Some(y.clone());
                    y
                }
                BlockKind::UnitDelay { input, .. } => {
                    next[k] = Some(get(&signals, *input));
                    get(&signals, i)
                }
                BlockKind::StateFeedback { inputs, gains } => {
                    inputs.iter().zip(gains).fold(Affine { value: 0.0, row: zero() }, |acc, (id, g)| {
                        let s = get(&signals, *id);
                        Affine { value: acc.value - g * s.value, row: acc.row - s.row * *g }
                    })
                }
                BlockKind::Pid { input, measurement, enable, params } => {
                    let e = get(&signals, *input);
                    let d = match (params.derivative_on, measurement) {
                        (DerivativeOn::Measurement, Some(m)) => {
                            let m = get(&signals, *m);
                            Affine { value: -m.value, row: -m.row }
                        }
                        _ => e.clone(),
                    };
                    let a = params.derivative_filter.map_or(1.0, |tf| t / (tf + t));
                    let (ki_t, kd_t) = (params.ki * t, params.kd / t);
                    let on = logic(&signals, *enable);
                    let (value, row) = match params.form {
                        PidForm::Positional => {
                            // I_k = I_{k−1} + ki·T·e_k; D_k = (1−a)·D_{k−1} + a·kd·(d_k − d_{k−1})/T
                            let i_row = unit(k) + &e.row * ki_t;
                            let i_val = held[k] + ki_t * e.value;
                            let d_row = unit(k + 2) * (1.0 - a) + (&d.row - unit(k + 1)) * (a * kd_t);
                            let d_val = a * kd_t * (d.value - held[k + 1]);
                            // Without ki the integral stays 0: a state that never moves, kept out of
                            // the loop so that it does not show up as a pole at z = 1.
                            next[k] = Some(if params.ki == 0.0 {
                                Affine { value: 0.0, row: zero() }
                            } else {
                                Affine { value: i_val, row: i_row.clone() }
                            });
                            next[k + 1] = Some(d.clone());
                            next[k + 2] = Some(Affine { value: d_val, row: d_row.clone() });
                            (params.kp * e.value + i_val + d_val, &e.row * params.kp + i_row + d_row)
                        }
                        PidForm::Velocity => {
                            // u_k = u_{k−1} + kp(e_k − e_{k−1}) + ki·T·e_k + ΔD_k,
                            // ΔD_k = (1−a)·ΔD_{k−1} + a·kd/T·(d_k − 2d_{k−1} + d_{k−2})
                            let dd_row =
                                unit(k + 4) * (1.0 - a) + (&d.row - unit(k + 2) * 2.0 + unit(k + 3)) * (a * kd_t);
                            let dd_val = a * kd_t * (d.value - 2.0 * held[k + 2] + held[k + 3]);
                            let row = unit(k) + (&e.row - unit(k + 1)) * params.kp + &e.row * ki_t + &dd_row;
                            let value = held[k] + params.kp * (e.value - held[k + 1]) + ki_t * e.value + dd_val;
                            next[k + 1] = Some(e.clone());
                            next[k + 2] = Some(d.clone());
                            next[k + 3] = Some(Affine { value: held[k + 2], row: unit(k + 2) });
                            next[k + 4] = Some(Affine { value: dd_val, row: dd_row });
                            (value, row)
                        }
                    };
                    let (lo, hi) =
                        (params.out_min.unwrap_or(f64::NEG_INFINITY), params.out_max.unwrap_or(f64::INFINITY));
                    let out = if !on {
                        notes.push(Note {
                            code: "disabled-at-operating-point",
                            block: b.id.clone(),
                            message: format!("pid `{}` is disabled at the operating point: its output is 0", b.id),
                        });
                        Affine { value: 0.0, row: zero() }
                    } else if value > lo && value < hi {
                        Affine { value, row }
                    } else {
                        notes.push(Note {
                            code: "saturated-at-operating-point",
                            block: b.id.clone(),
                            message: format!(
                                "pid `{}` sits at its output limit at the operating point ({value}): the loop is open there",
                                b.id
                            ),
                        });
                        Affine { value: value.clamp(lo, hi), row: zero() }
                    };
                    if params.form == PidForm::Velocity {
                        next[k] = Some(out.clone());
                    }
                    out
                }
                BlockKind::HBridge { input, enable, .. } => {
                    let s = get(&signals, *input);
                    enabled = logic(&signals, *enable);
                    command0 = s.value;
                    command_row = if enabled { s.row.clone() } else { zero() };
                    if !enabled {
                        notes.push(Note {
                            code: "disabled-at-operating-point",
                            block: b.id.clone(),
                            message: format!(
                                "driver `{}` is not enabled at the operating point: the motor is off",
                                b.id
                            ),
                        });
                    }
                    s
                }
            };
            signals[i] = Some(out);
        }
        let mut a = DMatrix::zeros(ns, ns);
        let mut bm = DMatrix::zeros(ns, nz - ns);
        for (j, n) in next.iter().enumerate() {
            // States never written (a disabled branch) keep their value.
            let row = n.as_ref().map_or_else(|| unit(j), |n| n.row.clone());
            for c in 0..ns {
                a[(j, c)] = row[c];
            }
            for c in ns..nz {
                bm[(j, c - ns)] = row[c];
            }
        }
        let c = DMatrix::from_fn(1, ns, |_, j| command_row[j]);
        let d = DMatrix::from_fn(1, nz - ns, |_, j| command_row[ns + j]);
        LinearController { a, b: bm, c, d, command0, enabled, notes, signals, states: ns }
    }

    /// Number of controller states (including ones no signal reaches).
    pub fn states(&self) -> usize {
        self.states
    }

    /// Block `id`'s output at the operating point.
    pub fn value(&self, id: BlockId) -> Option<f64> {
        self.signals.get(id)?.as_ref().map(|s| s.value)
    }

    /// Block `id`'s linearised output as a row over `[s; y]`: its dependence on the controller's
    /// states (first [`Self::states`] entries) and on the sensor counts.
    pub fn row(&self, id: BlockId) -> Option<&[f64]> {
        Some(self.signals.get(id)?.as_ref()?.row.as_slice())
    }

    /// How block `id`'s output changes *within the step* per count on each sensor (its
    /// feedthrough from the sensors, ignoring its dependence on the controller's states).
    pub fn sensitivity(&self, id: BlockId) -> Option<Vec<f64>> {
        let s = self.signals.get(id)?.as_ref()?;
        Some(s.row.as_slice()[self.states..].to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interp::Interpreter;
    use crate::plant::fixtures::paper_model;
    use crate::source::SourceFile;

    fn example(name: &str) -> Model {
        let path = format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        let c = crate::check_source(SourceFile::new(path, text));
        c.model.unwrap_or_else(|| panic!("{name}: {:?}", c.diagnostics))
    }

    /// Runs the interpreter and the linearised controller side by side on small count
    /// perturbations about upright; the commands must agree while nothing saturates.
    fn agrees_with_interpreter(m: &Model, amplitude: [i64; 2]) {
        let p = m.plant.clone().unwrap();
        let lin = LinearController::upright(m, &p);
        assert!(lin.enabled, "{:?}", lin.notes);
        let mut it = Interpreter::new(m);
        let chans: Vec<usize> =
            it.channels().iter().map(|c| p.sensors.iter().position(|s| s.channel == *c).unwrap()).collect();
        let y0: Vec<f64> = p.sensors.iter().map(sensors::zero_counts).collect();
        let hb = m.blocks.iter().position(|b| matches!(b.kind, BlockKind::HBridge { .. })).unwrap();
        let mut s = DVector::<f64>::zeros(lin.states());
        let (mut worst, mut largest) = (0.0_f64, 0.0_f64);
        for k in 0..200u32 {
            // A deterministic, non-periodic wiggle of a few counts, after 5 quiet samples.
            let dy: Vec<f64> =
                (0..p.sensors.len())
                    .map(|j| {
                        if k < 5 {
                            0.0
                        } else {
                            ((f64::from(k) * (1.3 + j as f64)).sin() * amplitude[j] as f64).round()
                        }
                    })
                    .collect();
            let raw: Vec<i64> = chans.iter().map(|&j| (y0[j] + dy[j]) as i64).collect();
            it.step(&raw);
            let y = DVector::from_vec(dy);
            let predicted = (&lin.c * &s + &lin.d * &y)[0] + lin.command0;
            s = &lin.a * &s + &lin.b * &y;
            worst = worst.max((it.values()[hb] - predicted).abs());
            largest = largest.max(predicted.abs());
        }
        assert!(worst < 1e-9, "{}: largest gap {worst:e} (largest command {largest:e})", m.name);
        assert!(largest > 1e-3, "{}: the wiggle must move the command ({largest:e})", m.name);
    }

    /// The tuned paper model with its PID line's options replaced by `options`.
    fn tuned_with(options: &str) -> Model {
        let path = format!("{}/../examples/paper-rip-tuned.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        let text = text.replace(r#"form = "positional", input = "error", kp = 1, ki = 10, kd = 0.05,"#, options);
        assert!(text.contains(options), "the PID line moved");
        let c = crate::check_source(SourceFile::new(path, text));
        c.model.unwrap_or_else(|| panic!("{options}: {:?}", c.diagnostics))
    }

    #[test]
    fn every_pid_variant_matches_the_interpreter() {
        for options in [
            r#"form = "positional", input = "error", kp = 1, ki = 10, kd = 0.05,"#,
            r#"form = "positional", input = "error", kp = 1, ki = 10, kd = 0.05, derivative_filter = "20 ms","#,
            r#"form = "positional", input = "error", kp = 1, kd = 0.05, derivative_on = "measurement", measurement = "pot","#,
            r#"form = "velocity", input = "error", kp = 1, ki = 10, kd = 0.05,"#,
            r#"form = "velocity", input = "error", kp = 1, ki = 10, kd = 0.05, derivative_on = "measurement", measurement = "pot","#,
        ] {
            agrees_with_interpreter(&tuned_with(options), [3, 0]);
        }
    }

    #[test]
    fn linear_controller_matches_the_interpreter() {
        agrees_with_interpreter(&example("state-feedback.toml"), [1, 2]);
        agrees_with_interpreter(&example("encoder-cascade.toml"), [2, 3]);
    }

    #[test]
    fn paper_pid_is_kp_plus_integrator_on_minus_the_count() {
        let m = paper_model();
        let p = m.plant.clone().unwrap();
        let lin = LinearController::upright(&m, &p);
        assert!(lin.enabled && lin.command0 == 0.0, "{lin:?}");
        // error = 2048 − pot, so per count of pot: −(kp + ki·T + kd/T).
        let (kp, ki, kd, t) = (1.0, 10.0, 8e-10, 0.01);
        assert!((lin.d[(0, 0)] + kp + ki * t + kd / t).abs() < 1e-12, "{}", lin.d);
        // Integrator state: I_k = I_{k−1} − ki·T·pot.
        assert!((lin.b[(0, 0)] + ki * t).abs() < 1e-12);
        assert_eq!(lin.a[(0, 0)], 1.0);
    }
}
