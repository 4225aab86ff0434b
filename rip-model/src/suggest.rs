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
