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
//! "not_checked": [string]}`; `reason` says why it failed or why it was not checked, and
//! `not_checked` lists the parts of a combined pass or fail that were not checked.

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
    /// For a combined verdict: the parts that were not checked, each with its reason.
    pub not_checked: Vec<String>,
}

impl Verdict {
    /// A pass.
    pub fn pass() -> Self {
        Verdict { status: Status::Pass, reason: None, not_checked: Vec::new() }
    }

    /// A failure, saying what failed.
    pub fn fail(reason: impl Into<String>) -> Self {
        Verdict { status: Status::Fail, reason: Some(reason.into()), not_checked: Vec::new() }
    }

    /// Nothing checked, saying why.
    pub fn not_checked(reason: impl Into<String>) -> Self {
        Verdict { status: Status::NotChecked, reason: Some(reason.into()), not_checked: Vec::new() }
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

    /// Combines named parts: fail when any part fails (the reason names the failed parts), pass
    /// when every checked part passed and at least one was checked, not checked when none was (or
    /// there are no parts: `none` is then the reason). The parts not checked are listed in
    /// [`Verdict::not_checked`] as `name: reason`.
    pub fn combine(parts: impl IntoIterator<Item = (String, Verdict)>, none: &str) -> Self {
        let (mut failed, mut passed, mut skipped) = (Vec::new(), 0usize, Vec::new());
        for (name, v) in parts {
            match v.status {
                Status::Fail => failed.push(match v.reason {
                    Some(r) => format!("{name}: {r}"),
                    None => name,
                }),
                Status::Pass => {
                    passed += 1;
                    skipped.extend(v.not_checked.iter().map(|n| format!("{name}: {n}")));
                }
                Status::NotChecked => skipped.push(format!("{name}: {}", v.reason.as_deref().unwrap_or("not checked"))),
            }
        }
        let mut v = if !failed.is_empty() {
            Verdict::fail(failed.join("; "))
        } else if passed > 0 {
            Verdict::pass()
        } else if skipped.len() == 1 {
            // One part, not checked: its reason is the whole verdict's.
            return Verdict::not_checked(skipped.pop().expect("one part"));
        } else {
            Verdict::not_checked(none)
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
        assert_eq!(c.not_checked, ["p2: no tool"]);
    }

    #[test]
    fn not_checked_is_never_a_pass() {
        let none = Verdict::combine(parts(&[Verdict::not_checked("a"), Verdict::not_checked("b")]), "no scenarios");
        assert_eq!(none.status, Status::NotChecked);
        assert_eq!(none.not_checked.len(), 2);
        let one = Verdict::combine(parts(&[Verdict::not_checked("no requirements declared")]), "x");
        assert_eq!(one, Verdict::not_checked("p0: no requirements declared"));
        let empty = Verdict::combine(Vec::new(), "no scenarios");
        assert_eq!(empty, Verdict::not_checked("no scenarios"));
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
    fn json_keys() {
        let j = Verdict::not_checked("no [plant]").to_json();
        assert_eq!(j, serde_json::json!({"status": "not_checked", "reason": "no [plant]", "not_checked": []}));
        assert_eq!(Verdict::pass().to_json()["status"], "pass");
        assert_eq!(Verdict::fail("x").to_json()["status"], "fail");
    }
}
