//! `rip monitor`: the host end of the rip link ([`rip_model::link`] has the frames).
//!
//! - [`Layout`]: what a model's firmware sends and takes, from its lowered [`Program`]: the
//!   telemetry signals, the live parameters with their units and bounds, the model id.
//! - [`Session`]: numbers requests, decodes what comes back into timed [`Event`]s (a malformed
//!   frame is an event too, never a panic), and writes them as CSV and an SVG plot.
//! - [`PilMonitor`]: the PIL firmware with its link, as the plant's [`Controller`]: between
//!   steps it hands the firmware the bytes of the [`Action`]s due and reads what it sent. [`run`]
//!   runs a scenario with it, which is how `rip monitor --pil` and the tests drive a live
//!   gain change on the emulators.

use crate::pil::{self, Chip, Link, PilController, PilError};
use crate::program::Program;
use rip_model::ir::{Model, Scenario};
use rip_model::link::{Decoder, Frame, LinkError, NakReason, Status, flags};
use rip_model::plant::bridge::Actuation;
use rip_model::sim::svg::{self, Chart, Marker, Series, Style};
use rip_model::sim::{self, Controller, Probe, Trace};
use std::fmt::Write as _;
use std::path::Path;

/// A telemetry signal.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSignal {
    /// The block id.
    pub name: String,
    /// Its unit.
    pub unit: String,
}

/// A live parameter, as the monitor names it: `pid.kp` for a gain, `setpoint` for a constant.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveParam {
    /// `block.param`, or the block id of a constant.
    pub name: String,
    /// Its unit, as the model file writes it.
    pub unit: String,
    /// Compile-time default.
    pub default: f32,
    /// Smallest value the firmware takes.
    pub min: f32,
    /// Largest value the firmware takes.
    pub max: f32,
}

/// What a model's firmware sends and takes over the link.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The model's name.
    pub model: String,
    /// The hello's model id ([`crate::target::link::model_id`]).
    pub model_id: u32,
    /// Control period, s.
    pub period: f64,
    /// Steps between telemetry frames.
    pub decimation: u16,
    /// Serial baud rate.
    pub baud: u32,
    /// The telemetry signals, in frame order.
    pub signals: Vec<LinkSignal>,
    /// The live parameters, in parameter-block order (their index on the wire).
    pub params: Vec<LiveParam>,
}

impl Layout {
    /// The layout of `prog`, generated from a model file whose SHA-256 is `sha256`; an error if
    /// the program has no link (no `telemetry` rate, or a target without one).
    pub fn of(prog: &Program, sha256: &str) -> Result<Layout, String> {
        let link = prog.link.as_ref().ok_or_else(|| {
            format!("`{}` has no rip link: give `[target] telemetry` a rate (e.g. \"50 Hz\")", prog.name)
        })?;
        Ok(Layout {
            model: prog.name.clone(),
            model_id: crate::target::link::model_id(sha256),
            period: prog.period,
            decimation: link.decimation,
            baud: link.baud,
            signals: link.signals.iter().map(|s| LinkSignal { name: s.name.clone(), unit: s.unit.clone() }).collect(),
            params: prog
                .tunables
                .iter()
                .map(|t| LiveParam {
                    name: match t.param {
                        Some(p) => format!("{}.{p}", t.origin.id),
                        None => t.origin.id.clone(),
                    },
                    unit: t.unit.clone(),
                    default: t.default,
                    min: t.min,
                    max: t.max,
                })
                .collect(),
        })
    }

    /// Checks a write the user asked for (`pid.kp`, `1.2` or `1.2 %/count`) against the
    /// parameter's unit and bounds: the index and value to send, or why not.
    pub fn check_write(&self, name: &str, value: &str) -> Result<(u8, f32), String> {
        let names = || self.params.iter().map(|p| format!("`{}`", p.name)).collect::<Vec<_>>().join(", ");
        let i = self.params.iter().position(|p| p.name == name).ok_or_else(|| {
            if self.params.is_empty() {
                format!("`{}` has no live parameters (`tunable` in the model)", self.model)
            } else {
                format!("no live parameter `{name}`; there are {}", names())
            }
        })?;
        let p = &self.params[i];
        let value = value.trim();
        let (number, unit) = match value.find(|c: char| c.is_whitespace()) {
            Some(at) => (&value[..at], value[at..].trim()),
            None => (value, ""),
        };
        if !unit.is_empty() && unit != p.unit {
            return Err(format!("`{}` is in {}, not {unit}", p.name, p.unit));
        }
        let v: f32 = number.parse().map_err(|_| format!("`{number}` is not a number"))?;
        if !v.is_finite() {
            return Err(format!("`{number}` is not a finite number"));
        }
        if v < p.min || v > p.max {
            return Err(format!("{} {} is outside `{}`'s bounds [{}, {}]", v, p.unit, p.name, p.min, p.max));
        }
        Ok((i as u8, v))
    }
}

/// Something the link brought, or a frame it could not decode.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The firmware's hello; `matches` if its model id, period, decimation and counts are this
    /// model's.
    Hello {
        /// Whether it is the firmware of this model.
        matches: bool,
        /// What it said.
        frame: Frame,
    },
    /// A telemetry sample.
    Telemetry {
        /// Steps since the firmware started.
        step: u32,
        /// [`flags`] bits.
        flags: u8,
        /// The signals.
        values: Vec<f32>,
    },
    /// The answer to request `seq`.
    Ack {
        /// The request's number.
        seq: u8,
        /// Parameter index.
        param: u8,
        /// Taken or why not.
        status: Status,
        /// The value now in use.
        value: f32,
    },
    /// The firmware refused request `seq`.
    Nak {
        /// The request's number (0 when the firmware could not read it).
        seq: u8,
        /// Why.
        reason: NakReason,
    },
    /// Bytes that are not a frame from the firmware.
    Malformed(LinkError),
}

/// An event and when it arrived: emulated time under PIL, wall time on a serial port, s.
#[derive(Debug, Clone, PartialEq)]
pub struct Timed {
    /// Seconds since the session started.
    pub t: f64,
    /// What.
    pub event: Event,
}

/// One side of a link session: requests out, events in.
#[derive(Debug)]
pub struct Session {
    /// The model's layout.
    pub layout: Layout,
    decoder: Decoder,
    seq: u8,
    /// Everything received, in order.
    pub events: Vec<Timed>,
    /// Every request sent: when, its number, the frame.
    pub sent: Vec<(f64, u8, Frame)>,
}

impl Session {
    /// A session with the firmware of `layout`.
    pub fn new(layout: Layout) -> Self {
        Session { layout, decoder: Decoder::new(), seq: 0, events: Vec::new(), sent: Vec::new() }
    }

    /// The wire bytes of request `frame`, numbered, recorded as sent at `t`.
    pub fn request(&mut self, frame: Frame, t: f64) -> Vec<u8> {
        self.seq = self.seq.wrapping_add(1);
        let wire = rip_model::link::encode(self.seq, &frame);
        self.sent.push((t, self.seq, frame));
        wire
    }

    /// Decodes `bytes` received at `t`; returns how many events they completed.
    pub fn receive(&mut self, bytes: &[u8], t: f64) -> usize {
        let before = self.events.len();
        for r in self.decoder.feed(bytes) {
            let event = match r {
                Err(e) => Event::Malformed(e),
                Ok(p) => match p.frame {
                    Frame::Hello { model, decimation, period_us, params, signals } => {
                        let l = &self.layout;
                        let matches = model == l.model_id
                            && decimation == l.decimation
                            && f64::from(period_us) == (l.period * 1e6).round()
                            && usize::from(params) == l.params.len()
                            && usize::from(signals) == l.signals.len();
                        Event::Hello { matches, frame: Frame::Hello { model, decimation, period_us, params, signals } }
                    }
                    Frame::Telemetry { step, flags, values } if values.len() == self.layout.signals.len() => {
                        Event::Telemetry { step, flags, values }
                    }
                    Frame::Telemetry { .. } => Event::Malformed(LinkError::Payload(rip_model::link::kind::TELEMETRY)),
                    Frame::Ack { param, status, value } => Event::Ack { seq: p.seq, param, status, value },
                    Frame::Nak { reason } => Event::Nak { seq: p.seq, reason },
                    // Requests come from the host, not to it.
                    Frame::Write { .. } => Event::Malformed(LinkError::Kind(rip_model::link::kind::WRITE)),
                    Frame::Read { .. } => Event::Malformed(LinkError::Kind(rip_model::link::kind::READ)),
                    Frame::Identify => Event::Malformed(LinkError::Kind(rip_model::link::kind::IDENTIFY)),
                },
            };
            self.events.push(Timed { t, event });
        }
        self.events.len() - before
    }

    /// The telemetry samples: the firmware's time (step · period), flags and values.
    pub fn samples(&self) -> Vec<(f64, u8, &[f32])> {
        self.events
            .iter()
            .filter_map(|e| match &e.event {
                Event::Telemetry { step, flags, values } => {
                    Some((f64::from(*step) * self.layout.period, *flags, values.as_slice()))
                }
                _ => None,
            })
            .collect()
    }

    /// The telemetry as CSV: `time_s,step,gate_open,forward,reverse`, then one column per signal.
    pub fn csv(&self) -> String {
        let mut s = String::from("time_s,step,gate_open,forward,reverse");
        for sig in &self.layout.signals {
            let _ = write!(s, ",{} [{}]", sig.name, sig.unit);
        }
        s.push('\n');
        for e in &self.events {
            if let Event::Telemetry { step, flags: f, values } = &e.event {
                let bit = |b: u8| u8::from(f & b != 0);
                let _ = write!(
                    s,
                    "{},{step},{},{},{}",
                    f64::from(*step) * self.layout.period,
                    bit(flags::GATE_OPEN),
                    bit(flags::FORWARD),
                    bit(flags::REVERSE)
                );
                for v in values {
                    let _ = write!(s, ",{v}");
                }
                s.push('\n');
            }
        }
        s
    }

    /// One panel per signal over the firmware's time, with a marker at each accepted write.
    pub fn svg(&self) -> Result<String, String> {
        let samples = self.samples();
        let end = samples.last().map_or(self.layout.period, |s| s.0).max(self.layout.period);
        let markers: Vec<Marker> = self
            .events
            .iter()
            .filter_map(|e| match &e.event {
                Event::Ack { param, status: Status::Accepted, value, seq } if self.wrote(*seq) => {
                    let p = self.layout.params.get(usize::from(*param))?;
                    Some(Marker { x: e.t, label: format!("{} = {value}", p.name), color: svg::REQUIREMENT })
                }
                _ => None,
            })
            .collect();
        let charts: Vec<Chart> = self
            .layout
            .signals
            .iter()
            .enumerate()
            .map(|(i, sig)| Chart {
                title: Some(format!("{}: telemetry of `{}`", sig.name, self.layout.model)),
                x_label: "time (s)".into(),
                y_label: format!("{} ({})", sig.name, sig.unit),
                x: (0.0, end),
                y_include: vec![],
                y_limit: None,
                series: vec![Series {
                    label: sig.name.clone(),
                    style: Style::solid((31, 119, 180), 1),
                    points: samples.iter().map(|s| (s.0, f64::from(s.2[i]))).collect(),
                }],
                bands: vec![],
                levels: vec![],
                markers: markers.clone(),
                legend: false,
            })
            .collect();
        svg::stack(&charts, 900, 260)
    }

    /// Whether request `seq` was a write (not a read or an identify).
    pub fn wrote(&self, seq: u8) -> bool {
        self.sent.iter().any(|(_, s, f)| *s == seq && matches!(f, Frame::Write { .. }))
    }
}

/// Something to send to the firmware at a time of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// A frame, numbered by the session.
    Send(Frame),
    /// Raw wire bytes, as they are (for malformed frames).
    Raw(Vec<u8>),
}

/// The PIL firmware and its link as the plant's [`Controller`]. After each step it sends the
/// actions due and, every `decimation` steps and whenever it sent something, reads what the
/// firmware queued.
#[derive(Debug)]
pub struct PilMonitor<'p> {
    inner: PilController<'p>,
    /// The link session.
    pub session: Session,
    /// (time, action), in time order; taken as they fall due.
    actions: Vec<(f64, Action)>,
    steps: u64,
}

impl<'p> PilMonitor<'p> {
    /// The monitor of `inner`'s firmware, with `actions` to take at their times (s).
    pub fn new(inner: PilController<'p>, session: Session, mut actions: Vec<(f64, Action)>) -> Self {
        actions.sort_by(|a, b| a.0.total_cmp(&b.0));
        PilMonitor { inner, session, actions, steps: 0 }
    }

    /// The first link failure, if any.
    pub fn error(&mut self) -> Option<PilError> {
        self.inner.error.take()
    }

    fn exchange(&mut self, t: f64) {
        if self.inner.error.is_some() {
            return;
        }
        let due = self.actions.iter().take_while(|a| a.0 <= t + 1e-12).count();
        let mut bytes = Vec::new();
        for (_, a) in self.actions.drain(..due) {
            match a {
                Action::Send(f) => bytes.extend(self.session.request(f, t)),
                Action::Raw(b) => bytes.extend(b),
            }
        }
        if bytes.is_empty() && self.steps % u64::from(self.session.layout.decimation) != 0 {
            return;
        }
        match self.inner.link().link_bytes(&bytes) {
            Ok(got) => {
                self.session.receive(&got, t);
            }
            Err(e) => self.inner.error = Some(e),
        }
    }
}

impl Controller for PilMonitor<'_> {
    fn reset(&mut self) {
        self.inner.reset();
        self.steps = 0;
        // The hello, queued at power-up.
        self.exchange(0.0);
    }

    fn step(&mut self, counts: &[i32]) -> Actuation {
        let act = self.inner.step(counts);
        self.steps += 1;
        let t = self.steps as f64 * self.session.layout.period;
        self.exchange(t);
        act
    }

    fn probe(&self) -> Probe {
        Probe::default()
    }
}

/// A monitored PIL run.
#[derive(Debug)]
pub struct MonitorRun {
    /// The chip.
    pub chip: Chip,
    /// The link session: every event and request.
    pub session: Session,
    /// The closed-loop trace of the plant.
    pub trace: Trace,
}

/// Builds the PIL firmware of `model` for `chip` in `dir` and runs `scenario` against the plant,
/// taking `actions` at their times.
pub fn run(
    model: &Model,
    model_bytes: &[u8],
    chip: Chip,
    scenario: &Scenario,
    dir: &Path,
    actions: Vec<(f64, Action)>,
) -> Result<MonitorRun, PilError> {
    let plant = model
        .plant
        .as_ref()
        .ok_or_else(|| PilError::Link(format!("model `{}` has no [plant] to run against", model.name)))?;
    let fw = pil::build(model, model_bytes, chip, dir)?;
    let layout = Layout::of(&fw.program, &crate::sha256_hex(model_bytes)).map_err(PilError::Link)?;
    let link = Link::start(&fw)?;
    let inner = PilController::new(model, &fw.program, link)?;
    let mut mon = PilMonitor::new(inner, Session::new(layout), actions);
    let trace = sim::simulate(plant, scenario, model.period, &mut mon).map_err(PilError::Sim)?;
    if let Some(e) = mon.error() {
        return Err(e);
    }
    Ok(MonitorRun { chip, session: mon.session, trace })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        Layout {
            model: "m".into(),
            model_id: 7,
            period: 0.01,
            decimation: 2,
            baud: 250_000,
            signals: vec![LinkSignal { name: "pot".into(), unit: "counts".into() }],
            params: vec![LiveParam {
                name: "pid.kp".into(),
                unit: "%/count".into(),
                default: 4.0,
                min: 0.0,
                max: 20.0,
            }],
        }
    }

    #[test]
    fn writes_are_checked_against_the_unit_and_the_bounds() {
        let l = layout();
        assert_eq!(l.check_write("pid.kp", "2.5"), Ok((0, 2.5)));
        assert_eq!(l.check_write("pid.kp", "2.5 %/count"), Ok((0, 2.5)));
        assert!(l.check_write("pid.kp", "2.5 V").unwrap_err().contains("is in %/count"));
        assert!(l.check_write("pid.kp", "21").unwrap_err().contains("outside"));
        assert!(l.check_write("pid.kp", "-0.1").unwrap_err().contains("outside"));
        assert!(l.check_write("pid.kp", "NaN").is_err());
        assert!(l.check_write("pid.kp", "x").unwrap_err().contains("not a number"));
        assert!(l.check_write("pid.ki", "1").unwrap_err().contains("`pid.kp`"));
    }

    #[test]
    fn the_session_keeps_bad_frames_as_events() {
        let mut s = Session::new(layout());
        let mut bytes = rip_model::link::encode(1, &Frame::Telemetry { step: 2, flags: 1, values: vec![512.0] });
        let mut bad = rip_model::link::encode(2, &Frame::Telemetry { step: 4, flags: 1, values: vec![512.0] });
        bad[3] ^= 0x40;
        bytes.extend(bad);
        // Two values where the layout has one signal.
        bytes.extend(rip_model::link::encode(3, &Frame::Telemetry { step: 6, flags: 1, values: vec![1.0, 2.0] }));
        assert_eq!(s.receive(&bytes, 0.5), 3);
        assert!(matches!(s.events[0].event, Event::Telemetry { step: 2, .. }));
        assert!(matches!(s.events[1].event, Event::Malformed(_)));
        assert!(matches!(s.events[2].event, Event::Malformed(LinkError::Payload(_))));
        assert_eq!(s.csv(), "time_s,step,gate_open,forward,reverse,pot [counts]\n0.02,2,1,0,0,512\n");
    }
}
