//! Leaves out locals nothing reads.
//!
//! A block can be live in the model yet have no effect in the step: a PID with `kd = 0` drops its
//! derivative, so the negated measurement it would differentiate, and the measurement itself when
//! nothing else reads it, compute values nobody uses. C (`-Wunused-variable`,
//! `-Wunused-but-set-variable`) and Rust (`unused_variables`) warn about those, and the generated
//! code must build with warnings as errors. Expressions have no side effects, so a local that is
//! never read is removed with its declaration and assignments, until none is left; a group left
//! without statements goes too, and so does its entry in [`Program::block_values`].

use crate::program::{Expr, ExprKind, Place, Program, Stmt, Var};

fn reads(e: &Expr, read: &mut [bool]) {
    match &e.kind {
        ExprKind::Const(_) => {}
        ExprKind::Read(Var::Local(i)) => read[*i] = true,
        ExprKind::Read(_) => {}
        ExprKind::Unary(_, a) | ExprKind::Convert(a, _) => reads(a, read),
        ExprKind::Binary(_, a, b) | ExprKind::FixedMul(a, b, _) => {
            reads(a, read);
            reads(b, read);
        }
        ExprKind::Select(c, a, b) => {
            reads(c, read);
            reads(a, read);
            reads(b, read);
        }
    }
}

fn reads_in(stmts: &[Stmt], read: &mut [bool]) {
    for s in stmts {
        match s {
            Stmt::Let(_, e) | Stmt::Assign(_, e) => reads(e, read),
            Stmt::If(c, a, b) => {
                reads(c, read);
                reads_in(a, read);
                reads_in(b, read);
            }
        }
    }
}

/// Removes what writes an unread local; true if anything went.
fn remove(stmts: &mut Vec<Stmt>, read: &[bool]) -> bool {
    let before = stmts.len();
    let mut changed = false;
    for s in stmts.iter_mut() {
        if let Stmt::If(_, a, b) = s {
            changed |= remove(a, read);
            changed |= remove(b, read);
        }
    }
    stmts.retain(|s| match s {
        Stmt::Let(i, _) | Stmt::Assign(Place::Local(i), _) => read[*i],
        Stmt::If(_, a, b) => !(a.is_empty() && b.is_empty()),
        Stmt::Assign(..) => true,
    });
    changed || stmts.len() != before
}

/// Prunes `prog` in place.
pub(crate) fn prune(prog: &mut Program) {
    loop {
        let mut read = vec![false; prog.locals.len()];
        for g in &prog.step {
            reads_in(&g.stmts, &mut read);
        }
        let mut changed = false;
        for g in &mut prog.step {
            changed |= remove(&mut g.stmts, &read);
        }
        if !changed {
            break;
        }
    }
    prog.step.retain(|g| !g.stmts.is_empty());
    // A block value that reads a local no statement declares any more is gone with it.
    let mut declared = vec![false; prog.locals.len()];
    fn declares(stmts: &[Stmt], d: &mut [bool]) {
        for s in stmts {
            match s {
                Stmt::Let(i, _) => d[*i] = true,
                Stmt::If(_, a, b) => {
                    declares(a, d);
                    declares(b, d);
                }
                Stmt::Assign(..) => {}
            }
        }
    }
    for g in &prog.step {
        declares(&g.stmts, &mut declared);
    }
    prog.block_values.retain(|(_, e)| {
        let mut r = vec![false; declared.len()];
        reads(e, &mut r);
        r.iter().zip(&declared).all(|(read, decl)| !read || *decl)
    });
}

/// Whether any statement of the step reads the input struct.
pub fn reads_inputs(prog: &Program) -> bool {
    fn expr(e: &Expr) -> bool {
        match &e.kind {
            ExprKind::Const(_) => false,
            ExprKind::Read(v) => matches!(v, Var::Input(_)),
            ExprKind::Unary(_, a) | ExprKind::Convert(a, _) => expr(a),
            ExprKind::Binary(_, a, b) | ExprKind::FixedMul(a, b, _) => expr(a) || expr(b),
            ExprKind::Select(c, a, b) => expr(c) || expr(a) || expr(b),
        }
    }
    fn stmts(s: &[Stmt]) -> bool {
        s.iter().any(|s| match s {
            Stmt::Let(_, e) | Stmt::Assign(_, e) => expr(e),
            Stmt::If(c, a, b) => expr(c) || stmts(a) || stmts(b),
        })
    }
    prog.step.iter().any(|g| stmts(&g.stmts))
}
