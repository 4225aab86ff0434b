//! The grid of a sweep: the cartesian product of every `--set` list, times the seeds.
//!
//! Runs are numbered `point × seeds + seed`, the last `--set` varying fastest, so the numbering
//! (and every output ordered by it) is the same on every machine and for every sharding.

use super::overrides::{Override, OverrideError, Setting};
use crate::source::SourceFile;
use crate::syntax::edit::{Document, Step};

/// One swept target and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// What is swept, as typed: `pid.ki`.
    pub target: String,
    /// The `--set` argument it came from.
    pub arg: String,
    /// Where in the model.
    pub path: Vec<Step>,
    /// The values, as typed, in order.
    pub values: Vec<String>,
}

/// A sweep's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The swept targets (an axis with one value is a fixed setting).
    pub axes: Vec<Axis>,
    /// The noise seeds of each point; empty: each scenario's own seed.
    pub seeds: Vec<u64>,
}

/// Parses `--seeds`: `1..20` (both ends included), `1,5,9` or `7`.
///
/// # Errors
/// An empty range, a bad number, or more than a million seeds.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let bad = |why: String| format!("--seeds {text}: {why}");
    let number =
        |s: &str| s.trim().parse::<u64>().map_err(|_| bad(format!("`{}` is not a seed (0 … 2^64 − 1)", s.trim())));
    let seeds = if let Some((a, b)) = text.split_once("..") {
        let (a, b) = (number(a)?, number(b.trim_start_matches('='))?);
        if a > b {
            return Err(bad(format!("the range is empty: {a} is after {b}")));
        }
        if b - a >= 1_000_000 {
            return Err(bad("more than 1 000 000 seeds".into()));
        }
        (a..=b).collect()
    } else {
        text.split(',').map(number).collect::<Result<Vec<_>, _>>()?
    };
    Ok(seeds)
}

impl Grid {
    /// The grid of `args` (each `TARGET=V1,V2,…`) over `source`, with `seeds`.
    ///
    /// # Errors
    /// As [`Override::parse`] and [`Override::resolve`]; a target given twice.
    pub fn new(source: &SourceFile, args: &[String], seeds: Vec<u64>) -> Result<Grid, OverrideError> {
        let doc = super::overrides::document(source, args)?;
        let mut axes: Vec<Axis> = Vec::new();
        for a in args {
            let o = Override::parse(a)?;
            let path = o.resolve(&doc)?;
            if let Some(first) = axes.iter().find(|x| x.path == path) {
                return Err(OverrideError {
                    arg: o.arg,
                    message: format!("`{}` is already set by --set {}", o.target, first.arg),
                    help: Some("give all its values in one list: --set pid.ki=1,10,100".into()),
                });
            }
            axes.push(Axis { target: o.target, arg: o.arg, path, values: o.values });
        }
        Ok(Grid { axes, seeds })
    }

    /// How many points (value combinations) the grid has.
    pub fn points(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// How many runs: points × seeds (each run covers the chosen scenarios).
    pub fn runs(&self) -> usize {
        self.points() * self.seeds.len().max(1)
    }

    /// The point and seed of run `run`.
    pub fn run(&self, run: usize) -> (usize, Option<u64>) {
        let n = self.seeds.len().max(1);
        (run / n, self.seeds.get(run % n).copied())
    }

    /// The value index of every axis at `point`: mixed radix, the last axis fastest.
    pub fn indices(&self, point: usize) -> Vec<usize> {
        let mut rest = point;
        let mut idx = vec![0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            idx[i] = rest % a.values.len();
            rest /= a.values.len();
        }
        idx
    }

    /// The settings that make up `point`.
    pub fn settings(&self, point: usize) -> Vec<Setting> {
        self.axes
            .iter()
            .zip(self.indices(point))
            .map(|(a, i)| Setting {
                arg: format!("{}={}", a.target, a.values[i]),
                path: a.path.clone(),
                value: a.values[i].clone(),
            })
            .collect()
    }

    /// The model text of `point`, ready to check.
    ///
    /// # Errors
    /// As [`super::overrides::apply`].
    pub fn source(&self, source: &SourceFile, doc: &Document, point: usize) -> Result<SourceFile, OverrideError> {
        super::overrides::apply(source, doc, &self.settings(point))
    }

    /// The axes with more than one value: what the outputs plot against.
    pub fn swept(&self) -> impl Iterator<Item = (usize, &Axis)> {
        self.axes.iter().enumerate().filter(|(_, a)| a.values.len() > 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(args: &[&str], seeds: &[u64]) -> Grid {
        let src = SourceFile::new("paper-rip.toml", include_str!("../../../examples/paper-rip.toml"));
        let args: Vec<String> = args.iter().map(|s| (*s).to_owned()).collect();
        Grid::new(&src, &args, seeds.to_vec()).unwrap()
    }

    #[test]
    fn runs_are_numbered_point_by_point_the_last_axis_fastest() {
        let g = grid(&["pid.ki=1,10,100", "pid.kp=1,2"], &[5, 6]);
        assert_eq!((g.points(), g.runs()), (6, 12));
        assert_eq!(g.indices(0), [0, 0]);
        assert_eq!(g.indices(1), [0, 1]);
        assert_eq!(g.indices(5), [2, 1]);
        assert_eq!(g.run(3), (1, Some(6)));
        let s: Vec<String> = g.settings(3).into_iter().map(|s| s.arg).collect();
        assert_eq!(s, ["pid.ki=10", "pid.kp=2"]);
        assert_eq!(g.swept().count(), 2);
        let g = grid(&["pid.ki=1,10", "model.period=5 ms"], &[]);
        assert_eq!((g.runs(), g.run(1)), (2, (1, None)));
        assert_eq!(g.swept().map(|(_, a)| a.target.as_str()).collect::<Vec<_>>(), ["pid.ki"]);
    }

    #[test]
    fn seeds_parse_as_ranges_and_lists() {
        assert_eq!(parse_seeds("1..5").unwrap(), [1, 2, 3, 4, 5]);
        assert_eq!(parse_seeds("1..=2").unwrap(), [1, 2]);
        assert_eq!(parse_seeds("3,1,2").unwrap(), [3, 1, 2]);
        assert_eq!(parse_seeds("7").unwrap(), [7]);
        assert_eq!(parse_seeds("5..1").unwrap_err(), "--seeds 5..1: the range is empty: 5 is after 1");
        assert_eq!(parse_seeds("a").unwrap_err(), "--seeds a: `a` is not a seed (0 … 2^64 − 1)");
        assert!(parse_seeds("0..1000000").is_err());
    }

    #[test]
    fn a_target_is_swept_once() {
        let src = SourceFile::new("paper-rip.toml", include_str!("../../../examples/paper-rip.toml"));
        let e = Grid::new(&src, &["pid.ki=1".into(), "pid.ki=2".into()], vec![]).unwrap_err();
        assert_eq!(e.message, "`pid.ki` is already set by --set pid.ki=1");
    }
}
