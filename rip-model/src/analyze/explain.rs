//! One paragraph for a person whose model's behaviour failed: the likely causes, from what the
//! linear analysis already found (its warning codes), in order of how much they matter. It names
//! causes; the warnings themselves (in `rip analyze` and the report) hold the figures.

use super::Analysis;

/// Causes worth naming, in the order they are told, each with the sentence that tells it.
const CAUSES: [(&str, &str); 7] = [
    (
        "reversed-feedback-sign",
        "the feedback sign is reversed: the loop pushes the rod further the way it leans, so fix the sign before touching any gain",
    ),
    (
        "closed-loop-unstable",
        "the linearised closed loop is unstable, so even without friction, quantisation or noise the controller cannot hold the rod",
    ),
    (
        "saturates-at-one-count",
        "one ADC count of error already drives the output to its limit, so the controller acts as a relay on the sensor's last bit",
    ),
    ("derivative-negligible", "the derivative gain is effectively zero, so nothing damps the rod's swing"),
    ("arm-uncontrolled", "nothing measures the arm, so its angle drifts and it spins up as the controller works"),
    ("relay-near-zero", "the driver's dead-zone compensation turns small commands into full start-up steps"),
    ("friction-left-out", "the motor's breakaway friction swallows small corrections"),
];

/// Why the behaviour likely failed, from `analysis`: `None` when the analysis found none of the
/// causes it knows (the report then says only what failed).
pub fn why_behaviour_fails(analysis: &Analysis) -> Option<String> {
    let found: Vec<&str> = CAUSES
        .iter()
        .filter(|(code, _)| analysis.warnings.iter().any(|w| w.code == *code))
        .map(|(_, text)| *text)
        .collect();
    let (first, rest) = found.split_first()?;
    let mut s = format!("The linear analysis (rip analyze) points at the cause: {first}");
    match rest {
        [] => s.push('.'),
        [only] => s.push_str(&format!("; also, {only}.")),
        _ => {
            s.push_str("; also, ");
            s.push_str(&rest[..rest.len() - 1].join("; "));
            s.push_str(&format!("; and {}.", rest[rest.len() - 1]));
        }
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::SourceFile;

    fn analysis(name: &str) -> Analysis {
        let path = format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"));
        let c = crate::check_source(SourceFile::new(path.clone(), std::fs::read_to_string(&path).unwrap()));
        super::super::analyze(&c.model.expect("valid")).expect("analysable")
    }

    #[test]
    fn the_paper_model_is_explained_and_the_tuned_one_is_not() {
        let why = why_behaviour_fails(&analysis("paper-rip.toml")).expect("the paper model has causes");
        for cause in [
            "unstable",
            "relay on the sensor's last bit",
            "derivative gain is effectively zero",
            "nothing measures the arm",
        ] {
            assert!(why.contains(cause), "{cause}: {why}");
        }
        let tuned = why_behaviour_fails(&analysis("paper-rip-tuned.toml"));
        assert!(tuned.as_deref().is_none_or(|t| !t.contains("unstable")), "{tuned:?}");
    }
}
