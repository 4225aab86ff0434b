//! The block graph: algebraic-loop detection, scheduling and liveness.
//!
//! Edges run from a block to each block that reads it. An edge into a block without direct
//! feedthrough (`unit_delay`) does not order the step, so only feedthrough edges are scheduled.

use crate::ir::BlockId;

/// Adjacency of the diagram: for each block, the blocks it reads.
pub struct Graph {
    /// `reads[b]`: the sources of block `b`.
    pub reads: Vec<Vec<BlockId>>,
    /// `feedthrough[b]`: does `b`'s output depend on its inputs within a step?
    pub feedthrough: Vec<bool>,
}

impl Graph {
    /// A topological schedule over feedthrough edges, visiting blocks in declaration order so the
    /// result is deterministic. `Err` holds each algebraic loop found, as a cycle of blocks.
    pub fn schedule(&self) -> Result<Vec<BlockId>, Vec<Vec<BlockId>>> {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        let n = self.reads.len();
        let mut mark = vec![Mark::New; n];
        let mut order = Vec::with_capacity(n);
        let mut cycles = Vec::new();
        // Iterative DFS: a 100 000-block chain must not overflow the stack.
        let mut stack: Vec<(BlockId, usize)> = Vec::new();
        for root in 0..n {
            if mark[root] != Mark::New {
                continue;
            }
            stack.push((root, 0));
            mark[root] = Mark::Open;
            while let Some(top) = stack.last_mut() {
                let b = top.0;
                let deps: &[BlockId] = if self.feedthrough[b] { &self.reads[b] } else { &[] };
                if let Some(&d) = deps.get(top.1) {
                    top.1 += 1;
                    match mark[d] {
                        Mark::New => {
                            mark[d] = Mark::Open;
                            stack.push((d, 0));
                        }
                        Mark::Open => {
                            let from = stack.iter().position(|&(s, _)| s == d).unwrap_or(0);
                            cycles.push(stack[from..].iter().map(|&(s, _)| s).collect());
                        }
                        Mark::Done => {}
                    }
                } else {
                    mark[b] = Mark::Done;
                    order.push(b);
                    stack.pop();
                }
            }
        }
        if cycles.is_empty() { Ok(order) } else { Err(cycles) }
    }

    /// Blocks from which some block in `sinks` can be reached (including the sinks).
    pub fn live(&self, sinks: impl IntoIterator<Item = BlockId>) -> Vec<bool> {
        let mut live = vec![false; self.reads.len()];
        let mut work: Vec<BlockId> = sinks.into_iter().collect();
        while let Some(b) = work.pop() {
            if !std::mem::replace(&mut live[b], true) {
                work.extend(self.reads[b].iter().copied().filter(|&s| !live[s]));
            }
        }
        live
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_dependencies_first_and_breaks_at_delays() {
        // 0 reads 2, 1 is a delay reading 0, 2 reads 1.
        let g = Graph { reads: vec![vec![2], vec![0], vec![1]], feedthrough: vec![true, false, true] };
        assert_eq!(g.schedule().unwrap(), vec![1, 2, 0]);
    }

    #[test]
    fn finds_algebraic_loops() {
        let g = Graph { reads: vec![vec![1], vec![0], vec![]], feedthrough: vec![true, true, true] };
        assert_eq!(g.schedule().unwrap_err(), vec![vec![0, 1]]);
    }

    #[test]
    fn liveness_follows_reads() {
        let g = Graph { reads: vec![vec![], vec![0], vec![]], feedthrough: vec![true; 3] };
        assert_eq!(g.live([1]), vec![true, true, false]);
    }
}
