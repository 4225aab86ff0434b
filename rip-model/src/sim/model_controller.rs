//! The reference interpreter as a [`Controller`]: the model's own controller in the loop (MIL).

use crate::interp::Interpreter;
use crate::ir::{BlockId, BlockKind, Model};
use crate::plant::bridge::Actuation;
use crate::sim::{Controller, Probe};

/// [`Interpreter`] behind the plant's [`Controller`] interface: it reorders the sensor counts
/// (plant sensor order) into the interpreter's channel order, maps the first `hbridge` block's
/// output to the bridge inputs (pin a → IN1, pin b → IN2, duty → enable), and probes the
/// bridge's command and enable signals, and the blocks with `log = true`, for the trace.
#[derive(Debug, Clone)]
pub struct ModelController {
    interp: Interpreter,
    /// For each interpreter channel, the index of the plant sensor wired to it.
    order: Vec<usize>,
    raw: Vec<i64>,
    command: Option<BlockId>,
    gate: Option<BlockId>,
    logged: Vec<BlockId>,
}

impl ModelController {
    /// The controller of `model`, wired to its plant's sensors.
    ///
    /// # Errors
    /// A message if the model has no plant, or a controller input has no sensor wired to it
    /// (elaboration refuses such models, so this only guards hand-built ones).
    pub fn new(model: &Model) -> Result<Self, String> {
        let plant = model.plant.as_ref().ok_or_else(|| format!("model `{}` has no [plant]", model.name))?;
        let interp = Interpreter::new(model);
        let order = interp
            .channels()
            .iter()
            .map(|c| {
                plant.sensors.iter().position(|s| s.channel == *c).ok_or_else(|| format!("no sensor is wired to `{c}`"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (command, gate) = model
            .blocks
            .iter()
            .find_map(|b| match &b.kind {
                BlockKind::HBridge { input, enable, .. } => Some((Some(*input), *enable)),
                _ => None,
            })
            .unwrap_or((None, None));
        Ok(Self { raw: vec![0; order.len()], interp, order, command, gate, logged: model.logged() })
    }
}

impl Controller for ModelController {
    fn reset(&mut self) {
        self.interp.reset();
    }

    fn step(&mut self, counts: &[i32]) -> Actuation {
        for (r, &i) in self.raw.iter_mut().zip(&self.order) {
            *r = i64::from(counts[i]);
        }
        match self.interp.step(&self.raw).first() {
            Some(b) => Actuation { in1: b.a, in2: b.b, duty: b.duty },
            None => Actuation::OFF,
        }
    }

    fn probe(&self) -> Probe {
        let v = self.interp.values();
        Probe {
            command: self.command.map(|i| v[i]),
            gate: Some(self.gate.is_none_or(|g| v[g] != 0.0)),
            logged: self.logged.iter().map(|&i| v[i]).collect(),
        }
    }
}
