//! The F2812 README's note on a fixed-point core and TI's IQmath.
//!
//! The core is portable C99 on `int32_t` (IQmath's `_iqN` types are `long`: the same 32 bits),
//! so that one file runs on the chip and, bit for bit, in rip's SIL and PIL. The note lists the
//! operations the core performs and, for each, the IQmath operation that computes the same bits
//! (TI's documented semantics: *C28x IQmath Library*, SPRC087), or why the core keeps portable C.

use crate::program::{Expr, ExprKind, Numeric, Program, Rounding, Scalar, Stmt};

/// How often the step uses each kind of operation.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Uses {
    sums: usize,
    exact_products: usize,
    rounded_products: usize,
    clamps: usize,
    roundings: usize,
    floors: usize,
    to_counts: usize,
}

fn is_fixed(e: &Expr) -> bool {
    matches!(e.ty, Scalar::Fixed(_))
}

fn count(e: &Expr, u: &mut Uses) {
    match &e.kind {
        ExprKind::Const(_) | ExprKind::Read(_) => {}
        ExprKind::Unary(_, a) => count(a, u),
        ExprKind::Binary(op, a, b) => {
            if is_fixed(e) && matches!(op, crate::program::BinaryOp::Add | crate::program::BinaryOp::Sub) {
                u.sums += 1;
            }
            count(a, u);
            count(b, u);
        }
        ExprKind::Select(c, a, b) => {
            // `x < lo ? lo : (x > hi ? hi : x)`: a clamp of a fixed-point value to constants.
            if is_fixed(e)
                && a.as_const().is_some()
                && matches!(b.kind, ExprKind::Select(_, ref t, _) if t.as_const().is_some())
            {
                u.clamps += 1;
            }
            count(c, u);
            count(a, u);
            count(b, u);
        }
        ExprKind::Convert(a, r) => {
            match (is_fixed(a), &e.ty, r) {
                (true, Scalar::Fixed(_), Rounding::HalfUp) => u.roundings += 1,
                (true, Scalar::Fixed(_), Rounding::Floor) => u.floors += 1,
                (true, Scalar::U16, _) => u.to_counts += 1,
                _ => {}
            }
            count(a, u);
        }
        ExprKind::FixedMul(a, b, p) => {
            if p.shift == 0 {
                u.exact_products += 1;
            } else {
                u.rounded_products += 1;
            }
            count(a, u);
            count(b, u);
        }
    }
}

fn stmts(s: &[Stmt], u: &mut Uses) {
    for s in s {
        match s {
            Stmt::Let(_, e) | Stmt::Assign(_, e) => count(e, u),
            Stmt::If(c, a, b) => {
                count(c, u);
                stmts(a, u);
                stmts(b, u);
            }
        }
    }
}

/// The note, Markdown paragraphs (empty for a float32 program).
pub fn readme_note(prog: &Program) -> String {
    if prog.numeric != Numeric::Fixed {
        return String::new();
    }
    let mut u = Uses::default();
    for g in &prog.step {
        stmts(&g.stmts, &mut u);
    }
    let mut rows =
        vec!["| operation in the core | uses | IQmath | bit for bit? |".to_string(), "|---|---|---|---|".to_string()];
    let mut row = |what: &str, n: usize, iq: &str, same: &str| {
        if n > 0 {
            rows.push(format!("| {what} | {n} | {iq} | {same} |"));
        }
    };
    row("`a + b`, `a - b`, comparisons, in one format", u.sums, "the same C operators on `_iqN`", "yes");
    row(
        "`c * x`, exact (the constant scaled so that the product lands in its format)",
        u.exact_products,
        "`_IQNmpyI32(c, x)`",
        "yes",
    );
    row(
        "`rip_q_shr(c * x, N)`, `rip_q_shr64`: product rounded by N bits to nearest, ties up",
        u.rounded_products,
        "`_IQNrmpy(c, x)` (adds 2^(N-1) to the 64-bit product, then shifts)",
        "yes",
    );
    row("`x < lo ? lo : (x > hi ? hi : x)`", u.clamps, "`_IQsat(x, hi, lo)`", "yes");
    row(
        "`rip_q_floor(x, s)`: to a coarser format, toward -infinity (exact comparisons)",
        u.floors,
        "`_IQtoIQN` and `_IQNtoIQ` to fewer bits (`x >> s`)",
        "yes",
    );
    row(
        "`rip_q_shr(x, s)`: to a coarser format, to nearest, ties up",
        u.roundings,
        "none: `_IQtoIQN` and `_IQNtoIQ` truncate",
        "no: portable C",
    );
    row(
        "`(uint16_t)rip_q_shr(x, N)`: to compare counts, to nearest",
        u.to_counts,
        "none: `_IQint` and `_IQNint` truncate",
        "no: portable C",
    );
    [
        "The controller core is 32-bit fixed point (`numeric = \"fixed\"`), in portable C99 on `int32_t`: \
         IQmath's `_iqN` types are `long`, the same 32 bits, but the core calls no IQmath function, so that \
         the same file builds with gcc on the host and runs in rip's simulation bit for bit. Each signal has \
         its own Q format (the comment on its line, `rip gen --explain-fixed`), where IQmath programs share \
         one `GLOBAL_Q`. The table maps what the core computes to TI's IQmath (C28x IQmath Library, SPRC087) \
         where the IQmath operation gives the same bits, and says where it does not; no right shift of a \
         negative number is left to the compiler (`rip_q_shr` and `rip_q_floor` shift in unsigned \
         arithmetic)."
            .to_string(),
        rows.join("\n"),
        "No floating-point type or operation is left in the step or the timer interrupt, so the \
         floating-point option of step 4 below does not matter for this build."
            .to_string(),
    ]
    .join("\n\n")
}
