//! How many fractional bits the readers of each signal use.
//!
//! A signal kept with more fractional bits than any of its readers uses is rounded again at
//! every read. [`demands`] reads a translated step and finds, for every local and state, the most
//! fractional bits a reader takes from it: a conversion to a coarser format takes that format's,
//! a conversion to an integer none, a comparison with a constant none; sums, negations and the
//! arms of a selection pass on what their own reader takes; everything else takes all. A state's
//! reads in its own update do not count, so that an accumulator takes the format its other
//! readers use. The pass then keeps each signal in that format and rounds once, where it is
//! computed (where a product can land in it exactly).

use crate::program::{BinaryOp, Expr, ExprKind, Local, Program, Scalar, Stmt, UnaryOp, Var};

/// What a reader takes from the value it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Take {
    /// Every fractional bit.
    All,
    /// At most this many fractional bits.
    Bits(u8),
    /// Nothing that depends on the format (a comparison with a constant).
    Nothing,
}

impl Take {
    fn at_most(self, bits: u8) -> Take {
        match self {
            Take::All => Take::Bits(bits),
            Take::Bits(b) => Take::Bits(b.min(bits)),
            Take::Nothing => Take::Nothing,
        }
    }
}

/// The fractional bits readers take from each local and state (`None`: never read as fixed point).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Demands {
    /// By local.
    pub locals: Vec<Option<u8>>,
    /// By state.
    pub state: Vec<Option<u8>>,
}

/// Where a statement stores: a local or a state, by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Local(usize),
    State(usize),
}

struct Scan<'p> {
    prog: &'p Program,
    /// Locals the translation added (a saturated state's next value), after `prog.locals`.
    added: &'p [Local],
    out: Demands,
    /// The slot the statement being read stores into.
    target: Option<Slot>,
}

/// The demands of `step`, a translation of `prog` whose added locals are `added`.
pub fn demands(prog: &Program, step: &[Vec<Stmt>], added: &[Local]) -> Demands {
    let mut s = Scan {
        prog,
        added,
        out: Demands { locals: vec![None; prog.locals.len()], state: vec![None; prog.state.len()] },
        target: None,
    };
    for g in step {
        s.stmts(g);
    }
    s.out
}

impl Scan<'_> {
    fn stmts(&mut self, stmts: &[Stmt]) {
        for st in stmts {
            match st {
                Stmt::Let(id, e) | Stmt::Assign(crate::program::Place::Local(id), e) => {
                    self.target = Some(self.local_slot(*id));
                    self.expr(e, Take::All);
                }
                Stmt::Assign(crate::program::Place::State(i), e) => {
                    self.target = Some(Slot::State(*i));
                    self.expr(e, Take::All);
                }
                Stmt::Assign(crate::program::Place::Output(_), e) => {
                    self.target = None;
                    self.expr(e, Take::All);
                }
                Stmt::If(c, t, f) => {
                    self.target = None;
                    self.expr(c, Take::All);
                    self.stmts(t);
                    self.stmts(f);
                }
            }
        }
        self.target = None;
    }

    /// A local's slot; an added local stands for the state whose next value it holds.
    fn local_slot(&self, id: usize) -> Slot {
        let n = self.prog.locals.len();
        if id < n {
            return Slot::Local(id);
        }
        let name = &self.added[id - n].name;
        let state = self.prog.state.iter().position(|f| format!("{}_next", f.name) == *name);
        state.map_or(Slot::Local(id), Slot::State)
    }

    fn read(&mut self, v: Var, ty: Scalar, take: Take) {
        let Scalar::Fixed(q) = ty else { return };
        let slot = match v {
            Var::Local(i) if i < self.prog.locals.len() => Slot::Local(i),
            Var::State(i) => Slot::State(i),
            _ => return,
        };
        if self.target == Some(slot) {
            return;
        }
        let bits = match take {
            Take::All => q.frac,
            Take::Bits(b) => b.min(q.frac),
            Take::Nothing => return,
        };
        let d = match slot {
            Slot::Local(i) => &mut self.out.locals[i],
            Slot::State(i) => &mut self.out.state[i],
        };
        *d = Some(d.map_or(bits, |x| x.max(bits)));
    }

    fn expr(&mut self, e: &Expr, take: Take) {
        match &e.kind {
            ExprKind::Const(_) => {}
            ExprKind::Read(v) => self.read(*v, e.ty, take),
            ExprKind::Unary(UnaryOp::Neg, a) => self.expr(a, take),
            ExprKind::Unary(UnaryOp::Not, a) => self.expr(a, Take::All),
            ExprKind::Binary(BinaryOp::Add | BinaryOp::Sub, a, b) => {
                self.expr(a, take);
                self.expr(b, take);
            }
            ExprKind::Binary(op, a, b) if op.is_comparison() => {
                let (ta, tb) = match (a.as_const(), b.as_const()) {
                    (Some(_), _) | (_, Some(_)) => (Take::Nothing, Take::Nothing),
                    _ => (Take::All, Take::All),
                };
                self.expr(a, ta);
                self.expr(b, tb);
            }
            ExprKind::Binary(_, a, b) | ExprKind::FixedMul(a, b, _) => {
                self.expr(a, Take::All);
                self.expr(b, Take::All);
            }
            ExprKind::Select(c, t, f) => {
                self.expr(c, Take::All);
                self.expr(t, take);
                self.expr(f, take);
            }
            ExprKind::Convert(a, _) => match (a.ty, e.ty) {
                (Scalar::Fixed(from), Scalar::Fixed(to)) if to.frac < from.frac => self.expr(a, take.at_most(to.frac)),
                (Scalar::Fixed(_), Scalar::U16 | Scalar::I32) => self.expr(a, take.at_most(0)),
                _ => self.expr(a, if take == Take::Nothing { Take::Nothing } else { Take::All }),
            },
        }
    }
}
