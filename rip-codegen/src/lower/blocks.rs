//! Sensors and the stateless and simple stateful blocks.

use super::fold::{self, abs, add, clamp, gt, le, lt, mul, neg, not, select, sub};
use super::{Cx, GroupBuilder, num};
use crate::error::CodegenError;
use crate::program::{Expr, Field, Rounding, Scalar, SensorInput, Stmt, Value, Var};
use rip_model::ir::{BlockId, BlockKind, Model, Rearm};

/// The comment line above a block's group.
pub(crate) fn summary(model: &Model, b: BlockId) -> String {
    let id = |i: BlockId| model.blocks[i].id.clone();
    match &model.blocks[b].kind {
        BlockKind::Adc { channel, bits } => {
            format!("{channel}, {bits}-bit: counts limited to 0..{}", (1u64 << bits) - 1)
        }
        BlockKind::Encoder { channel, counts_per_rev } => {
            format!("{channel}: signed count, {counts_per_rev} counts/rev")
        }
        BlockKind::Constant { value, tunable: None } => format!("y = {}", num(*value)),
        BlockKind::Constant { value, tunable: Some(t) } => {
            let from = match t.calibration {
                Some(c) => format!(", set at power-up to the mean of {} readings of {}", c.samples, id(c.source)),
                None => String::new(),
            };
            format!(
                "y = the parameter block's value, used only within [{}, {}]; default {}{from}",
                num(t.min),
                num(t.max),
                num(*value)
            )
        }
        BlockKind::Sum { terms } => {
            let mut s = String::from("y = ");
            for (i, t) in terms.iter().enumerate() {
                match (i, t.negate) {
                    (0, true) => s.push('-'),
                    (0, false) => {}
                    (_, true) => s.push_str(" - "),
                    (_, false) => s.push_str(" + "),
                }
                s.push_str(&id(t.source));
            }
            s
        }
        BlockKind::Gain { input, k } => format!("y = {} * {}", num(*k), id(*input)),
        BlockKind::Saturation { input, min, max } => {
            format!("y = {} limited to [{}, {}]", id(*input), num(*min), num(*max))
        }
        BlockKind::Deadzone { input, start, end } => {
            format!("y = {} with the band [{}, {}] removed", id(*input), num(*start), num(*end))
        }
        BlockKind::ToleranceGate { input, limit, center, rearm, hysteresis } => {
            let again = match rearm {
                Rearm::Auto if *hysteresis > 0.0 => format!("re-arms inside +/-{}", num(limit - hysteresis)),
                Rearm::Auto => "re-arms when back inside".to_string(),
                Rearm::Latch => "latches until reset".to_string(),
            };
            let centre = if *center == 0.0 { String::new() } else { format!(" - {}", num(*center)) };
            format!("armed while |{}{centre}| <= {}; {again}", id(*input), num(*limit))
        }
        BlockKind::Pid { .. } => super::pid::summary(model, b),
        BlockKind::Lowpass { input, time_constant, .. } => {
            format!("y += a * ({} - y), a = 1 - exp(-T/tau), tau = {} s", id(*input), num(*time_constant))
        }
        BlockKind::UnitDelay { input, .. } => format!("y = {} one period ago", id(*input)),
        BlockKind::StateFeedback { inputs, gains } => {
            let terms: Vec<String> = inputs.iter().zip(gains).map(|(x, g)| format!("{}*{}", num(*g), id(*x))).collect();
            format!("y = -({})", terms.join(" + "))
        }
        BlockKind::HBridge { .. } => super::bridge::summary(model, b),
    }
}

/// `adc` and `encoder`: an input field, converted to float.
pub(crate) fn sensor(cx: &mut Cx, g: &mut GroupBuilder) -> Result<Expr, CodegenError> {
    let b = g.block;
    let blk = &cx.model.blocks[b];
    let origin = cx.origin(b);
    let (channel, ty, bits, doc) = match &blk.kind {
        BlockKind::Adc { channel, bits } => {
            let doc = format!("{channel}: raw ADC counts, right-justified, 0..{}", (1u64 << bits) - 1);
            (channel.clone(), Scalar::U16, Some(*bits), doc)
        }
        BlockKind::Encoder { channel, counts_per_rev } => {
            let doc = format!("{channel}: signed encoder count since reset ({counts_per_rev} counts/rev)");
            (channel.clone(), Scalar::I32, None, doc)
        }
        _ => unreachable!("sensor() is called for adc and encoder blocks"),
    };
    cx.prog.inputs.push(Field { name: blk.id.clone(), ty, doc, origin: origin.clone(), init: None });
    let field = cx.prog.inputs.len() - 1;
    cx.prog.sensors.push(SensorInput { origin, channel, adc_bits: bits, field });
    let raw = fold::read(Var::Input(field), ty);
    let counts = match bits {
        Some(bits) if bits < 16 => {
            let full = Expr::constant(Value::U16(((1u32 << bits) - 1) as u16));
            select(gt(raw.clone(), full.clone()), full, raw)
        }
        _ => raw,
    };
    let ty = if cx.ints.int[b] { Scalar::I32 } else { Scalar::F32 };
    Ok(fold::convert(counts, ty, Rounding::Exact))
}

/// The pure blocks and the simple stateful ones. Returns the block's output.
pub(crate) fn lower(cx: &mut Cx, g: &mut GroupBuilder) -> Result<Option<Expr>, CodegenError> {
    let b = g.block;
    let kind = cx.model.blocks[b].kind.clone();
    let out = match kind {
        BlockKind::Constant { value, tunable: None } => Expr::f32(cx.f32(b, "value", value)?),
        BlockKind::Constant { value, tunable: Some(t) } => super::tunable::value(cx, b, value, &t)?,
        BlockKind::Sum { terms } if cx.ints.int[b] => {
            let first = cx.input_int(g, terms[0].source);
            let mut y = if terms[0].negate { neg(first) } else { first };
            for t in &terms[1..] {
                let v = cx.input_int(g, t.source);
                y = if t.negate { sub(y, v) } else { add(y, v) };
            }
            // A sum of constants is a constant, which readers see as a float.
            match y.as_const() {
                Some(Value::I32(n)) => Expr::f32(n as f32),
                _ => y,
            }
        }
        BlockKind::Sum { terms } => {
            let first = cx.input(g, terms[0].source);
            let mut y = if terms[0].negate { neg(first) } else { first };
            for t in &terms[1..] {
                let v = cx.input(g, t.source);
                y = if t.negate { sub(y, v) } else { add(y, v) };
            }
            y
        }
        BlockKind::Gain { input, k } => {
            let k = Expr::f32(cx.f32(b, "k", k)?);
            mul(k, cx.input(g, input))
        }
        BlockKind::Saturation { input, min, max } => {
            let u = cx.input(g, input);
            clamp(u, Some(cx.f32(b, "min", min)?), Some(cx.f32(b, "max", max)?))
        }
        BlockKind::Deadzone { input, start, end } => {
            let u = cx.input(g, input);
            let (s, e) = (Expr::f32(cx.f32(b, "start", start)?), Expr::f32(cx.f32(b, "end", end)?));
            select(
                gt(u.clone(), e.clone()),
                sub(u.clone(), e),
                select(lt(u.clone(), s.clone()), sub(u, s), Expr::f32(0.0)),
            )
        }
        BlockKind::ToleranceGate { input, limit, center, rearm, hysteresis } => {
            let int = cx.ints.gate[b];
            // The gate's constants, in i32 when it compares integers (they are integral then).
            let konst = |cx: &Cx, what: &str, v: f64| -> Result<Expr, CodegenError> {
                Ok(if int { Expr::constant(Value::I32(v as i32)) } else { Expr::f32(cx.f32(b, what, v)?) })
            };
            let u = if int { cx.input_int(g, input) } else { cx.input(g, input) };
            let c = konst(cx, "center", center)?;
            let e = cx.temp(g, "e", sub(u, c));
            let m = cx.temp(g, "m", abs(e));
            let tripped =
                cx.state(b, "tripped", Scalar::Bool, Value::Bool(false), "outside the band; the drive is off".into());
            let was = fold::read(tripped.var(), Scalar::Bool);
            let limit_f64 = limit;
            let limit = konst(cx, "limit", limit)?;
            // `!(m <= limit)` also trips on NaN: a broken sensor never arms the drive.
            let trip = vec![Stmt::Assign(tripped, not(le(m.clone(), limit)))];
            let rearm_stmts = match rearm {
                Rearm::Auto => {
                    let inside = konst(cx, "limit - hysteresis", limit_f64 - hysteresis)?;
                    vec![Stmt::If(
                        lt(m, inside),
                        vec![Stmt::Assign(tripped, Expr::constant(Value::Bool(false)))],
                        vec![],
                    )]
                }
                Rearm::Latch => vec![],
            };
            g.push(Stmt::If(not(was.clone()), trip, rearm_stmts));
            not(was)
        }
        BlockKind::Lowpass { input, time_constant, initial } => {
            let a = 1.0 - (-cx.model.period / time_constant).exp();
            let a = Expr::f32(cx.f32(b, "a", a)?);
            let y = cx.state(b, "", Scalar::F32, Value::F32(cx.f32(b, "initial", initial)?), "previous output".into());
            let prev = fold::read(y.var(), Scalar::F32);
            let u = cx.input(g, input);
            let out = cx.let_output(g, Scalar::F32, add(prev.clone(), mul(a, sub(u, prev))), false);
            g.push(Stmt::Assign(y, out.clone()));
            out
        }
        BlockKind::UnitDelay { initial, input } => {
            let src = cx.model.blocks[input].id.clone();
            let init = Value::F32(cx.f32(b, "initial", initial)?);
            let place = cx.state(b, "", Scalar::F32, init, format!("{src} one period ago"));
            cx.delay_places[b] = Some(place);
            fold::read(place.var(), Scalar::F32)
        }
        BlockKind::StateFeedback { inputs, gains } => {
            let mut acc = mul(Expr::f32(cx.f32(b, "gains[0]", gains[0])?), cx.input(g, inputs[0]));
            for (i, (x, k)) in inputs.iter().zip(&gains).enumerate().skip(1) {
                let k = Expr::f32(cx.f32(b, &format!("gains[{i}]"), *k)?);
                acc = add(acc, mul(k, cx.input(g, *x)));
            }
            neg(acc)
        }
        _ => unreachable!("sensors, pid and hbridge are lowered elsewhere"),
    };
    Ok(Some(out))
}
