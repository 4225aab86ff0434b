//! What a power-up calibration buys: each of the model's own scenarios run by the generated C
//! core with its calibration and again with the calibration taken out
//! ([`Model::without_calibration`]: the compile-time default), for the report. Informative: the
//! fixed-setpoint runs do not enter the verdicts.

use super::verify::ClosedLoop;
use super::{Kind, SilError, Unit};
use rip_model::Verdict;
use rip_model::ir::Model;
use serde::Serialize;

/// One scenario, calibrated and fixed.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationRow {
    /// The scenario.
    pub scenario: String,
    /// The code that ran both (`SIL-C`).
    pub code: String,
    /// Its behaviour with the power-up calibration (the verify run's own verdict).
    pub calibrated: Verdict,
    /// Its behaviour with every calibrated value fixed at its default.
    pub fixed: Verdict,
}

/// The rows, one per scenario of `model`, or none when nothing is calibrated or the C core did
/// not run (`closed_loop` holds verify's closed-loop results).
///
/// # Errors
/// The fixed-default C core does not generate, build or load.
pub fn compare(model: &Model, closed_loop: &[ClosedLoop]) -> Result<Vec<CalibrationRow>, SilError> {
    let code = Kind::C.label();
    let calibrated = model.tunables().iter().any(|(_, _, t)| t.calibration.is_some());
    if !calibrated || !closed_loop.iter().any(|c| c.code == code) {
        return Ok(Vec::new());
    }
    let fixed_model = model.without_calibration();
    let mut ctl = Unit::generate(&fixed_model, b"", Kind::C)?.load(&fixed_model)?;
    let mut rows = Vec::new();
    for sc in &model.scenarios {
        let Some(own) = closed_loop.iter().find(|c| c.code == code && c.model_scenario && c.scenario == sc.name) else {
            continue;
        };
        let run = rip_model::sim::report::run(&fixed_model, sc, &mut ctl, false)
            .map_err(|e| SilError::Load(e.to_string()))?;
        rows.push(CalibrationRow {
            scenario: sc.name.clone(),
            code: code.to_string(),
            calibrated: own.behaviour.clone(),
            fixed: run.behaviour(),
        });
    }
    Ok(rows)
}
