//! Printing expressions and statements as C99.
//!
//! Parentheses follow C's precedence, plus the ones a reader (and gcc's `-Wparentheses`) wants:
//! `&&` inside `||`, a nested `?:` in either arm, a negative literal on the right of an operator.

use crate::program::{BinaryOp, Expr, ExprKind, Place, Program, Rounding, Scalar, Stmt, UnaryOp, Value, Var};
use std::fmt::Write;

/// C's name for a scalar type.
pub fn c_type(t: Scalar) -> &'static str {
    match t {
        Scalar::F32 => "float",
        Scalar::Bool => "bool",
        Scalar::U16 => "uint16_t",
        Scalar::I32 | Scalar::Fixed(_) => "int32_t",
    }
}

/// A C literal.
pub fn c_value(v: Value) -> String {
    match v {
        // `{:?}` prints the shortest decimal that reads back as the same f32, and always with a
        // `.` or an exponent, so the `f` suffix makes a float literal.
        Value::F32(x) => format!("{x:?}f"),
        Value::Bool(b) => (if b { "true" } else { "false" }).to_string(),
        Value::U16(n) => format!("{n}u"),
        Value::I32(n) | Value::Fixed(n, _) => format!("INT32_C({n})"),
    }
}

/// `x` divided by `2^s` with rip's rounding, or `x` itself for `s = 0`.
fn shr_text(x: &str, s: u8) -> String {
    if s == 0 { x.to_string() } else { format!("rip_q_shr({x}, {s}u)") }
}

/// `/* Q12.19 in [-2047, 2048] */`, and how the range is held ([`crate::backend::fixed_format`]).
pub fn fixed_note(c: &crate::program::FixedChoice) -> String {
    format!("/* {} */", crate::backend::fixed_format(c))
}

/// The fixed-point helpers a program uses, as C (empty for a float program).
///
/// C99 leaves `>>` of a negative number implementation-defined, so each helper moves its operand
/// into the unsigned range by adding 2^31 (2^63), shifts there, and takes 2^(31-s) off again:
/// one shift by a constant, which a compiler turns into byte moves where it can (the AVR shifts
/// one bit per instruction).
pub fn helpers(prog: &Program) -> String {
    let (floor, narrow, wide) = crate::backend::fixed_helpers(prog);
    let mut s = String::new();
    if floor {
        s.push_str(concat!(
            "\n/* x / 2^s rounded toward -infinity, 1 <= s <= 31: (x + 2^31) / 2^s in unsigned\n",
            " * arithmetic, minus 2^(31-s). */\n",
            "static inline int32_t rip_q_floor(int32_t x, unsigned s)\n{\n",
            "    return (int32_t)(((uint32_t)x + UINT32_C(0x80000000)) >> s) - (int32_t)(UINT32_C(0x80000000) >> s);\n}\n",
        ));
    }
    if narrow {
        s.push_str(concat!(
            "\n/* rip's fixed-point rounding: x / 2^s to nearest, ties toward +infinity, 1 <= s <= 31:\n",
            " * (x + 2^31 + 2^(s-1)) / 2^s in unsigned arithmetic, minus 2^(31-s). rip's range analysis\n",
            " * proves x + 2^(s-1) < 2^31 at every use, so the sum does not wrap. */\n",
            "static inline int32_t rip_q_shr(int32_t x, unsigned s)\n{\n",
            "    const uint32_t half = UINT32_C(1) << (s - 1u);\n",
            "    return (int32_t)(((uint32_t)x + (UINT32_C(0x80000000) + half)) >> s) - (int32_t)(UINT32_C(0x80000000) >> s);\n}\n",
        ));
    }
    if wide {
        s.push_str(concat!(
            "\n/* The same for a 64-bit product (|x| < 2^62), whose rounded quotient fits 32 bits (rip's\n",
            " * range analysis). */\n",
            "static inline int32_t rip_q_shr64(int64_t x, unsigned s)\n{\n",
            "    const uint64_t half = UINT64_C(1) << (s - 1u);\n",
            "    return (int32_t)((int64_t)(((uint64_t)x + (UINT64_C(0x8000000000000000) + half)) >> s) -\n",
            "                     (int64_t)(UINT64_C(0x8000000000000000) >> s));\n}\n",
        ));
    }
    s
}

const PRIMARY: u8 = 16;
const UNARY: u8 = 14;

/// Prints a program's expressions and statements.
pub struct Printer<'a> {
    prog: &'a Program,
    /// `PAPER_RIP_`: the prefix of public macros.
    macro_prefix: String,
}

impl<'a> Printer<'a> {
    /// A printer for `prog`.
    pub fn new(prog: &'a Program) -> Self {
        Printer { prog, macro_prefix: format!("{}_", prog.name.to_uppercase()) }
    }

    /// The C name of a parameter macro.
    pub fn param_name(&self, name: &str) -> String {
        format!("{}{name}", self.macro_prefix)
    }

    fn var(&self, v: Var) -> String {
        match v {
            Var::Input(i) => format!("in->{}", self.prog.inputs[i].name),
            Var::State(i) => format!("state->{}", self.prog.state[i].name),
            Var::Output(i) => format!("out->{}", self.prog.outputs[i].name),
            Var::Local(i) => self.prog.locals[i].name.clone(),
            Var::Param(i) => self.param_name(&self.prog.params[i].name),
        }
    }

    fn place(&self, p: Place) -> String {
        self.var(p.var())
    }

    /// `e` as C.
    pub fn expr(&self, e: &Expr) -> String {
        self.print(e).0
    }

    /// The text of `e` and its precedence.
    fn print(&self, e: &Expr) -> (String, u8) {
        match &e.kind {
            ExprKind::Const(v) => {
                let s = c_value(*v);
                let prec = if s.starts_with('-') { UNARY } else { PRIMARY };
                (s, prec)
            }
            ExprKind::Read(v) => (self.var(*v), PRIMARY),
            ExprKind::Unary(op, a) => {
                let (s, p) = self.print(a);
                let s = if p < UNARY || s.starts_with('-') || s.starts_with('!') { format!("({s})") } else { s };
                let op = match op {
                    UnaryOp::Neg => "-",
                    UnaryOp::Not => "!",
                };
                (format!("{op}{s}"), UNARY)
            }
            ExprKind::Binary(op, a, b) => {
                let (text, prec, left, right) = match op {
                    BinaryOp::Mul => ("*", 13, 13, 14),
                    BinaryOp::Div => ("/", 13, 13, 14),
                    BinaryOp::Add => ("+", 12, 12, 13),
                    BinaryOp::Sub => ("-", 12, 12, 13),
                    BinaryOp::Lt => ("<", 10, 11, 11),
                    BinaryOp::Le => ("<=", 10, 11, 11),
                    BinaryOp::Gt => (">", 10, 11, 11),
                    BinaryOp::Ge => (">=", 10, 11, 11),
                    BinaryOp::And => ("&&", 5, 5, 6),
                    BinaryOp::Or => ("||", 4, 6, 6),
                };
                let l = self.operand(a, left);
                let mut r = self.operand(b, right);
                if r.starts_with('-') {
                    r = format!("({r})");
                }
                (format!("{l} {text} {r}"), prec)
            }
            ExprKind::Select(c, t, f) => {
                let c = self.operand(c, 4);
                let t = self.operand(t, 4);
                let f = self.operand(f, 4);
                (format!("{c} ? {t} : {f}"), 3)
            }
            ExprKind::Convert(a, rounding) => match (a.ty, e.ty) {
                (Scalar::Fixed(from), Scalar::Fixed(to)) if to.frac >= from.frac => {
                    (format!("{} * INT32_C({})", self.operand(a, 13), 1u32 << (to.frac - from.frac)), 13)
                }
                (Scalar::Fixed(from), Scalar::Fixed(to)) => {
                    let f = if *rounding == Rounding::Floor { "rip_q_floor" } else { "rip_q_shr" };
                    (format!("{f}({}, {}u)", self.expr(a), from.frac - to.frac), PRIMARY)
                }
                (Scalar::Fixed(from), ty) => (format!("({}){}", c_type(ty), shr_text(&self.expr(a), from.frac)), UNARY),
                (from, Scalar::Fixed(to)) => {
                    let cast = if from == Scalar::I32 {
                        self.operand(a, UNARY)
                    } else {
                        format!("(int32_t){}", self.operand(a, UNARY))
                    };
                    if to.frac == 0 {
                        (cast, if from == Scalar::I32 { PRIMARY.min(self.print(a).1) } else { UNARY })
                    } else {
                        (format!("{cast} * INT32_C({})", 1u32 << to.frac), 13)
                    }
                }
                _ => {
                    let ty = c_type(e.ty);
                    match rounding {
                        Rounding::Exact | Rounding::HalfUp | Rounding::Floor => {
                            (format!("({ty}){}", self.operand(a, UNARY)), UNARY)
                        }
                        Rounding::NearestNonNegative => (format!("({ty})({} + 0.5f)", self.operand(a, 12)), UNARY),
                    }
                }
            },
            ExprKind::FixedMul(a, b, p) => {
                // A short signal is multiplied as `int16_t` (promoted back to the constant's or the
                // other operand's 32 bits), which tells an 8- or 16-bit chip's compiler the product
                // needs only a 16×32-bit (or 16×16-bit) multiply.
                let short = |e: &Expr, s: bool, min: u8| {
                    if s && e.as_const().is_none() && !self.is_short(e) {
                        format!("(int16_t){}", self.operand(e, UNARY))
                    } else {
                        self.operand(e, min)
                    }
                };
                let mut l = short(a, p.short[0], 13);
                let r = short(b, p.short[1], 14);
                if l.starts_with("(int16_t)") && r.starts_with("(int16_t)") {
                    // Two int16_t would multiply as `int`, 16 bits on those chips.
                    l = format!("(int32_t){l}");
                }
                match (p.wide, p.shift) {
                    (false, 0) => (format!("{l} * {r}"), 13),
                    (false, s) => (format!("rip_q_shr({l} * {r}, {s}u)"), PRIMARY),
                    (true, s) => (format!("rip_q_shr64((int64_t){} * {r}, {s}u)", self.operand(a, UNARY)), PRIMARY),
                }
            }
        }
    }

    /// Whether `e` is already an `int16_t`: a short local, read (or read as a whole number).
    fn is_short(&self, e: &Expr) -> bool {
        match &e.kind {
            ExprKind::Read(Var::Local(i)) => self.prog.locals[*i].short,
            ExprKind::Convert(a, Rounding::Exact) if matches!(e.ty, Scalar::Fixed(q) if q.frac == 0) => {
                self.is_short(a)
            }
            _ => false,
        }
    }

    /// The value stored into a short local, as an `int16_t` (the analysis proves it fits).
    fn short_value(&self, e: &Expr) -> String {
        match &e.kind {
            _ if self.is_short(e) => self.expr(e),
            ExprKind::Convert(a, _) if a.ty == Scalar::U16 && e.ty == Scalar::I32 => {
                format!("(int16_t){}", self.operand(a, UNARY))
            }
            _ => format!("(int16_t){}", self.operand(e, UNARY)),
        }
    }

    /// A line comment for a statement writing `place`: its fixed-point format and range.
    fn note(&self, place: Place) -> String {
        match self.prog.fixed.iter().find(|c| c.place == place) {
            // A local kept in an int16_t shows its 16-bit word.
            Some(c) if matches!(place, Place::Local(i) if self.prog.locals[i].short) => {
                let c = crate::program::FixedChoice { q: crate::program::Q { word: 16, ..c.q }, ..c.clone() };
                format!(" {}", fixed_note(&c))
            }
            Some(c) => format!(" {}", fixed_note(c)),
            None => String::new(),
        }
    }

    fn operand(&self, e: &Expr, min: u8) -> String {
        let (s, p) = self.print(e);
        if p < min { format!("({s})") } else { s }
    }

    /// Prints statements, one per line, each line starting with `mark` and `indent` spaces.
    pub fn stmts(&self, stmts: &[Stmt], indent: usize, mark: &str, out: &mut String) {
        let pad = " ".repeat(indent);
        for s in stmts {
            match s {
                Stmt::Let(id, value) => {
                    let local = &self.prog.locals[*id];
                    let qual = if local.mutable { "" } else { "const " };
                    let note = self.note(Place::Local(*id));
                    let (ty, value) = if local.short {
                        ("int16_t", self.short_value(value))
                    } else {
                        (c_type(local.ty), self.expr(value))
                    };
                    let _ = writeln!(out, "{mark}{pad}{qual}{ty} {} = {value};{note}", local.name);
                }
                Stmt::Assign(place, value) => {
                    let note = match place {
                        Place::State(_) => self.note(*place),
                        _ => String::new(),
                    };
                    let value = match place {
                        Place::Local(i) if self.prog.locals[*i].short => self.short_value(value),
                        _ => self.expr(value),
                    };
                    let _ = writeln!(out, "{mark}{pad}{} = {value};{note}", self.place(*place));
                }
                Stmt::If(cond, then, otherwise) => {
                    let _ = writeln!(out, "{mark}{pad}if ({}) {{", self.expr(cond));
                    self.stmts(then, indent + 4, mark, out);
                    let mut rest = otherwise;
                    loop {
                        match rest.as_slice() {
                            [] => break,
                            [Stmt::If(c, t, o)] => {
                                let _ = writeln!(out, "{mark}{pad}}} else if ({}) {{", self.expr(c));
                                self.stmts(t, indent + 4, mark, out);
                                rest = o;
                            }
                            _ => {
                                let _ = writeln!(out, "{mark}{pad}}} else {{");
                                self.stmts(rest, indent + 4, mark, out);
                                break;
                            }
                        }
                    }
                    let _ = writeln!(out, "{mark}{pad}}}");
                }
            }
        }
    }
}
