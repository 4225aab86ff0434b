//! "Did you mean …?" suggestions by edit distance.

/// The candidate nearest to `name`, if it is near enough to be a plausible typo.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    candidates
        .into_iter()
        .map(|c| (strsim::damerau_levenshtein(&lower, &c.to_ascii_lowercase()), c))
        .filter(|&(d, c)| d > 0 || c != name)
        .filter(|&(d, c)| d <= max_distance(name.chars().count().max(c.chars().count())))
        .min_by_key(|&(d, c)| (d, c))
        .map(|(_, c)| c)
}

/// `help:` text for an unknown name: the nearest match, or the full list when short.
pub fn did_you_mean(name: &str, what: &str, candidates: &[&str]) -> Option<String> {
    if let Some(best) = closest(name, candidates.iter().copied()) {
        return Some(format!("did you mean `{best}`?"));
    }
    match candidates.len() {
        0 => None,
        1..=12 => Some(format!(
            "expected one of the {what}s: {}",
            candidates.iter().map(|c| format!("`{c}`")).collect::<Vec<_>>().join(", ")
        )),
        _ => None,
    }
}

/// Words people bring from Simulink, pysimCoder or plain English, mapped to rip's names: block
/// kinds and section names. Edit distance cannot find these (`filter` is far from `lowpass`).
const SYNONYMS: &[(&str, &str)] = &[
    ("filter", "lowpass"),
    ("low_pass", "lowpass"),
    ("lpf", "lowpass"),
    ("delay", "unit_delay"),
    ("z1", "unit_delay"),
    ("memory", "unit_delay"),
    ("limit", "saturation"),
    ("limiter", "saturation"),
    ("saturate", "saturation"),
    ("clamp", "saturation"),
    ("dead_zone", "deadzone"),
    ("deadband", "deadzone"),
    ("add", "sum"),
    ("subtract", "sum"),
    ("difference", "sum"),
    ("scale", "gain"),
    ("multiply", "gain"),
    ("const", "constant"),
    ("setpoint", "constant"),
    ("analog", "adc"),
    ("analog_input", "adc"),
    ("potentiometer", "adc"),
    ("qep", "encoder"),
    ("motor", "hbridge"),
    ("bridge", "hbridge"),
    ("h_bridge", "hbridge"),
    ("pwm", "hbridge"),
    ("driver", "hbridge"),
    ("pid_controller", "pid"),
    ("discrete_pid", "pid"),
    ("lqr", "state_feedback"),
    ("gate", "tolerance_gate"),
    ("tolerance", "tolerance_gate"),
    ("controller", "blocks"),
    ("diagram", "blocks"),
    ("block", "blocks"),
    ("plants", "plant"),
    ("scenarios", "scenario"),
    ("targets", "target"),
];

/// rip's name for a word from another tool (`filter` → `lowpass`), if there is one.
pub fn synonym(word: &str) -> Option<&'static str> {
    let w = word.to_ascii_lowercase().replace([' ', '-'], "_");
    SYNONYMS.iter().find(|(from, _)| *from == w).map(|(_, to)| *to)
}

fn max_distance(len: usize) -> usize {
    match len {
        0..=2 => 1,
        3..=5 => 2,
        _ => 3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_transpositions_and_typos() {
        let kinds = ["pid", "sum", "gain", "saturation", "hbridge"];
        assert_eq!(closest("pdi", kinds), Some("pid"));
        assert_eq!(closest("saturaton", kinds), Some("saturation"));
        assert_eq!(closest("HBridge", kinds), Some("hbridge"));
        assert_eq!(closest("xyzzy", kinds), None);
    }
}
