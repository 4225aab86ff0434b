//! Expression constructors that fold constants as they build.
//!
//! Folding evaluates in the program's own arithmetic (f32, round to nearest, no fused
//! multiply-add), so a folded value is bit for bit what the generated code would have computed.
//! The only algebraic rewrites are the ones that are exact for every operand, NaN and signed zero
//! included: `x − 0 → x` and `1 · x → x`.

use crate::program::{BinaryOp, Expr, ExprKind, Rounding, Scalar, UnaryOp, Value, Var};

/// Reads a variable of type `ty`.
pub fn read(var: Var, ty: Scalar) -> Expr {
    Expr { ty, kind: ExprKind::Read(var) }
}

fn binary(op: BinaryOp, a: Expr, b: Expr) -> Expr {
    debug_assert_eq!(a.ty, b.ty, "operands of {op:?} have one type");
    let ty = if op.is_comparison() || matches!(op, BinaryOp::And | BinaryOp::Or) { Scalar::Bool } else { a.ty };
    if let (Some(x), Some(y)) = (a.as_const(), b.as_const())
        && let Some(v) = eval_binary(op, x, y)
    {
        return Expr::constant(v);
    }
    Expr { ty, kind: ExprKind::Binary(op, Box::new(a), Box::new(b)) }
}

fn eval_binary(op: BinaryOp, x: Value, y: Value) -> Option<Value> {
    use BinaryOp::*;
    Some(match (x, y) {
        (Value::F32(a), Value::F32(b)) => match op {
            Add => Value::F32(a + b),
            Sub => Value::F32(a - b),
            Mul => Value::F32(a * b),
            Div => Value::F32(a / b),
            Lt => Value::Bool(a < b),
            Le => Value::Bool(a <= b),
            Gt => Value::Bool(a > b),
            Ge => Value::Bool(a >= b),
            And | Or => return None,
        },
        (Value::Bool(a), Value::Bool(b)) => match op {
            And => Value::Bool(a && b),
            Or => Value::Bool(a || b),
            _ => return None,
        },
        // Integer sums are bounded well inside i32 by the lowering; checked ops refuse to fold
        // anything else.
        (Value::I32(a), Value::I32(b)) => match op {
            Add => Value::I32(a.checked_add(b)?),
            Sub => Value::I32(a.checked_sub(b)?),
            Lt => Value::Bool(a < b),
            Le => Value::Bool(a <= b),
            Gt => Value::Bool(a > b),
            Ge => Value::Bool(a >= b),
            _ => return None,
        },
        (Value::U16(a), Value::U16(b)) => match op {
            Lt => Value::Bool(a < b),
            Le => Value::Bool(a <= b),
            Gt => Value::Bool(a > b),
            Ge => Value::Bool(a >= b),
            _ => return None,
        },
        _ => return None,
    })
}

/// `a + b`.
pub fn add(a: Expr, b: Expr) -> Expr {
    binary(BinaryOp::Add, a, b)
}

/// `a − b`; `x − 0` is `x`.
pub fn sub(a: Expr, b: Expr) -> Expr {
    if b.as_const() == Some(Value::F32(0.0)) && a.ty == Scalar::F32 {
        return a;
    }
    if b.as_const() == Some(Value::I32(0)) {
        return a;
    }
    binary(BinaryOp::Sub, a, b)
}

/// `a · b`; `1 · x` is `x`.
pub fn mul(a: Expr, b: Expr) -> Expr {
    if a.as_const() == Some(Value::F32(1.0)) {
        return b;
    }
    binary(BinaryOp::Mul, a, b)
}

/// `a < b`.
pub fn lt(a: Expr, b: Expr) -> Expr {
    binary(BinaryOp::Lt, a, b)
}

/// `a <= b`.
pub fn le(a: Expr, b: Expr) -> Expr {
    binary(BinaryOp::Le, a, b)
}

/// `a > b`.
pub fn gt(a: Expr, b: Expr) -> Expr {
    binary(BinaryOp::Gt, a, b)
}

/// `a && b`, with `true` operands dropped.
pub fn and(a: Expr, b: Expr) -> Expr {
    match (a.as_const(), b.as_const()) {
        (Some(Value::Bool(true)), _) => b,
        (_, Some(Value::Bool(true))) => a,
        _ => binary(BinaryOp::And, a, b),
    }
}

/// `−a`.
pub fn neg(a: Expr) -> Expr {
    match a.as_const() {
        Some(Value::F32(v)) => return Expr::f32(-v),
        Some(Value::I32(v)) if v != i32::MIN => return Expr::constant(Value::I32(-v)),
        _ => {}
    }
    Expr { ty: a.ty, kind: ExprKind::Unary(UnaryOp::Neg, Box::new(a)) }
}

/// `!a`; `!!x` is `x`.
pub fn not(a: Expr) -> Expr {
    match a.kind {
        ExprKind::Const(Value::Bool(v)) => Expr::constant(Value::Bool(!v)),
        ExprKind::Unary(UnaryOp::Not, inner) => *inner,
        _ => Expr { ty: Scalar::Bool, kind: ExprKind::Unary(UnaryOp::Not, Box::new(a)) },
    }
}

/// `cond ? then : otherwise`.
pub fn select(cond: Expr, then: Expr, otherwise: Expr) -> Expr {
    debug_assert_eq!(then.ty, otherwise.ty, "arms of a select have one type");
    match cond.as_const() {
        Some(Value::Bool(true)) => then,
        Some(Value::Bool(false)) => otherwise,
        _ => Expr { ty: then.ty, kind: ExprKind::Select(Box::new(cond), Box::new(then), Box::new(otherwise)) },
    }
}

/// `a` converted to `ty`.
pub fn convert(a: Expr, ty: Scalar, rounding: Rounding) -> Expr {
    if a.ty == ty {
        return a;
    }
    Expr { ty, kind: ExprKind::Convert(Box::new(a), rounding) }
}

/// |x| as `x < 0 ? −x : x`, which keeps NaN a NaN. `x` should be a constant or a variable, as it
/// is read twice.
pub fn abs(x: Expr) -> Expr {
    let zero = Expr::constant(x.ty.zero());
    select(lt(x.clone(), zero), neg(x.clone()), x)
}

/// `u < lo ? lo : (u > hi ? hi : u)` with either limit optional (the reference's `saturate`).
pub fn clamp(u: Expr, lo: Option<f32>, hi: Option<f32>) -> Expr {
    let upper = match hi {
        Some(h) => select(gt(u.clone(), Expr::f32(h)), Expr::f32(h), u.clone()),
        None => u.clone(),
    };
    match lo {
        Some(l) => select(lt(u, Expr::f32(l)), Expr::f32(l), upper),
        None => upper,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_fold_in_f32() {
        let third = binary(BinaryOp::Div, Expr::f32(1.0), Expr::f32(3.0));
        assert_eq!(third.as_const(), Some(Value::F32(1.0f32 / 3.0f32)));
        assert_eq!(clamp(Expr::f32(5.0), Some(-1.0), Some(1.0)).as_const(), Some(Value::F32(1.0)));
        assert_eq!(abs(Expr::f32(-2.0)).as_const(), Some(Value::F32(2.0)));
    }

    #[test]
    fn exact_identities_only() {
        let x = read(Var::Local(0), Scalar::F32);
        assert_eq!(sub(x.clone(), Expr::f32(0.0)), x);
        assert_eq!(mul(Expr::f32(1.0), x.clone()), x);
        // x + 0 is not x for x = −0, so it stays.
        assert_ne!(add(x.clone(), Expr::f32(0.0)), x);
    }
}
