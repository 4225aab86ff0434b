//! "Did you mean …?" suggestions by edit distance.
//!
//! [`closest`] scans a short list (block kinds, keys, units). A model's block ids can number a
//! hundred thousand, and a file can hold as many misspelt references: [`Index`] answers those
//! without comparing every reference with every id.

use std::collections::HashMap;
use std::hash::Hasher;

/// The candidate nearest to `name`, if it is near enough to be a plausible typo.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    let len = name.chars().count();
    candidates
        .into_iter()
        .filter_map(|c| plausible(name, &lower, len, c, &c.to_ascii_lowercase()).map(|d| (d, c)))
        .min_by_key(|&(d, c)| (d, c))
        .map(|(_, c)| c)
}

/// The distance from `name` (`lower` lowercased, `len` characters) to candidate `c` (`c_lower`),
/// if `c` is a plausible correction: not `name` itself, within [`max_distance`], and sharing
/// something with it (`e` → `%` replaces everything, which is no typo).
fn plausible(name: &str, lower: &str, len: usize, c: &str, c_lower: &str) -> Option<usize> {
    let longest = len.max(c.chars().count());
    let d = strsim::damerau_levenshtein(lower, c_lower);
    (d <= max_distance(longest) && (d > 0 || c != name) && d < longest).then_some(d)
}

/// `help:` text for an unknown name: the nearest match, or the full list when short.
pub fn did_you_mean(name: &str, what: &str, candidates: &[&str]) -> Option<String> {
    help_text(closest(name, candidates.iter().copied()), what, candidates)
}

fn help_text(best: Option<&str>, what: &str, candidates: &[&str]) -> Option<String> {
    if let Some(best) = best {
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

/// Most candidate comparisons one [`Index`] spends on corrections two or three edits away,
/// over all its lookups. Corrections one edit away (the usual typo) are found through the
/// index whatever this budget; the slower search for the rest stops when it is spent, so that a
/// file with 100 000 misspelt references is still checked in linear time (the first of them get
/// the full search, later ones only the one-edit suggestions).
pub const SEARCH_BUDGET: usize = 2_000_000;

/// Many candidates (a model's block ids), indexed for many lookups.
///
/// [`Index::closest`] gives what [`closest`] gives over the same candidates, without scanning
/// them all: every candidate one edit from a name shares with it the name itself or one of its
/// one-character deletions (an insertion, deletion, substitution or transposition leaves one such
/// string in common), so those come from a table of deletion hashes. Only when none is found does
/// it compare the name with the candidates of a length within reach, within [`SEARCH_BUDGET`].
pub struct Index<'a> {
    /// The candidates, as given (sorted when there are at most 12).
    items: Vec<&'a str>,
    /// Lowercased, by item.
    lower: Vec<String>,
    /// Character counts, by item.
    lens: Vec<usize>,
    /// `(hash of a lowercased candidate or one of its one-character deletions, item)`, sorted.
    deletions: Vec<(u64, u32)>,
    /// Where each hash's run starts and ends in `deletions`: one probe per lookup, where a binary
    /// search over a million entries would miss the cache twenty times.
    runs: HashMap<u64, (u32, u32), PassThrough>,
    /// Items by character count.
    by_len: Vec<Vec<u32>>,
    /// Comparisons left for the slow search.
    budget: usize,
    /// Answers of the slow search so far, by name: a misspelt id is often referred to many
    /// times. (Answers from the deletion table are cheaper to find again than to remember.)
    memo: HashMap<String, Option<&'a str>>,
    /// Candidates compared for the current name (a buffer kept between lookups).
    seen: Vec<u32>,
}

/// A hasher for keys that are hashes already.
#[derive(Default, Clone, Copy)]
struct PassThrough(u64);

impl Hasher for PassThrough {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = self.0.rotate_left(8) ^ u64::from(b);
        }
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

impl std::hash::BuildHasher for PassThrough {
    type Hasher = PassThrough;

    fn build_hasher(&self) -> PassThrough {
        PassThrough(0)
    }
}

/// FNV-1a over the characters: the deletion table hashes a million short strings, where SipHash
/// would be its slowest part.
fn hash_chars(chars: impl Iterator<Item = char>) -> u64 {
    chars.fold(0xcbf2_9ce4_8422_2325, |h, c| (h ^ u64::from(u32::from(c))).wrapping_mul(0x0000_0100_0000_01b3))
}

/// The hashes of `s` and of each string made by deleting one of its characters.
fn deletion_hashes(s: &str) -> impl Iterator<Item = u64> + '_ {
    let n = s.chars().count();
    std::iter::once(hash_chars(s.chars()))
        .chain((0..n).map(move |skip| hash_chars(s.chars().enumerate().filter(|&(i, _)| i != skip).map(|(_, c)| c))))
}

/// The Damerau–Levenshtein distance of `a` and `b` if it is 0 or 1 (equal, or one insertion,
/// deletion, substitution or transposition of neighbours apart), in linear time.
fn one_edit(a: &str, b: &str) -> Option<usize> {
    if a == b {
        return Some(0);
    }
    if !(a.is_ascii() && b.is_ascii()) {
        let d = strsim::damerau_levenshtein(a, b);
        return (d <= 1).then_some(d);
    }
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    if long.len() - short.len() > 1 {
        return None;
    }
    let head = short.iter().zip(long).take_while(|(x, y)| x == y).count();
    let ok = if short.len() == long.len() {
        // One substitution at `head`, or a transposition of `head` and `head + 1`.
        short[head + 1..] == long[head + 1..]
            || (head + 1 < short.len()
                && short[head] == long[head + 1]
                && short[head + 1] == long[head]
                && short[head + 2..] == long[head + 2..])
    } else {
        // One insertion into the shorter at `head`.
        short[head..] == long[head + 1..]
    };
    ok.then_some(1)
}

/// A lower bound of the Damerau–Levenshtein distance of two ASCII strings: the larger of the
/// character counts each has that the other lacks (a transposition changes neither; every other
/// edit adds or removes one character from each side at most).
fn bag_distance(a: &[u8], b: &[u8]) -> usize {
    let mut count = [0i32; 128];
    for &c in a {
        count[usize::from(c & 0x7f)] += 1;
    }
    for &c in b {
        count[usize::from(c & 0x7f)] -= 1;
    }
    let (more, fewer) = count.iter().fold((0, 0), |(m, f), &k| if k > 0 { (m + k, f) } else { (m, f - k) });
    more.max(fewer) as usize
}

impl<'a> Index<'a> {
    /// Indexes `candidates`.
    pub fn new(candidates: impl IntoIterator<Item = &'a str>) -> Self {
        let mut items: Vec<&'a str> = candidates.into_iter().collect();
        // Sorted only when short enough to be listed in a `help:`; the nearest candidate does not
        // depend on the order (ties go to the smallest name).
        if items.len() <= 12 {
            items.sort_unstable();
            items.dedup();
        }
        let lower: Vec<String> = items.iter().map(|c| c.to_ascii_lowercase()).collect();
        let lens: Vec<usize> = items.iter().map(|c| c.chars().count()).collect();
        let mut deletions = Vec::with_capacity(lens.iter().map(|n| n + 1).sum());
        let mut by_len: Vec<Vec<u32>> = Vec::new();
        for (i, l) in lower.iter().enumerate() {
            deletions.extend(deletion_hashes(l).map(|h| (h, i as u32)));
            if by_len.len() <= lens[i] {
                by_len.resize(lens[i] + 1, Vec::new());
            }
            by_len[lens[i]].push(i as u32);
        }
        deletions.sort_unstable();
        deletions.dedup();
        let mut runs: HashMap<u64, (u32, u32), PassThrough> = HashMap::default();
        let mut at = 0;
        while at < deletions.len() {
            let h = deletions[at].0;
            let end = at + deletions[at..].iter().take_while(|&&(x, _)| x == h).count();
            runs.insert(h, (at as u32, end as u32));
            at = end;
        }
        Index {
            items,
            lower,
            lens,
            deletions,
            runs,
            by_len,
            budget: SEARCH_BUDGET,
            memo: HashMap::new(),
            seen: Vec::new(),
        }
    }

    /// The candidates, sorted.
    pub fn items(&self) -> &[&'a str] {
        &self.items
    }

    /// The candidate nearest to `name`, as [`closest`] finds it.
    pub fn closest(&mut self, name: &str) -> Option<&'a str> {
        self.search(name)
    }

    /// `help:` text for an unknown name, as [`did_you_mean`] writes it.
    pub fn did_you_mean(&mut self, name: &str, what: &str) -> Option<String> {
        let best = self.closest(name);
        help_text(best, what, &self.items)
    }

    fn search(&mut self, name: &str) -> Option<&'a str> {
        let lower = name.to_ascii_lowercase();
        let len = name.chars().count();
        let best = |found: &mut Option<(usize, &'a str)>, d: usize, c: &'a str| {
            if found.is_none_or(|(bd, bc)| (d, c) < (bd, bc)) {
                *found = Some((d, c));
            }
        };
        // Everything one edit away shares a deletion hash with the name.
        let mut near: Option<(usize, &'a str)> = None;
        let mut seen = std::mem::take(&mut self.seen);
        seen.clear();
        for h in deletion_hashes(&lower) {
            let Some(&(from, to)) = self.runs.get(&h) else { continue };
            for &(_, i) in &self.deletions[from as usize..to as usize] {
                if seen.contains(&i) {
                    continue;
                }
                seen.push(i);
                let i = i as usize;
                let (c, c_lower) = (self.items[i], self.lower[i].as_str());
                // Only corrections within one edit are taken from here; the others are found
                // again, with their distance, by the search by length.
                let d = match one_edit(&lower, c_lower) {
                    Some(d) => d,
                    None => continue,
                };
                let longest = len.max(self.lens[i]);
                if (d > 0 || c != name) && d < longest {
                    best(&mut near, d, c);
                }
            }
        }
        self.seen = seen;
        if near.is_some_and(|(d, _)| d <= 1) {
            // Every candidate within one edit was among those compared, so this is the nearest.
            return near.map(|(_, c)| c);
        }
        if let Some(&answer) = self.memo.get(name) {
            return answer;
        }
        let answer = self.slow(name, &lower, len, near);
        self.memo.insert(name.to_string(), answer);
        answer
    }

    /// Two or three edits away, or nothing near: the search by length, within the budget.
    fn slow(&mut self, name: &str, lower: &str, len: usize, near: Option<(usize, &'a str)>) -> Option<&'a str> {
        let best = |found: &mut Option<(usize, &'a str)>, d: usize, c: &'a str| {
            if found.is_none_or(|(bd, bc)| (d, c) < (bd, bc)) {
                *found = Some((d, c));
            }
        };
        // Two or three edits: compare with every candidate of a length within reach, if the
        // budget covers them all (a partial search would depend on the order of the file).
        let hi = (len + 4).min(self.by_len.len());
        let lens = len.saturating_sub(3).min(hi)..hi;
        let count: usize = self.by_len[lens.clone()].iter().map(Vec::len).sum();
        if count > self.budget {
            self.budget = 0;
            return near.map(|(_, c)| c);
        }
        debug_assert!(near.is_none(), "corrections within one edit return before the search");
        self.budget -= count;
        let mut found = near;
        for l in lens {
            for &i in &self.by_len[l] {
                let i = i as usize;
                let (c, c_lower) = (self.items[i], self.lower[i].as_str());
                let limit = max_distance(len.max(self.lens[i]));
                if lower.is_ascii() && c_lower.is_ascii() && bag_distance(lower.as_bytes(), c_lower.as_bytes()) > limit
                {
                    continue;
                }
                if let Some(d) = plausible(name, lower, len, c, c_lower) {
                    best(&mut found, d, c);
                }
            }
        }
        found.map(|(_, c)| c)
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
        // One letter for another is no typo: nothing is left in common.
        assert_eq!(closest("e", ["%", "m", "s"]), None);
    }

    #[test]
    fn one_edit_agrees_with_damerau_levenshtein() {
        let words = [
            "", "a", "ab", "ba", "abc", "acb", "bac", "abd", "abcd", "abdc", "xabc", "ab_c", "µab", "aµb", "pid", "pdi",
        ];
        for a in words {
            for b in words {
                let d = strsim::damerau_levenshtein(a, b);
                assert_eq!(one_edit(a, b), (d <= 1).then_some(d), "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn the_index_agrees_with_the_scan() {
        let ids: Vec<String> = (0..300)
            .map(|i| format!("g{i}"))
            .chain(["pot", "setpoint", "error", "gate", "pid", "motor", "arm_error", "tilt_rate"].map(String::from))
            .collect();
        let refs: Vec<&str> = ids.iter().map(String::as_str).collect();
        let mut index = Index::new(refs.iter().copied());
        for name in [
            "eror", "errro", "EROR", "setpiont", "stpoint", "x12", "g1000", "gg12", "mtr", "motors", "pidd", "g",
            "tilt_rat", "armerror", "pot", "zzzzzz", "µpot", "g 12", "12g",
        ] {
            assert_eq!(index.closest(name), closest(name, refs.iter().copied()), "{name}");
        }
    }

    #[test]
    fn the_index_stays_linear_on_many_misses() {
        let ids: Vec<String> = (0..20_000).map(|i| format!("g{i}")).collect();
        let mut index = Index::new(ids.iter().map(String::as_str));
        let started = std::time::Instant::now();
        for i in 0..20_000 {
            // One edit away: found through the deletion table.
            assert!(index.closest(&format!("x{i}")).is_some());
            // Nothing near: only the budget is spent.
            let _ = index.closest(&format!("zzzzzzz{i}"));
        }
        assert!(started.elapsed().as_secs_f64() < 20.0, "{:?}", started.elapsed());
    }
}
