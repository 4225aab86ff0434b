//! The PID block, positional and velocity form.
//!
//! Terms whose gain is zero are left out together with the state they would need (with kd = 0
//! there is no derivative history; with ki = 0 and no back-calculation no integrator). That is
//! exact for every finite signal; it only differs from the reference for infinite or NaN inputs,
//! which the ADC and encoder inputs cannot produce.

use super::fold::{self, abs, add, clamp, gt, lt, mul, neg, not, sub};
use super::{Cx, GroupBuilder, num};
use crate::error::CodegenError;
use crate::program::{Expr, Place, Scalar, Stmt, Value, Var};
use rip_model::ir::{AntiWindup, BlockId, BlockKind, DerivativeOn, Model, OnDisable, PidForm, PidGain, PidParams};

pub(crate) fn summary(model: &Model, b: BlockId) -> String {
    let BlockKind::Pid { enable, params: p, .. } = &model.blocks[b].kind else { unreachable!("a pid") };
    let form = match p.form {
        PidForm::Positional => "positional",
        PidForm::Velocity => "velocity",
    };
    let mut s = format!("{form} PID, kp = {}, ki = {} /s, kd = {} s", num(p.kp), num(p.ki), num(p.kd));
    if let Some(tf) = p.derivative_filter {
        s.push_str(&format!(", D filtered (Tf = {} s)", num(tf)));
    }
    if p.derivative_on == DerivativeOn::Measurement {
        s.push_str(", D on measurement");
    }
    match (p.out_min, p.out_max) {
        (None, None) => {}
        (lo, hi) => {
            let f = |v: Option<f64>, inf: &str| v.map_or(inf.to_string(), num);
            s.push_str(&format!("; out in [{}, {}]", f(lo, "-inf"), f(hi, "inf")));
            match p.anti_windup {
                AntiWindup::None => {}
                AntiWindup::Clamp => s.push_str(", clamp anti-windup"),
                AntiWindup::BackCalculation { kb } => s.push_str(&format!(", back-calculation kb = {} /s", num(kb))),
            }
        }
    }
    if let Some(en) = enable {
        let on_disable = match p.on_disable {
            OnDisable::Reset => "reset",
            OnDisable::Hold => "held",
        };
        s.push_str(&format!("; 0 while {} is off (integrator {on_disable})", model.blocks[*en].id));
    }
    let live: Vec<String> = PidGain::ALL
        .iter()
        .filter_map(|&g| {
            let l = p.live[g as usize]?;
            let unit = super::tunable::gain_unit(model, b, g, l.scale);
            Some(format!("{} = {} {unit} in [{}, {}]", g.name(), num(l.default), num(l.min), num(l.max)))
        })
        .collect();
    if !live.is_empty() {
        s.push_str(&format!("; live, as the model writes them: {}", live.join(", ")));
    }
    s
}

/// Lowers a PID; returns its output.
pub(crate) fn lower(cx: &mut Cx, g: &mut GroupBuilder) -> Result<Expr, CodegenError> {
    let b = g.block;
    let BlockKind::Pid { input, measurement, enable, params } = cx.model.blocks[b].kind.clone() else {
        unreachable!("a pid")
    };
    let e = cx.input(g, input);
    let ds = match params.derivative_on {
        DerivativeOn::Error => e.clone(),
        DerivativeOn::Measurement => {
            let m = measurement.ok_or_else(|| cx.error(b, "derivative on measurement needs `measurement`"))?;
            let m = cx.input(g, m);
            cx.temp(g, "ds", neg(m))
        }
    };
    let en = enable.map(|en| cx.input(g, en));
    match params.form {
        PidForm::Positional => positional(cx, g, &params, e, ds, en),
        PidForm::Velocity => velocity(cx, g, &params, e, ds, en),
    }
}

fn f32_of(cx: &Cx, b: BlockId, what: &str, v: f64) -> Result<Expr, CodegenError> {
    Ok(Expr::f32(cx.f32(b, what, v)?))
}

/// The coefficient `f(g)` (`what` names it: `kp`, `ki * T`, `kd / T`): a folded constant, or for a
/// live gain the value in use times `f(1)`, the unit's scale folded in.
fn coef(
    cx: &mut Cx,
    b: BlockId,
    p: &PidParams,
    g: PidGain,
    what: &str,
    f: impl Fn(f64) -> f64,
) -> Result<Expr, CodegenError> {
    match &p.live[g as usize] {
        Some(l) => super::tunable::gain(cx, b, g, l, f(1.0), what),
        None => f32_of(cx, b, what, f(p.gain(g))),
    }
}

fn limits(cx: &Cx, b: BlockId, p: &PidParams) -> Result<(Option<f32>, Option<f32>), CodegenError> {
    let lo = p.out_min.map(|v| cx.f32(b, "out_min", v)).transpose()?;
    let hi = p.out_max.map(|v| cx.f32(b, "out_max", v)).transpose()?;
    Ok((lo, hi))
}

fn read(p: Place, ty: Scalar) -> Expr {
    fold::read(p.var(), ty)
}

fn assign(p: Place, e: Expr) -> Stmt {
    Stmt::Assign(p, e)
}

fn bool_const(v: bool) -> Expr {
    Expr::constant(Value::Bool(v))
}

/// Sum of the present terms, left to right; 0 when none is.
fn sum(terms: impl IntoIterator<Item = Option<Expr>>) -> Expr {
    terms.into_iter().flatten().reduce(add).unwrap_or_else(|| Expr::f32(0.0))
}

/// Declares the output: `float pid = 0.0f;` before the enable test, or `pid = value` inside.
struct Out {
    local: usize,
    gated: bool,
}

impl Out {
    fn new(cx: &mut Cx, g: &mut GroupBuilder, gated: bool, reassigned: bool) -> Self {
        let local = cx.output_local(g.block, Scalar::F32, gated || reassigned);
        if gated {
            g.push(Stmt::Let(local, Expr::f32(0.0)));
        }
        Out { local, gated }
    }

    fn set(&self, body: &mut Vec<Stmt>, v: Expr) {
        body.push(if self.gated { assign(Place::Local(self.local), v) } else { Stmt::Let(self.local, v) });
    }

    fn expr(&self) -> Expr {
        fold::read(Var::Local(self.local), Scalar::F32)
    }
}

/// Wraps the enabled body in `if (enable) { … } else { … }` when there is an enable.
fn gate(g: &mut GroupBuilder, en: Option<Expr>, enabled: Vec<Stmt>, disabled: Vec<Stmt>) {
    match en {
        Some(en) => g.push(Stmt::If(en, enabled, disabled)),
        None => g.stmts.extend(enabled),
    }
}

fn positional(
    cx: &mut Cx,
    g: &mut GroupBuilder,
    p: &PidParams,
    e: Expr,
    ds: Expr,
    en: Option<Expr>,
) -> Result<Expr, CodegenError> {
    let b = g.block;
    let t = p.sample_time;
    let (lo, hi) = limits(cx, b, p)?;
    let limited = lo.is_some() || hi.is_some();
    let anti_windup = if limited { p.anti_windup } else { AntiWindup::None };
    let back_calc = match anti_windup {
        AntiWindup::BackCalculation { kb } if kb != 0.0 => Some(kb),
        _ => None,
    };
    let has_i = p.has(PidGain::Ki) || back_calc.is_some();
    let has_d = p.has(PidGain::Kd);
    let filter = p.derivative_filter.filter(|_| has_d);
    let clamp_aw = anti_windup == AntiWindup::Clamp && p.has(PidGain::Ki);

    let integ = has_i.then(|| cx.state(b, "integ", Scalar::F32, Value::F32(0.0), "integral term I".into()));
    let dprev =
        has_d.then(|| cx.state(b, "dprev", Scalar::F32, Value::F32(0.0), "derivative input one step back".into()));
    let dfilt = filter.map(|_| cx.state(b, "dfilt", Scalar::F32, Value::F32(0.0), "filtered derivative term D".into()));
    let primed = (has_d && p.bumpless).then(|| {
        cx.state(b, "primed", Scalar::Bool, Value::Bool(false), "derivative history valid (bumpless start)".into())
    });

    // The coefficients first, so that live gains sit in the parameter block as kp, ki, kd.
    let kp_c = p.has(PidGain::Kp).then(|| coef(cx, b, p, PidGain::Kp, "kp", |k| k)).transpose()?;
    let ki_c = p.has(PidGain::Ki).then(|| coef(cx, b, p, PidGain::Ki, "ki * T", |k| k * t)).transpose()?;
    let kd_c = has_d.then(|| coef(cx, b, p, PidGain::Kd, "kd / T", |k| k / t)).transpose()?;
    let out = Out::new(cx, g, en.is_some(), false);
    let mut on = Vec::new();
    let mut sub_g = GroupBuilder { block: b, summary: String::new(), folded: vec![], stmts: vec![] };
    if let (Some(dprev), Some(primed)) = (dprev, primed) {
        on.push(Stmt::If(
            not(read(primed, Scalar::Bool)),
            vec![assign(dprev, ds.clone()), assign(primed, bool_const(true))],
            vec![],
        ));
    }
    let prop = kp_c.map(|kp| cx.temp(&mut sub_g, "p", mul(kp, e.clone())));
    let deriv = match (dprev, kd_c) {
        (Some(dprev), Some(kd_t)) => {
            let raw = mul(kd_t, sub(ds.clone(), read(dprev, Scalar::F32)));
            match (filter, dfilt) {
                (Some(tf), Some(dfilt)) => {
                    let raw = cx.temp(&mut sub_g, "draw", raw);
                    let a = f32_of(cx, b, "T / (Tf + T)", t / (tf + t))?;
                    let prev = read(dfilt, Scalar::F32);
                    Some(cx.temp(&mut sub_g, "d", add(prev.clone(), mul(a, sub(raw, prev)))))
                }
                _ => Some(cx.temp(&mut sub_g, "d", raw)),
            }
        }
        _ => None,
    };
    let inc = ki_c.map(|ki_t| cx.temp(&mut sub_g, "inc", mul(ki_t, e.clone())));
    let i_now = integ.map(|i| read(i, Scalar::F32));
    let i_part = match (&i_now, &inc) {
        (Some(i), Some(inc)) => Some(add(i.clone(), inc.clone())),
        (Some(i), None) => Some(i.clone()),
        (None, _) => None,
    };
    let unsat = sum([prop.clone(), i_part, deriv.clone()]);
    let mut tail = Vec::new();
    if limited {
        let unsat = cx.temp(&mut sub_g, "unsat", unsat);
        out.set(&mut sub_g.stmts, clamp(unsat.clone(), lo, hi));
        let u = out.expr();
        match (integ, anti_windup) {
            (Some(integ), AntiWindup::Clamp) if clamp_aw => {
                // Integrating stops at the limit, so I never leaves [lo − |P| − |D|, hi + |P| + |D|]
                // (it only grows to u − P − D with u inside the limits): the fixed-point pass
                // holds it there, where interval arithmetic alone cannot see it.
                if let (Place::State(state), Some(lo), Some(hi)) = (integ, lo, hi) {
                    cx.prog.state_bounds.push(crate::program::StateBound {
                        state,
                        lo: f64::from(lo),
                        hi: f64::from(hi),
                        slack: [prop.clone(), deriv.clone()].into_iter().flatten().collect(),
                        why: "clamp anti-windup: I stays within the output limits widened by |P| + |D|".into(),
                    });
                }
                // Saturated, and integrating pushes further in: integrate only up to the limit,
                // and never back past where the integral was.
                let inc = inc.clone().expect("clamp anti-windup with ki != 0 has an increment");
                let excess = cx.temp(&mut sub_g, "excess", sub(unsat.clone(), u.clone()));
                let partial = Stmt::If(
                    lt(abs(excess.clone()), abs(inc.clone())),
                    vec![assign(integ, add(read(integ, Scalar::F32), sub(inc.clone(), excess.clone())))],
                    vec![],
                );
                tail.push(Stmt::If(
                    gt(mul(excess, inc.clone()), Expr::f32(0.0)),
                    vec![partial],
                    vec![assign(integ, add(read(integ, Scalar::F32), inc))],
                ));
            }
            (Some(integ), AntiWindup::BackCalculation { kb }) => {
                let kb_t = f32_of(cx, b, "kb * T", kb * t)?;
                let grown = match &inc {
                    Some(inc) => add(read(integ, Scalar::F32), inc.clone()),
                    None => read(integ, Scalar::F32),
                };
                tail.push(assign(integ, add(grown, mul(kb_t, sub(u, unsat)))));
            }
            (Some(integ), _) => {
                if let Some(inc) = &inc {
                    tail.push(assign(integ, add(read(integ, Scalar::F32), inc.clone())));
                }
            }
            (None, _) => {}
        }
    } else {
        out.set(&mut sub_g.stmts, unsat);
        if let (Some(integ), Some(inc)) = (integ, &inc) {
            tail.push(assign(integ, add(read(integ, Scalar::F32), inc.clone())));
        }
    }
    on.extend(sub_g.stmts);
    on.extend(tail);
    if let Some(dprev) = dprev {
        on.push(assign(dprev, ds.clone()));
    }
    if let (Some(dfilt), Some(d)) = (dfilt, &deriv) {
        on.push(assign(dfilt, d.clone()));
    }
    g.folded.extend(sub_g.folded);

    let mut off = Vec::new();
    if let (Some(integ), OnDisable::Reset) = (integ, p.on_disable) {
        off.push(assign(integ, Expr::f32(0.0)));
    }
    if let Some(dfilt) = dfilt {
        off.push(assign(dfilt, Expr::f32(0.0)));
    }
    if let Some(primed) = primed {
        off.push(assign(primed, bool_const(false)));
    }
    if let Some(dprev) = dprev {
        off.push(assign(dprev, ds));
    }
    gate(g, en, on, off);
    Ok(out.expr())
}

fn velocity(
    cx: &mut Cx,
    g: &mut GroupBuilder,
    p: &PidParams,
    e: Expr,
    ds: Expr,
    en: Option<Expr>,
) -> Result<Expr, CodegenError> {
    let b = g.block;
    let t = p.sample_time;
    let (lo, hi) = limits(cx, b, p)?;
    let has_p = p.has(PidGain::Kp);
    let has_d = p.has(PidGain::Kd);
    let uprev = cx.state(b, "uprev", Scalar::F32, Value::F32(0.0), "previous output u[k-1]".into());
    let d1 = has_d.then(|| cx.state(b, "d1", Scalar::F32, Value::F32(0.0), "derivative input one step back".into()));
    let d2 = has_d.then(|| cx.state(b, "d2", Scalar::F32, Value::F32(0.0), "derivative input two steps back".into()));
    // With the derivative on the error, e[k-1] is d1: one field serves both.
    let e1 = match (has_p, d1, p.derivative_on) {
        (false, _, _) => None,
        (true, Some(d1), DerivativeOn::Error) => Some(d1),
        (true, _, _) => Some(cx.state(b, "e1", Scalar::F32, Value::F32(0.0), "error one step back".into())),
    };
    let separate_e1 = e1.is_some() && e1 != d1;
    let primed = (p.bumpless && (e1.is_some() || d1.is_some()))
        .then(|| cx.state(b, "primed", Scalar::Bool, Value::Bool(false), "histories valid (bumpless start)".into()));
    let shift = |body: &mut Vec<Stmt>| {
        if separate_e1 {
            body.push(assign(e1.expect("e1"), e.clone()));
        }
        if let (Some(d1), Some(d2)) = (d1, d2) {
            body.push(assign(d2, read(d1, Scalar::F32)));
            body.push(assign(d1, ds.clone()));
        }
    };

    let kp_c = has_p.then(|| coef(cx, b, p, PidGain::Kp, "kp", |k| k)).transpose()?;
    let ki_c = p.has(PidGain::Ki).then(|| coef(cx, b, p, PidGain::Ki, "ki * T", |k| k * t)).transpose()?;
    let kd_c = has_d.then(|| coef(cx, b, p, PidGain::Kd, "kd / T", |k| k / t)).transpose()?;
    let out = Out::new(cx, g, en.is_some(), false);
    let mut sub_g = GroupBuilder { block: b, summary: String::new(), folded: vec![], stmts: vec![] };
    if let Some(primed) = primed {
        let mut prime = Vec::new();
        if separate_e1 {
            prime.push(assign(e1.expect("e1"), e.clone()));
        }
        if let (Some(d1), Some(d2)) = (d1, d2) {
            prime.push(assign(d1, ds.clone()));
            prime.push(assign(d2, ds.clone()));
        }
        prime.push(assign(primed, bool_const(true)));
        sub_g.stmts.push(Stmt::If(not(read(primed, Scalar::Bool)), prime, vec![]));
    }
    let dp = match (e1, kp_c) {
        (Some(e1), Some(kp)) => Some(mul(kp, sub(e.clone(), read(e1, Scalar::F32)))),
        _ => None,
    };
    let di = ki_c.map(|k| mul(k, e.clone()));
    let dd = match (d1, d2, kd_c) {
        (Some(d1), Some(d2), Some(kd_t)) => {
            let curv = add(sub(ds.clone(), mul(Expr::f32(2.0), read(d1, Scalar::F32))), read(d2, Scalar::F32));
            Some(mul(kd_t, curv))
        }
        _ => None,
    };
    let du = cx.temp(&mut sub_g, "du", sum([dp, di, dd]));
    let unsat = cx.temp(&mut sub_g, "unsat", add(read(uprev, Scalar::F32), du));
    out.set(&mut sub_g.stmts, clamp(unsat, lo, hi));
    sub_g.stmts.push(assign(uprev, out.expr()));
    shift(&mut sub_g.stmts);
    g.folded.extend(sub_g.folded);
    let on = sub_g.stmts;

    let mut off = Vec::new();
    if p.on_disable == OnDisable::Reset {
        off.push(assign(uprev, Expr::f32(0.0)));
    }
    if let Some(primed) = primed {
        off.push(assign(primed, bool_const(false)));
    }
    shift(&mut off);
    gate(g, en, on, off);
    Ok(out.expr())
}
