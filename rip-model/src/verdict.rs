//! The one meaning of "pass".
//!
//! rip reports three verdicts, kept apart everywhere (terminal, `--json`, report, exit code):
//!
//! - **behaviour**: the model's requirements, per scenario, in MIL, SIL and PIL;
//! - **equivalence**: MIL = SIL = PIL within the derived tolerances;
//! - **safety**: the safety properties under the injected faults.
//!
//! Each is a [`Verdict`]: `pass` (something was checked and held), `fail` (something checked did
//! not hold) or `not checked` (nothing was checked, with the reason). A combination of verdicts
//! ([`Verdict::combine`]) fails when any part fails, passes when every part that was checked
//! passed and at least one was, and keeps the list of the parts that were not checked, so that a
//! pass never hides what it did not cover. `not checked` is never counted as a pass: the exit
//! code ([`Verdicts::failed`]) is 1 when any checked verdict fails, and a banner is green only
//! when all three verdicts pass ([`Verdicts::all_pass`]).
//!
//! JSON (stable): `{"status": "pass" | "fail" | "not_checked", "reason": string | null,
//! "failed": [string], "not_checked": [string]}`; `reason` says why it failed or why it was not
//! checked, `failed` lists every failed part of a combined verdict and `not_checked` the parts of
//! a combined verdict that were not checked.

use serde::Serialize;
use std::fmt;

/// The three outcomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Something was checked and held.
    Pass,
    /// Something checked did not hold.
    Fail,
    /// Nothing was checked; the verdict's reason says why.
    NotChecked,
}

impl Status {
    /// `pass`, `FAIL`, `not checked`: the word a terminal or a report shows.
    pub fn word(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "FAIL",
            Status::NotChecked => "not checked",
        }
    }
}

/// One verdict, with its reason and the parts that were not checked.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Verdict {
    /// The outcome.
    pub status: Status,
    /// Why it failed, or why it was not checked; `None` for a plain pass.
    pub reason: Option<String>,
    /// For a combined verdict: the parts that failed, each `name: reason`.
    pub failed: Vec<String>,
    /// For a combined verdict: the parts that were not checked, each `name: reason`.
    pub not_checked: Vec<String>,
}

impl Verdict {
    /// A pass.
    pub fn pass() -> Self {
        Verdict { status: Status::Pass, reason: None, failed: Vec::new(), not_checked: Vec::new() }
    }

    /// A failure, saying what failed.
    pub fn fail(reason: impl Into<String>) -> Self {
        Verdict { status: Status::Fail, reason: Some(reason.into()), failed: Vec::new(), not_checked: Vec::new() }
    }

    /// Nothing checked, saying why.
    pub fn not_checked(reason: impl Into<String>) -> Self {
        Verdict { status: Status::NotChecked, reason: Some(reason.into()), failed: Vec::new(), not_checked: Vec::new() }
    }

    /// Pass when `ok`, else a failure with `reason`.
    pub fn check(ok: bool, reason: impl FnOnce() -> String) -> Self {
        if ok { Verdict::pass() } else { Verdict::fail(reason()) }
    }

    /// Whether it passed.
    pub fn is_pass(&self) -> bool {
        self.status == Status::Pass
    }

    /// Whether it failed.
    pub fn is_fail(&self) -> bool {
        self.status == Status::Fail
    }

    /// Combines named parts: fail when any part fails (the reason names the first failed part and
    /// how many more; [`Verdict::failed`] lists them all), pass
    /// when every checked part passed and at least one was checked, not checked when none was
    /// (the reason is the parts' distinct reasons, or `none` when there are no parts). The parts
    /// not checked are listed in [`Verdict::not_checked`] as `name: reason`.
    pub fn combine(parts: impl IntoIterator<Item = (String, Verdict)>, none: &str) -> Self {
        let (mut failed, mut passed, mut skipped, mut reasons) = (Vec::new(), 0usize, Vec::new(), Vec::<String>::new());
        for (name, v) in parts {
            match v.status {
                Status::Fail if v.failed.is_empty() => failed.push(match v.reason {
                    Some(r) => format!("{name}: {r}"),
                    None => name,
                }),
                Status::Fail => {
                    failed.extend(v.failed.iter().map(|f| format!("{name}: {f}")));
                    skipped.extend(v.not_checked.iter().map(|n| format!("{name}: {n}")));
                }
                Status::Pass => {
                    passed += 1;
                    skipped.extend(v.not_checked.iter().map(|n| format!("{name}: {n}")));
                }
                Status::NotChecked => {
                    let why = v.reason.unwrap_or_else(|| "not checked".into());
                    skipped.push(format!("{name}: {why}"));
                    if !reasons.contains(&why) {
                        reasons.push(why);
                    }
                }
            }
        }
        let mut v = if !failed.is_empty() {
            let more = match failed.len() {
                1 => String::new(),
                n => format!(" (and {} more)", n - 1),
            };
            let reason = format!("{}{more}", failed[0]);
            Verdict { failed, ..Verdict::fail(reason) }
        } else if passed > 0 {
            Verdict::pass()
        } else if reasons.is_empty() {
            Verdict::not_checked(none)
        } else {
            Verdict::not_checked(reasons.join("; "))
        };
        v.not_checked = skipped;
        v
    }

    /// The JSON object (see the module documentation).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a verdict serialises")
    }
}

impl fmt::Display for Verdict {
    /// `pass`, `FAIL: reason`, `not checked: reason`; a combined pass adds `(not checked: …)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.status.word())?;
        if let Some(r) = &self.reason {
            write!(f, ": {r}")?;
        }
        if !self.not_checked.is_empty() && self.status != Status::NotChecked {
            write!(f, " (not checked: {})", self.not_checked.join("; "))?;
        }
        Ok(())
    }
}

/// How many failed or not-checked parts [`Verdicts::terminal`] lists under each verdict.
pub const TERMINAL_PARTS: usize = 6;

/// The three verdicts of a model.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Verdicts {
    /// The requirements, per scenario, in MIL, SIL and PIL.
    pub behaviour: Verdict,
    /// MIL = SIL = PIL within the derived tolerances.
    pub equivalence: Verdict,
    /// The safety properties under the injected faults.
    pub safety: Verdict,
}

impl Verdicts {
    /// All three not checked, for the same reason (a model without a plant, say).
    pub fn none_checked(reason: &str) -> Self {
        Verdicts {
            behaviour: Verdict::not_checked(reason),
            equivalence: Verdict::not_checked(reason),
            safety: Verdict::not_checked(reason),
        }
    }

    /// `(name, verdict)` in report order.
    pub fn named(&self) -> [(&'static str, &Verdict); 3] {
        [("behaviour", &self.behaviour), ("equivalence", &self.equivalence), ("safety", &self.safety)]
    }

    /// Some checked verdict failed: the exit code is 1.
    pub fn failed(&self) -> bool {
        self.named().iter().any(|(_, v)| v.is_fail())
    }

    /// All three passed: the only case a banner is green.
    pub fn all_pass(&self) -> bool {
        self.named().iter().all(|(_, v)| v.is_pass())
    }

    /// For a terminal: a headline, then one line per verdict with the failed and not-checked
    /// parts under it (at most [`TERMINAL_PARTS`] each). `color` adds ANSI colours: green only
    /// for pass, red for FAIL, yellow for not checked.
    pub fn terminal(&self, color: bool) -> String {
        use std::fmt::Write;
        let paint = |st: Status, text: &str| -> String {
            if !color {
                return text.to_string();
            }
            let code = match st {
                Status::Pass => "32",
                Status::Fail => "1;31",
                Status::NotChecked => "33",
            };
            format!("\x1b[{code}m{text}\x1b[0m")
        };
        let headline = if self.all_pass() {
            paint(Status::Pass, "PASS: behaviour, equivalence and safety checked and held")
        } else if self.failed() {
            paint(Status::Fail, "FAIL: a checked verdict failed")
        } else {
            paint(Status::NotChecked, "NOT FULLY CHECKED: nothing failed, but not everything was checked")
        };
        let mut out = format!("verdict: {headline}\n");
        for (name, v) in self.named() {
            let word = paint(v.status, v.status.word());
            let pad = " ".repeat(11 - v.status.word().len());
            // A reason on the line itself only where no list below says it part by part.
            let listed = match v.status {
                Status::Fail => !v.failed.is_empty(),
                // One reason for every part says it all; several are listed part by part.
                _ => v.not_checked.len() > 1 && v.reason.as_deref().is_some_and(|r| r.contains("; ")),
            };
            let reason = match &v.reason {
                Some(r) if !listed && v.status != Status::Pass => format!("{pad}  {r}"),
                _ => String::new(),
            };
            let _ = writeln!(out, "  {name:<12} {word}{reason}");
            let lists = [("FAIL", Status::Fail, &v.failed), ("not checked", Status::NotChecked, &v.not_checked)];
            for (label, st, list) in lists {
                if v.status == Status::NotChecked && !listed {
                    continue;
                }
                for part in list.iter().take(TERMINAL_PARTS) {
                    let _ = writeln!(out, "      {} {part}", paint(st, label));
                }
                if list.len() > TERMINAL_PARTS {
                    let _ = writeln!(out, "      … and {} more (--json lists them all)", list.len() - TERMINAL_PARTS);
                }
            }
        }
        out
    }

    /// `{"behaviour": verdict, "equivalence": verdict, "safety": verdict}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("verdicts serialise")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(v: &[Verdict]) -> Vec<(String, Verdict)> {
        v.iter().enumerate().map(|(i, v)| (format!("p{i}"), v.clone())).collect()
    }

    #[test]
    fn combine_fails_on_any_failure_and_keeps_what_was_not_checked() {
        let v = [Verdict::pass(), Verdict::fail("late"), Verdict::not_checked("no tool")];
        let c = Verdict::combine(parts(&v), "nothing");
        assert_eq!(c.status, Status::Fail);
        assert_eq!(c.reason.as_deref(), Some("p1: late"));
        assert_eq!(c.failed, ["p1: late"]);
        let two = Verdict::combine(parts(&[Verdict::fail("a"), c.clone()]), "x");
        assert_eq!(two.reason.as_deref(), Some("p0: a (and 1 more)"));
        assert_eq!(two.failed, ["p0: a", "p1: p1: late"]);
        assert_eq!(two.not_checked, ["p1: p2: no tool"]);
        assert_eq!(c.not_checked, ["p2: no tool"]);
    }

    #[test]
    fn not_checked_is_never_a_pass() {
        let none = Verdict::combine(parts(&[Verdict::not_checked("a"), Verdict::not_checked("b")]), "no scenarios");
        assert_eq!(none.status, Status::NotChecked);
        assert_eq!(none.reason.as_deref(), Some("a; b"));
        assert_eq!(none.not_checked, ["p0: a", "p1: b"]);
        let same = Verdict::combine(parts(&vec![Verdict::not_checked("no requirements declared"); 3]), "x");
        assert_eq!(same.reason.as_deref(), Some("no requirements declared"));
        let empty = Verdict::combine(Vec::new(), "no scenarios");
        assert_eq!(empty, Verdict::not_checked("no scenarios"));
        assert_eq!(same.to_string(), "not checked: no requirements declared");
        let partial = Verdict::combine(parts(&[Verdict::pass(), Verdict::not_checked("no tool")]), "x");
        assert!(partial.is_pass());
        assert_eq!(partial.to_string(), "pass (not checked: p1: no tool)");
        let v = Verdicts {
            behaviour: partial.clone(),
            equivalence: Verdict::pass(),
            safety: Verdict::not_checked("no plant"),
        };
        assert!(!v.all_pass() && !v.failed());
        let v = Verdicts { safety: Verdict::pass(), ..v };
        assert!(v.all_pass());
    }

    #[test]
    fn terminal_summary() {
        let v = Verdicts {
            behaviour: Verdict::combine(parts(&[Verdict::fail("fell at 9 s"), Verdict::not_checked("no tool")]), "x"),
            equivalence: Verdict::pass(),
            safety: Verdict::not_checked("no [plant]"),
        };
        let t = v.terminal(false);
        assert!(t.starts_with("verdict: FAIL"), "{t}");
        assert!(t.contains("  behaviour    FAIL\n      FAIL p0: fell at 9 s\n      not checked p1: no tool\n"), "{t}");
        assert!(t.contains("  safety       not checked  no [plant]\n"), "{t}");
        assert!(!t.contains('\x1b'));
        let c = v.terminal(true);
        assert!(c.contains("\x1b[33mnot checked"), "{c}");
        assert!(!c.contains("\x1b[32mnot checked"));
    }

    #[test]
    fn json_keys() {
        let j = Verdict::not_checked("no [plant]").to_json();
        assert_eq!(
            j,
            serde_json::json!({"status": "not_checked", "reason": "no [plant]", "failed": [], "not_checked": []})
        );
        assert_eq!(Verdict::pass().to_json()["status"], "pass");
        assert_eq!(Verdict::fail("x").to_json()["status"], "fail");
    }
}
