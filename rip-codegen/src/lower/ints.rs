//! Which blocks compute in `i32`.
//!
//! A `sum` whose terms are all ADC counts, integral constants (|c| ≤ 2^20) or other such sums is
//! integer-valued, and its bound (the sum of its terms' bounds) keeps it well inside `i32`; it is
//! computed in `i32`, exactly as the f64 reference computes it. A `tolerance_gate` reading such a
//! value, with an integral centre, limit and re-arm threshold, compares in `i32`. An ADC block is
//! lowered as `i32` when one of those reads it. Encoder counts are never summed in integers: two
//! of them may overflow `i32`. Float blocks reading an integer block read one conversion of it.

use rip_model::ir::{BlockKind, Model, Rearm};

/// The largest integral constant that takes part in integer sums.
const MAX_CONST: f64 = (1u64 << 20) as f64;
/// The largest bound of an integer sum, so that it and its differences stay in `i32`.
const MAX_BOUND: i64 = 1 << 30;

/// The integer blocks of a model, by block index.
#[derive(Debug, Clone)]
pub(crate) struct Ints {
    /// A bound on |value| when the block's value can be computed in `i32`.
    pub bound: Vec<Option<i64>>,
    /// The block is lowered to an `i32` local.
    pub int: Vec<bool>,
    /// The gate compares in `i32`.
    pub gate: Vec<bool>,
    /// A float block reads this integer block.
    pub float_readers: Vec<bool>,
}

fn integral(v: f64, max: f64) -> bool {
    v.is_finite() && v.fract() == 0.0 && v.abs() <= max
}

impl Ints {
    pub fn new(model: &Model) -> Self {
        let n = model.blocks.len();
        let mut bound: Vec<Option<i64>> = vec![None; n];
        for &b in &model.schedule {
            bound[b] = match &model.blocks[b].kind {
                BlockKind::Adc { bits, .. } if *bits <= 16 => Some((1i64 << bits) - 1),
                BlockKind::Constant { value, tunable: None } if integral(*value, MAX_CONST) => Some(value.abs() as i64),
                BlockKind::Sum { terms } => {
                    terms.iter().try_fold(0i64, |acc, t| bound[t.source].map(|x| acc + x)).filter(|&s| s <= MAX_BOUND)
                }
                _ => None,
            };
        }
        let live = |b: usize| model.blocks[b].live;
        let mut gate = vec![false; n];
        for (b, blk) in model.blocks.iter().enumerate() {
            if let BlockKind::ToleranceGate { input, limit, center, rearm, hysteresis } = &blk.kind {
                let max = MAX_BOUND as f64;
                gate[b] = live(b)
                    && bound[*input].is_some()
                    && integral(*center, MAX_CONST)
                    && integral(*limit, max)
                    && (*rearm == Rearm::Latch || integral(limit - hysteresis, max));
            }
        }
        // Does `r` read its sources as integers?
        let reads_int = |r: usize| match model.blocks[r].kind {
            BlockKind::Sum { .. } => bound[r].is_some(),
            BlockKind::ToleranceGate { .. } => gate[r],
            _ => false,
        };
        let mut int = vec![false; n];
        let mut float_readers = vec![false; n];
        for (r, blk) in model.blocks.iter().enumerate().filter(|(r, _)| live(*r)) {
            for s in blk.kind.sources() {
                if reads_int(r) {
                    int[s] = true;
                } else {
                    float_readers[s] = true;
                }
            }
        }
        for (b, blk) in model.blocks.iter().enumerate() {
            int[b] = match blk.kind {
                BlockKind::Sum { .. } => bound[b].is_some(),
                BlockKind::Adc { .. } => int[b] && bound[b].is_some(),
                _ => false,
            };
        }
        Ints { bound, int, gate, float_readers }
    }
}
