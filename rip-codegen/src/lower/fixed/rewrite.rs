//! Rewrites of the float program before the range analysis, where fixed point can do better
//! than a literal translation. In float32 these would round differently, so they are done for
//! fixed point only, where the program's arithmetic is its own (see [`crate::program::Q`]) and
//! the analysis bounds it against exact arithmetic.
//!
//! - **Integer copies.** An integer block that a float block also reads is converted once
//!   (`error_f = (float)error`). In fixed point that conversion is the integer itself (Q0): the
//!   copy goes, and its readers read the integer.
//! - **Constant factors taken into sums.** A bridge's duty is a sum of constant terms,
//!   `0.6 + 0.4 · min(|u|, 1)`, that the next statement scales by the PWM period to compare
//!   counts. In exact arithmetic that is `480 + 320 · min(|u|, 1)` counts: with the factor taken
//!   in, the constants are integers (or short binary fractions), the product lands in the sum's
//!   format exactly, and only the final rounding to counts is left, as a hand-written controller
//!   has it. This applies to a local declared by `let` and read once, by a product with a
//!   constant (a literal or a parameter the user cannot override) in the very next statement,
//!   whose value is a sum of constants and constant multiples.
//!
//! A local a rewrite frees goes; the ones after it are renumbered.

use super::decimal;
use crate::program::{BinaryOp, Expr, ExprKind, Place, Program, Scalar, Stmt, Value, Var};

/// `prog` with both rewrites applied.
pub fn rewrite(prog: &Program) -> Program {
    let mut out = prog.clone();
    while let Some(gone) = integer_copy(&mut out).or_else(|| once(&mut out)) {
        remove_local(&mut out, gone);
    }
    out
}

/// Replaces the reads of one immutable float copy of an integer local by the conversion itself;
/// returns the copy, no longer declared or read.
fn integer_copy(prog: &mut Program) -> Option<usize> {
    fn find(stmts: &[Stmt], prog: &Program) -> Option<(usize, Expr)> {
        stmts.iter().find_map(|s| match s {
            Stmt::Let(l, e) if !prog.locals[*l].mutable => match &e.kind {
                ExprKind::Convert(a, _) if e.ty == Scalar::F32 => match a.kind {
                    ExprKind::Read(Var::Local(m)) if a.ty == Scalar::I32 && !prog.locals[m].mutable => {
                        Some((*l, e.clone()))
                    }
                    _ => None,
                },
                _ => None,
            },
            Stmt::If(_, t, f) => find(t, prog).or_else(|| find(f, prog)),
            _ => None,
        })
    }
    let (l, conv) = prog.step.iter().find_map(|g| find(&g.stmts, prog))?;
    let replace = |e: &mut Expr| {
        visit(e, &mut |x| {
            if matches!(x.kind, ExprKind::Read(Var::Local(i)) if i == l) {
                *x = conv.clone();
            }
        })
    };
    for g in &mut prog.step {
        drop_let(&mut g.stmts, l);
        for s in &mut g.stmts {
            stmt_exprs(s, &mut |e| replace(e));
        }
    }
    for e in prog
        .block_values
        .iter_mut()
        .map(|(_, e)| e)
        .chain(prog.state_bounds.iter_mut().flat_map(|b| b.slack.iter_mut()))
    {
        replace(e);
    }
    Some(l)
}

fn drop_let(stmts: &mut Vec<Stmt>, l: usize) {
    stmts.retain(|s| !matches!(s, Stmt::Let(i, _) if *i == l));
    for s in stmts {
        if let Stmt::If(_, t, f) = s {
            drop_let(t, l);
            drop_let(f, l);
        }
    }
}

/// Takes one constant factor into a sum; returns the local it freed.
fn once(prog: &mut Program) -> Option<usize> {
    let reads = read_counts(prog);
    // Locals that block values and state bounds name stay.
    let named = prog.block_values.iter().map(|(_, e)| e).chain(prog.state_bounds.iter().flat_map(|b| &b.slack));
    let in_values: Vec<usize> = named.flat_map(locals_read).collect();
    let params = prog.params.clone();
    for g in &mut prog.step {
        if let Some(l) = in_list(&mut g.stmts, &reads, &in_values, &params) {
            return Some(l);
        }
    }
    None
}

fn in_list(
    stmts: &mut Vec<Stmt>,
    reads: &[usize],
    in_values: &[usize],
    params: &[crate::program::Param],
) -> Option<usize> {
    for i in 0..stmts.len() {
        if let Stmt::If(_, t, f) = &mut stmts[i] {
            if let Some(l) = in_list(t, reads, in_values, params) {
                return Some(l);
            }
            if let Some(l) = in_list(f, reads, in_values, params) {
                return Some(l);
            }
            continue;
        }
        let Stmt::Let(l, value) = &stmts[i] else { continue };
        let (l, value) = (*l, value.clone());
        if reads[l] != 1 || in_values.contains(&l) || i + 1 >= stmts.len() || !scalable(&value) {
            continue;
        }
        let mut done = false;
        stmt_exprs(&mut stmts[i + 1], &mut |e| take_in(e, l, &value, params, &mut done));
        if done {
            stmts.remove(i);
            return Some(l);
        }
    }
    None
}

/// A sum whose terms are all constants or constant multiples.
fn scalable(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Binary(BinaryOp::Add | BinaryOp::Sub, a, b) => terms(a) && terms(b),
        _ => false,
    }
}

fn terms(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Binary(BinaryOp::Add | BinaryOp::Sub, a, b) => terms(a) && terms(b),
        ExprKind::Binary(BinaryOp::Mul, a, b) => constant_f32(a).is_some() || constant_f32(b).is_some(),
        _ => constant_f32(e).is_some(),
    }
}

fn constant_f32(e: &Expr) -> Option<f64> {
    match e.kind {
        ExprKind::Const(Value::F32(x)) => Some(decimal(x)),
        _ => None,
    }
}

/// A float literal, or a fixed parameter read as a float.
fn constant_or_param(e: &Expr, params: &[crate::program::Param]) -> Option<f64> {
    constant_f32(e).or_else(|| match &e.kind {
        ExprKind::Convert(a, _) => match a.kind {
            ExprKind::Read(Var::Param(p)) if !params[p].overridable => match params[p].value {
                Value::U16(n) => Some(f64::from(n)),
                Value::I32(n) => Some(f64::from(n)),
                _ => None,
            },
            _ => None,
        },
        _ => None,
    })
}

/// Replaces `Read(l) · k` (either order) in `e` by the sum `value` with `k` taken in.
fn take_in(e: &mut Expr, l: usize, value: &Expr, params: &[crate::program::Param], done: &mut bool) {
    if let ExprKind::Binary(BinaryOp::Mul, a, b) = &e.kind {
        let is_l = |x: &Expr| matches!(x.kind, ExprKind::Read(Var::Local(i)) if i == l);
        let k = match (is_l(a), is_l(b)) {
            (true, _) => constant_or_param(b, params),
            (_, true) => constant_or_param(a, params),
            _ => None,
        };
        if let Some(k) = k {
            *e = scaled(value, k);
            *done = true;
            return;
        }
    }
    children(e, &mut |c| take_in(c, l, value, params, done));
}

/// `k · e`, with `k` taken into every term of the sum `e`.
fn scaled(e: &Expr, k: f64) -> Expr {
    let lit = |x: f64| Expr::f32(x as f32);
    match &e.kind {
        ExprKind::Binary(op @ (BinaryOp::Add | BinaryOp::Sub), a, b) => {
            Expr { ty: e.ty, kind: ExprKind::Binary(*op, Box::new(scaled(a, k)), Box::new(scaled(b, k))) }
        }
        ExprKind::Binary(BinaryOp::Mul, a, b) => match (constant_f32(a), constant_f32(b)) {
            (Some(c), _) => Expr { ty: e.ty, kind: ExprKind::Binary(BinaryOp::Mul, Box::new(lit(c * k)), b.clone()) },
            (_, Some(c)) => Expr { ty: e.ty, kind: ExprKind::Binary(BinaryOp::Mul, a.clone(), Box::new(lit(c * k))) },
            _ => unreachable!("a constant multiple"),
        },
        _ => lit(constant_f32(e).expect("a constant term") * k),
    }
}

fn children(e: &mut Expr, f: &mut impl FnMut(&mut Expr)) {
    match &mut e.kind {
        ExprKind::Const(_) | ExprKind::Read(_) => {}
        ExprKind::Unary(_, a) | ExprKind::Convert(a, _) => f(a),
        ExprKind::Binary(_, a, b) | ExprKind::FixedMul(a, b, _) => {
            f(a);
            f(b);
        }
        ExprKind::Select(c, a, b) => {
            f(c);
            f(a);
            f(b);
        }
    }
}

/// Every expression of a statement, its nested statements' included.
fn stmt_exprs(s: &mut Stmt, f: &mut impl FnMut(&mut Expr)) {
    match s {
        Stmt::Let(_, e) | Stmt::Assign(_, e) => f(e),
        Stmt::If(c, a, b) => {
            f(c);
            for s in a.iter_mut().chain(b.iter_mut()) {
                stmt_exprs(s, f);
            }
        }
    }
}

fn locals_read(e: &Expr) -> Vec<usize> {
    let mut out = Vec::new();
    let mut e = e.clone();
    visit(&mut e, &mut |x| {
        if let ExprKind::Read(Var::Local(i)) = x.kind {
            out.push(i);
        }
    });
    out
}

fn visit(e: &mut Expr, f: &mut impl FnMut(&mut Expr)) {
    f(e);
    children(e, &mut |c| visit(c, f));
}

fn read_counts(prog: &Program) -> Vec<usize> {
    let mut n = vec![0; prog.locals.len()];
    let mut step = prog.step.clone();
    for g in &mut step {
        for s in &mut g.stmts {
            stmt_exprs(s, &mut |e| {
                visit(e, &mut |x| {
                    if let ExprKind::Read(Var::Local(i)) = x.kind {
                        n[i] += 1;
                    }
                })
            });
        }
    }
    n
}

/// Drops local `gone` (no longer declared or read) and renumbers the ones after it.
fn remove_local(prog: &mut Program, gone: usize) {
    prog.locals.remove(gone);
    let renumber = |i: &mut usize| {
        debug_assert_ne!(*i, gone, "the local is gone");
        if *i > gone {
            *i -= 1;
        }
    };
    fn stmts(s: &mut [Stmt], r: &impl Fn(&mut usize)) {
        for s in s {
            match s {
                Stmt::Let(i, _) => r(i),
                Stmt::Assign(Place::Local(i), _) => r(i),
                Stmt::Assign(..) => {}
                Stmt::If(_, a, b) => {
                    stmts(a, r);
                    stmts(b, r);
                }
            }
        }
    }
    for g in &mut prog.step {
        stmts(&mut g.stmts, &renumber);
        for s in &mut g.stmts {
            stmt_exprs(s, &mut |e| {
                visit(e, &mut |x| {
                    if let ExprKind::Read(Var::Local(i)) = &mut x.kind {
                        renumber(i);
                    }
                })
            });
        }
    }
    let bound_exprs = prog.state_bounds.iter_mut().flat_map(|b| b.slack.iter_mut());
    for e in prog.block_values.iter_mut().map(|(_, e)| e).chain(bound_exprs) {
        visit(e, &mut |x| {
            if let ExprKind::Read(Var::Local(i)) = &mut x.kind {
                renumber(i);
            }
        });
    }
}
