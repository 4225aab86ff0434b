//! The step program: one control period of a model, as data that backends only print.
//!
//! Lowering ([`crate::lower`]) turns the scheduled Model IR into a [`Program`]: an input struct of
//! raw sensor readings, a state struct, an output struct of actuator commands, named parameters,
//! and an ordered list of [`Group`]s, one per live block, each a list of [`Stmt`]s over a small
//! typed expression language ([`Expr`]).
//!
//! Every expression carries its [`Scalar`] type. Today the arithmetic type is always
//! [`Scalar::F32`] ([`Numeric::Float32`]); a fixed-point mode adds a `Q` variant to [`Scalar`]
//! and [`Value`] and a lowering that emits it, and each backend learns to print the new type and
//! its operators in one place, without changing how programs are walked.

use std::fmt;

/// The arithmetic of a program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Numeric {
    /// IEEE 754 single precision, no fused multiply-add.
    Float32,
}

impl fmt::Display for Numeric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Numeric::Float32 => f.write_str("float32"),
        }
    }
}

/// The type of a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scalar {
    /// IEEE 754 binary32.
    F32,
    /// A logic value.
    Bool,
    /// An unsigned 16-bit integer (ADC counts, PWM compare counts).
    U16,
    /// A signed 32-bit integer (encoder counts).
    I32,
}

impl Scalar {
    /// The zero of the type: what fields hold before anything writes them.
    pub fn zero(self) -> Value {
        match self {
            Scalar::F32 => Value::F32(0.0),
            Scalar::Bool => Value::Bool(false),
            Scalar::U16 => Value::U16(0),
            Scalar::I32 => Value::I32(0),
        }
    }
}

/// A compile-time value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A float.
    F32(f32),
    /// A logic value.
    Bool(bool),
    /// An unsigned 16-bit integer.
    U16(u16),
    /// A signed 32-bit integer.
    I32(i32),
}

impl Value {
    /// The value's type.
    pub fn scalar(&self) -> Scalar {
        match self {
            Value::F32(_) => Scalar::F32,
            Value::Bool(_) => Scalar::Bool,
            Value::U16(_) => Scalar::U16,
            Value::I32(_) => Scalar::I32,
        }
    }
}

/// Index into [`Program::inputs`].
pub type InputId = usize;
/// Index into [`Program::state`].
pub type StateId = usize;
/// Index into [`Program::outputs`].
pub type OutputId = usize;
/// Index into [`Program::locals`].
pub type LocalId = usize;
/// Index into [`Program::params`].
pub type ParamId = usize;

/// Something an expression reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// A field of the input struct.
    Input(InputId),
    /// A field of the state struct.
    State(StateId),
    /// A field of the output struct.
    Output(OutputId),
    /// A local variable of the step function.
    Local(LocalId),
    /// A named parameter.
    Param(ParamId),
}

/// Something a statement writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// A field of the state struct.
    State(StateId),
    /// A field of the output struct.
    Output(OutputId),
    /// A mutable local.
    Local(LocalId),
}

impl Place {
    /// The same location, read.
    pub fn var(self) -> Var {
        match self {
            Place::State(i) => Var::State(i),
            Place::Output(i) => Var::Output(i),
            Place::Local(i) => Var::Local(i),
        }
    }
}

/// Unary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnaryOp {
    /// Arithmetic negation.
    Neg,
    /// Logical not.
    Not,
}

/// Binary operators. Arithmetic ones take and give their operands' type; comparisons give
/// [`Scalar::Bool`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinaryOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// Logical and (short-circuit).
    And,
    /// Logical or (short-circuit).
    Or,
}

impl BinaryOp {
    /// True for the comparisons.
    pub fn is_comparison(self) -> bool {
        matches!(self, BinaryOp::Lt | BinaryOp::Le | BinaryOp::Gt | BinaryOp::Ge)
    }
}

/// How a conversion between types rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rounding {
    /// The conversion is exact or rounds to nearest as the target type does (integer → float).
    Exact,
    /// Float → integer, rounding to nearest with ties up; the operand is known to be ≥ 0 and to fit.
    NearestNonNegative,
}

/// A typed expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    /// The type of the result.
    pub ty: Scalar,
    /// What it computes.
    pub kind: ExprKind,
}

/// The forms of [`Expr`].
#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    /// A constant.
    Const(Value),
    /// A variable, field or parameter.
    Read(Var),
    /// `op a`.
    Unary(UnaryOp, Box<Expr>),
    /// `a op b`.
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    /// `cond ? then : otherwise`, evaluating only the chosen arm.
    Select(Box<Expr>, Box<Expr>, Box<Expr>),
    /// Conversion of the operand to [`Expr::ty`].
    Convert(Box<Expr>, Rounding),
}

impl Expr {
    /// A constant.
    pub fn constant(v: Value) -> Expr {
        Expr { ty: v.scalar(), kind: ExprKind::Const(v) }
    }

    /// A float constant.
    pub fn f32(v: f32) -> Expr {
        Expr::constant(Value::F32(v))
    }

    /// The constant value, if the expression is one.
    pub fn as_const(&self) -> Option<Value> {
        match self.kind {
            ExprKind::Const(v) => Some(v),
            _ => None,
        }
    }
}

/// One statement of the step (or init) function.
#[derive(Debug, Clone, PartialEq)]
pub enum Stmt {
    /// Declare a local with its first value.
    Let(LocalId, Expr),
    /// Write a field or a mutable local.
    Assign(Place, Expr),
    /// Run `then` if the condition holds, else `otherwise`.
    If(Expr, Vec<Stmt>, Vec<Stmt>),
}

/// Where a piece of the program comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// Index of the block in the model.
    pub block: usize,
    /// The block's id.
    pub id: String,
    /// The block's kind.
    pub kind: &'static str,
    /// Line of its declaration in the model file.
    pub line: usize,
    /// Its description, as written (backends sanitise it).
    pub description: Option<String>,
}

/// A field of the input, state or output struct.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// The field's name, unique within its struct and a valid identifier in every backend.
    pub name: String,
    /// Its type.
    pub ty: Scalar,
    /// What it holds, one line.
    pub doc: String,
    /// The block it belongs to.
    pub origin: Origin,
    /// Value after init (state fields).
    pub init: Option<Value>,
}

/// A local of the step function.
#[derive(Debug, Clone, PartialEq)]
pub struct Local {
    /// A name unique within the step function.
    pub name: String,
    /// Its type.
    pub ty: Scalar,
    /// Assigned again after its declaration.
    pub mutable: bool,
}

/// A named compile-time constant that users and target glue see (PWM periods, the period).
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Name without the model prefix, upper case (`MOTOR_PWM_PERIOD`).
    pub name: String,
    /// The value.
    pub value: Value,
    /// What it is and how it was derived.
    pub doc: String,
    /// The user may override it when compiling the core (a `#ifndef` guard in C).
    pub overridable: bool,
    /// The block it belongs to, if any.
    pub origin: Option<Origin>,
}

/// The statements that compute one block, with their origin for comments and the trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The block.
    pub origin: Origin,
    /// What the block computes here, one line, for the comment above the group.
    pub summary: String,
    /// Constant blocks whose values were folded into this group's expressions.
    pub folded: Vec<Origin>,
    /// The statements.
    pub stmts: Vec<Stmt>,
}

/// How a sensor reading enters the program.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorInput {
    /// The block.
    pub origin: Origin,
    /// The channel, as the target names it.
    pub channel: String,
    /// ADC resolution, or `None` for an encoder.
    pub adc_bits: Option<u32>,
    /// The input field.
    pub field: InputId,
}

/// An H-bridge's outputs, for target glue.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeOutput {
    /// The block.
    pub origin: Origin,
    /// Forward pin.
    pub pin_a: String,
    /// Reverse pin.
    pub pin_b: String,
    /// Enable/duty pin.
    pub pin_enable: String,
    /// Requested PWM frequency, Hz.
    pub pwm_frequency: f64,
    /// Compare counts of the enable pin's duty, 0 … the period parameter.
    pub duty: OutputId,
    /// Forward direction.
    pub a: OutputId,
    /// Reverse direction.
    pub b: OutputId,
    /// The PWM period in counts.
    pub period: ParamId,
}

/// A lowered model.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    /// The controller's name, a valid identifier; prefix of every public C name.
    pub name: String,
    /// The model's description.
    pub description: Option<String>,
    /// The model file's name (no folders), for traceability comments.
    pub file: String,
    /// Control period, s.
    pub period: f64,
    /// The arithmetic.
    pub numeric: Numeric,
    /// Raw sensor readings, one per input block.
    pub inputs: Vec<Field>,
    /// State carried between steps.
    pub state: Vec<Field>,
    /// Actuator commands.
    pub outputs: Vec<Field>,
    /// Named constants.
    pub params: Vec<Param>,
    /// Locals of the step function.
    pub locals: Vec<Local>,
    /// The step, in order.
    pub step: Vec<Group>,
    /// Sensor inputs, for target glue.
    pub sensors: Vec<SensorInput>,
    /// H-bridge outputs, for target glue.
    pub bridges: Vec<BridgeOutput>,
    /// Where each block's output is after a step (a local, or a folded constant), by block
    /// index; bridges have none. For tests and debuggers that compare with the reference.
    pub block_values: Vec<(usize, Expr)>,
}
