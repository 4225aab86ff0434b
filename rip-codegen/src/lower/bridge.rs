//! The H-bridge driver (sign-magnitude, the paper's Table I).

use super::fold::{self, abs, and, convert, gt, lt, mul, select};
use super::{Cx, GroupBuilder, num};
use crate::error::CodegenError;
use crate::program::{BridgeOutput, Expr, Place, Rounding, Scalar, Stmt, Value, Var};
use rip_model::ir::{BlockId, BlockKind, Model};

pub(crate) fn summary(model: &Model, b: BlockId) -> String {
    let BlockKind::HBridge { input, enable, params: p } = &model.blocks[b].kind else { unreachable!("an hbridge") };
    let u = &model.blocks[*input].id;
    let span = p.max_duty - p.min_duty;
    let duty = if p.min_duty == 0.0 {
        format!("{}*min(|{u}|, 1)", num(span))
    } else {
        format!("{} + {}*min(|{u}|, 1)", num(p.min_duty), num(span))
    };
    let when = match enable {
        Some(en) => format!("{} and |{u}| > {}", model.blocks[*en].id, num(p.deadband)),
        None => format!("|{u}| > {}", num(p.deadband)),
    };
    format!(
        "sign-magnitude: duty {duty} on {} while {when}, else off; {} = ({u} > 0), {} = ({u} < 0)",
        p.pin_enable, p.pin_a, p.pin_b
    )
}

/// Lowers a bridge into its output fields.
pub(crate) fn lower(cx: &mut Cx, g: &mut GroupBuilder) -> Result<(), CodegenError> {
    let b = g.block;
    let BlockKind::HBridge { input, enable, params: p } = cx.model.blocks[b].kind.clone() else {
        unreachable!("an hbridge")
    };
    if !(0.0 <= p.min_duty && p.min_duty <= p.max_duty && p.max_duty <= 1.0) {
        return Err(cx.error(b, "duties must satisfy 0 <= min_duty <= max_duty <= 100 %"));
    }
    let id = cx.model.blocks[b].id.clone();
    let period = cx.target.pwm_period(p.pwm_frequency).map_err(|m| cx.error(b, m))?;
    let period_doc = format!("{id}: PWM period in timer counts; {}", period.doc);
    let param = cx.param(
        b,
        format!("{}_PWM_PERIOD", id.to_uppercase()),
        Value::U16(period.counts),
        period_doc,
        period.overridable,
    );
    let pname = format!("{}_{}_PWM_PERIOD", cx.model.name.to_uppercase(), id.to_uppercase());
    let duty_f =
        cx.output_field(b, "duty", Scalar::U16, format!("duty on {} as compare counts, 0..{pname}", p.pin_enable));
    let a_f = cx.output_field(b, "a", Scalar::Bool, format!("{}: drive forward", p.pin_a));
    let b_f = cx.output_field(b, "b", Scalar::Bool, format!("{}: drive reverse", p.pin_b));
    cx.prog.bridges.push(BridgeOutput {
        origin: cx.origin(b),
        pin_a: p.pin_a.clone(),
        pin_b: p.pin_b.clone(),
        pin_enable: p.pin_enable.clone(),
        pwm_frequency: p.pwm_frequency,
        duty: duty_f,
        a: a_f,
        b: b_f,
        period: param,
    });

    let u = cx.input(g, input);
    let en = enable.map(|e| cx.input(g, e)).unwrap_or_else(|| Expr::constant(Value::Bool(true)));
    let m = cx.temp(g, "m", abs(u.clone()));
    let deadband = Expr::f32(cx.f32(b, "deadband", p.deadband)?);
    // `m > deadband` is false for NaN: a broken command never drives the motor.
    let on = and(en, gt(m.clone(), deadband));

    let mut drive = GroupBuilder { block: b, summary: String::new(), folded: vec![], stmts: vec![] };
    let limited = select(lt(m.clone(), Expr::f32(1.0)), m, Expr::f32(1.0));
    let span = mul(Expr::f32(cx.f32(b, "max_duty - min_duty", p.max_duty - p.min_duty)?), limited);
    // With min_duty = 0 the sum would add 0 to a positive number: leave it out.
    let duty = if p.min_duty == 0.0 { span } else { fold::add(Expr::f32(cx.f32(b, "min_duty", p.min_duty)?), span) };
    let duty = cx.temp(&mut drive, "duty", duty);
    let counts = convert(fold::read(Var::Param(param), Scalar::U16), Scalar::F32, Rounding::Exact);
    let compare = convert(mul(duty, counts), Scalar::U16, Rounding::NearestNonNegative);
    drive.stmts.push(Stmt::Assign(Place::Output(duty_f), compare));
    drive.stmts.push(Stmt::Assign(Place::Output(a_f), gt(u.clone(), Expr::f32(0.0))));
    drive.stmts.push(Stmt::Assign(Place::Output(b_f), lt(u, Expr::f32(0.0))));
    let off = vec![
        Stmt::Assign(Place::Output(duty_f), Expr::constant(Value::U16(0))),
        Stmt::Assign(Place::Output(a_f), Expr::constant(Value::Bool(false))),
        Stmt::Assign(Place::Output(b_f), Expr::constant(Value::Bool(false))),
    ];
    g.folded.extend(drive.folded);
    match on.as_const() {
        Some(Value::Bool(true)) => g.stmts.extend(drive.stmts),
        Some(_) => g.stmts.extend(off),
        None => g.push(Stmt::If(on, drive.stmts, off)),
    }
    Ok(())
}
