//! Quantities with units: `"10 ms"`, `"15 cm"`, `"0.05 N m/A"`, `"60 %"`, `"2048 counts"`.
//!
//! Elaboration converts every quantity to SI (angles in radians, counts as counts) and checks its
//! [`Dim`]ension. Angles and counts are base dimensions of their own, so that adding an angle to a
//! voltage, or ADC counts to radians, is caught.

use std::fmt;

/// Exponents of the base dimensions: metre, kilogram, second, ampere, radian, count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Dim(pub [i8; 6]);

impl Dim {
    /// A pure number (also percent).
    pub const NONE: Dim = Dim([0; 6]);
    /// Length, m.
    pub const LENGTH: Dim = Dim([1, 0, 0, 0, 0, 0]);
    /// Mass, kg.
    pub const MASS: Dim = Dim([0, 1, 0, 0, 0, 0]);
    /// Time, s.
    pub const TIME: Dim = Dim([0, 0, 1, 0, 0, 0]);
    /// Current, A.
    pub const CURRENT: Dim = Dim([0, 0, 0, 1, 0, 0]);
    /// Angle, rad.
    pub const ANGLE: Dim = Dim([0, 0, 0, 0, 1, 0]);
    /// Sensor counts.
    pub const COUNT: Dim = Dim([0, 0, 0, 0, 0, 1]);
    /// Frequency, Hz.
    pub const FREQUENCY: Dim = Dim([0, 0, -1, 0, 0, 0]);
    /// Voltage, V = kg·m²·s⁻³·A⁻¹.
    pub const VOLTAGE: Dim = Dim([2, 1, -3, -1, 0, 0]);
    /// Resistance, Ω.
    pub const RESISTANCE: Dim = Dim([2, 1, -3, -2, 0, 0]);
    /// Inductance, H.
    pub const INDUCTANCE: Dim = Dim([2, 1, -2, -2, 0, 0]);
    /// Torque, N·m.
    pub const TORQUE: Dim = Dim([2, 1, -2, 0, 0, 0]);
    /// Moment of inertia, kg·m².
    pub const INERTIA: Dim = Dim([2, 1, 0, 0, 0, 0]);
    /// Acceleration, m/s².
    pub const ACCELERATION: Dim = Dim([1, 0, -2, 0, 0, 0]);
    /// Angular velocity, rad/s.
    pub const ANGULAR_VELOCITY: Dim = Dim([0, 0, -1, 0, 1, 0]);
    /// Angular impulse, N·m·s.
    pub const ANGULAR_IMPULSE: Dim = Dim([2, 1, -1, 0, 0, 0]);
    /// Rotary viscous damping, N·m·s/rad.
    pub const ROTARY_DAMPING: Dim = Dim([2, 1, -1, 0, -1, 0]);
    /// Torque constant, N·m/A.
    pub const TORQUE_CONSTANT: Dim = Dim([2, 1, -2, -1, 0, 0]);
    /// Back-EMF constant, V·s/rad.
    pub const BACK_EMF: Dim = Dim([2, 1, -2, -1, -1, 0]);
    /// Voltage sensitivity of a potentiometer, V/rad.
    pub const VOLTS_PER_ANGLE: Dim = Dim([2, 1, -3, -1, -1, 0]);

    /// Product of two dimensions.
    pub fn times(self, other: Dim) -> Dim {
        let mut e = self.0;
        for (a, b) in e.iter_mut().zip(other.0) {
            *a += b;
        }
        Dim(e)
    }

    /// `self` raised to `n`.
    pub fn pow(self, n: i8) -> Dim {
        Dim(self.0.map(|e| e * n))
    }

    /// A plain-words name and SI unit for messages: "angle (rad)".
    pub fn describe(self) -> String {
        match NAMED.iter().find(|(d, _, _)| *d == self) {
            Some((_, name, unit)) => format!("{name} ({unit})"),
            None => format!("`{}`", self.si_unit()),
        }
    }

    /// The SI unit spelled as a unit string rip accepts: `kg m^2 s^-3 A^-1`.
    pub fn si_unit(self) -> String {
        const SYMS: [&str; 6] = ["m", "kg", "s", "A", "rad", "count"];
        let parts: Vec<String> = SYMS
            .iter()
            .zip(self.0)
            .filter(|(_, e)| *e != 0)
            .map(|(s, e)| if e == 1 { s.to_string() } else { format!("{s}^{e}") })
            .collect();
        if parts.is_empty() { "1".into() } else { parts.join(" ") }
    }

    /// A short example unit a user would write for this dimension, for `help:` lines.
    pub fn example_unit(self) -> &'static str {
        NAMED.iter().find(|(d, _, _)| *d == self).map_or("", |(_, _, u)| u)
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

/// Names of the dimensions users meet, with the unit to suggest.
const NAMED: &[(Dim, &str, &str)] = &[
    (Dim::NONE, "dimensionless", "%"),
    (Dim::LENGTH, "length", "cm"),
    (Dim::MASS, "mass", "g"),
    (Dim::TIME, "time", "ms"),
    (Dim::CURRENT, "current", "A"),
    (Dim::ANGLE, "angle", "deg"),
    (Dim::COUNT, "count", "counts"),
    (Dim::FREQUENCY, "frequency", "Hz"),
    (Dim::VOLTAGE, "voltage", "V"),
    (Dim::RESISTANCE, "resistance", "ohm"),
    (Dim::INDUCTANCE, "inductance", "mH"),
    (Dim::TORQUE, "torque", "N m"),
    (Dim::INERTIA, "moment of inertia", "kg m^2"),
    (Dim::ACCELERATION, "acceleration", "m/s^2"),
    (Dim::ANGULAR_VELOCITY, "angular velocity", "rad/s"),
    (Dim::ANGULAR_IMPULSE, "angular impulse", "N m s"),
    (Dim::ROTARY_DAMPING, "rotary damping", "N m s/rad"),
    (Dim::TORQUE_CONSTANT, "torque constant", "N m/A"),
    (Dim::BACK_EMF, "back-EMF constant", "V s/rad"),
    (Dim::VOLTS_PER_ANGLE, "sensitivity", "V/deg"),
];

/// A number with its unit, converted to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantity {
    /// The value in SI units (radians for angles).
    pub si: f64,
    /// Its dimension.
    pub dim: Dim,
}

/// Why a quantity string did not parse.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitError {
    /// No number at the start: `"fast"`.
    NoNumber,
    /// The number is NaN or infinite, or overflows.
    NotFinite,
    /// A number with no unit inside a string: `"10"`.
    NoUnit,
    /// An unknown unit symbol, at this byte offset within the string, with a suggestion.
    UnknownUnit {
        /// The symbol as written.
        symbol: String,
        /// Byte offset of the symbol in the string.
        offset: usize,
        /// Nearest known unit, if any.
        suggestion: Option<String>,
    },
    /// Malformed exponent or operator.
    Malformed(String),
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnitError::NoNumber => f.write_str("expected a number followed by a unit"),
            UnitError::NotFinite => f.write_str("the number is not finite"),
            UnitError::NoUnit => f.write_str("the number has no unit"),
            UnitError::UnknownUnit { symbol, .. } => write!(f, "unknown unit `{symbol}`"),
            UnitError::Malformed(m) => f.write_str(m),
        }
    }
}

struct UnitDef {
    sym: &'static str,
    scale: f64,
    dim: Dim,
    prefixable: bool,
}

const fn u(sym: &'static str, scale: f64, dim: Dim, prefixable: bool) -> UnitDef {
    UnitDef { sym, scale, dim, prefixable }
}

const PI: f64 = std::f64::consts::PI;

const UNITS: &[UnitDef] = &[
    u("m", 1.0, Dim::LENGTH, true),
    u("g", 1e-3, Dim::MASS, true),
    u("s", 1.0, Dim::TIME, true),
    u("min", 60.0, Dim::TIME, false),
    u("h", 3600.0, Dim::TIME, false),
    u("A", 1.0, Dim::CURRENT, true),
    u("V", 1.0, Dim::VOLTAGE, true),
    u("ohm", 1.0, Dim::RESISTANCE, true),
    u("Ω", 1.0, Dim::RESISTANCE, true),
    u("H", 1.0, Dim::INDUCTANCE, true),
    u("N", 1.0, Dim([1, 1, -2, 0, 0, 0]), true),
    u("J", 1.0, Dim::TORQUE, true),
    u("W", 1.0, Dim([2, 1, -3, 0, 0, 0]), true),
    u("Hz", 1.0, Dim::FREQUENCY, true),
    u("rad", 1.0, Dim::ANGLE, true),
    u("deg", PI / 180.0, Dim::ANGLE, false),
    u("°", PI / 180.0, Dim::ANGLE, false),
    u("rev", 2.0 * PI, Dim::ANGLE, false),
    u("rpm", 2.0 * PI / 60.0, Dim::ANGULAR_VELOCITY, false),
    u("%", 0.01, Dim::NONE, false),
    u("count", 1.0, Dim::COUNT, false),
    u("counts", 1.0, Dim::COUNT, false),
    u("1", 1.0, Dim::NONE, false),
];

const PREFIXES: &[(&str, f64)] =
    &[("n", 1e-9), ("u", 1e-6), ("µ", 1e-6), ("m", 1e-3), ("c", 1e-2), ("k", 1e3), ("M", 1e6)];

/// Parses `"<number> <unit>"`. A string holding only a number is [`UnitError::NoUnit`].
pub fn parse_quantity(text: &str) -> Result<Quantity, UnitError> {
    let trimmed_start = text.len() - text.trim_start().len();
    let s = text.trim();
    let num_len = number_prefix_len(s);
    if num_len == 0 {
        return Err(UnitError::NoNumber);
    }
    let value: f64 = s[..num_len].parse().map_err(|_| UnitError::NoNumber)?;
    if !value.is_finite() {
        return Err(UnitError::NotFinite);
    }
    let rest = &s[num_len..];
    if rest.trim().is_empty() {
        return Err(UnitError::NoUnit);
    }
    let (scale, dim) = parse_unit_expr(rest, trimmed_start + num_len)?;
    let si = value * scale;
    if !si.is_finite() {
        return Err(UnitError::NotFinite);
    }
    Ok(Quantity { si, dim })
}

/// Parses a unit expression alone (`"%"`, `"N m/A"`), returning its SI scale and dimension.
pub fn parse_unit(text: &str) -> Result<(f64, Dim), UnitError> {
    if text.trim().is_empty() {
        return Err(UnitError::Malformed("the unit is empty".into()));
    }
    parse_unit_expr(text, 0)
}

/// Length of the leading decimal number (sign, digits, point, exponent; `_` not allowed).
fn number_prefix_len(s: &str) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let digits_start = i;
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
        i += 1;
    }
    if i == digits_start {
        return 0;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let exp_start = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > exp_start {
            i = j;
        }
    }
    i
}

fn parse_unit_expr(expr: &str, base_offset: usize) -> Result<(f64, Dim), UnitError> {
    let mut scale = 1.0;
    let mut dim = Dim::NONE;
    let mut denominator = false;
    let mut i = 0;
    let bytes = expr.as_bytes();
    while i < expr.len() {
        let c = expr[i..].chars().next().unwrap_or(' ');
        if c.is_whitespace() || c == '*' || c == '·' {
            i += c.len_utf8();
            continue;
        }
        if c == '/' {
            if denominator {
                return Err(UnitError::Malformed("only one `/` is allowed in a unit".into()));
            }
            denominator = true;
            i += 1;
            continue;
        }
        let start = i;
        while i < expr.len() {
            let ch = expr[i..].chars().next().unwrap_or(' ');
            if ch.is_whitespace() || "*·/^²³".contains(ch) {
                break;
            }
            i += ch.len_utf8();
        }
        let sym = &expr[start..i];
        let mut power: i8 = 1;
        if expr[i..].starts_with('^') {
            i += 1;
            let e_start = i;
            if i < expr.len() && bytes[i] == b'-' {
                i += 1;
            }
            while i < expr.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            power =
                expr[e_start..i].parse().map_err(|_| UnitError::Malformed(format!("bad exponent after `{sym}`")))?;
        } else if expr[i..].starts_with('²') {
            power = 2;
            i += '²'.len_utf8();
        } else if expr[i..].starts_with('³') {
            power = 3;
            i += '³'.len_utf8();
        }
        let (s, d) = lookup(sym).ok_or_else(|| UnitError::UnknownUnit {
            symbol: sym.to_string(),
            offset: base_offset + start,
            suggestion: suggest_unit(sym),
        })?;
        let power = if denominator { -power } else { power };
        scale *= s.powi(power as i32);
        dim = dim.times(d.pow(power));
    }
    Ok((scale, dim))
}

fn lookup(sym: &str) -> Option<(f64, Dim)> {
    if let Some(d) = UNITS.iter().find(|d| d.sym == sym) {
        return Some((d.scale, d.dim));
    }
    PREFIXES.iter().find_map(|(p, f)| {
        let base = sym.strip_prefix(p)?;
        let d = UNITS.iter().find(|d| d.sym == base && d.prefixable)?;
        Some((f * d.scale, d.dim))
    })
}

fn suggest_unit(sym: &str) -> Option<String> {
    const COMMON: &[&str] = &[
        "m", "cm", "mm", "g", "kg", "s", "ms", "us", "A", "mA", "V", "ohm", "mH", "N", "Hz", "kHz", "rad", "deg",
        "rev", "rpm", "%", "counts",
    ];
    match sym {
        "degree" | "degrees" | "degs" => Some("deg".into()),
        "sec" | "secs" | "second" | "seconds" => Some("s".into()),
        "ohms" | "Ohm" => Some("ohm".into()),
        "volt" | "volts" => Some("V".into()),
        "amp" | "amps" => Some("A".into()),
        "hz" | "HZ" => Some("Hz".into()),
        "khz" | "KHz" => Some("kHz".into()),
        "percent" => Some("%".into()),
        _ => crate::suggest::closest(sym, COMMON.iter().copied()).map(str::to_string),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(s: &str) -> Quantity {
        parse_quantity(s).unwrap()
    }

    #[test]
    fn converts_to_si() {
        assert!((q("10 ms").si - 0.01).abs() < 1e-15);
        assert_eq!(q("10 ms").dim, Dim::TIME);
        assert!((q("15 cm").si - 0.15).abs() < 1e-15);
        assert!((q("200 g").si - 0.2).abs() < 1e-15);
        assert!((q("10 deg").si - 10f64.to_radians()).abs() < 1e-15);
        assert!((q("60 %").si - 0.6).abs() < 1e-15);
        assert_eq!(q("20 kHz").si, 20e3);
        assert_eq!(q("2048 counts").dim, Dim::COUNT);
        assert_eq!(q("24 V").dim, Dim::VOLTAGE);
        assert_eq!(q("4.2 ohm").dim, Dim::RESISTANCE);
    }

    #[test]
    fn compound_units() {
        assert_eq!(q("0.05 N m/A").dim, Dim::TORQUE_CONSTANT);
        assert_eq!(q("0.05 V s/rad").dim, Dim::BACK_EMF);
        assert_eq!(q("1e-3 kg m^2").dim, Dim::INERTIA);
        assert_eq!(q("1e-3 kg m²").dim, Dim::INERTIA);
        assert_eq!(q("9.81 m/s^2").dim, Dim::ACCELERATION);
        assert_eq!(q("1e-4 N·m·s/rad").dim, Dim::ROTARY_DAMPING);
        assert!((q("60 rpm").si - 2.0 * PI).abs() < 1e-12);
    }

    #[test]
    fn errors() {
        assert_eq!(parse_quantity("10"), Err(UnitError::NoUnit));
        assert_eq!(parse_quantity("fast"), Err(UnitError::NoNumber));
        match parse_quantity("10 degs") {
            Err(UnitError::UnknownUnit { symbol, offset, suggestion }) => {
                assert_eq!(symbol, "degs");
                assert_eq!(offset, 3);
                assert_eq!(suggestion.as_deref(), Some("deg"));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(parse_quantity("1e999 s"), Err(UnitError::NotFinite));
    }

    #[test]
    fn describes_dimensions() {
        assert_eq!(Dim::ANGLE.describe(), "angle (deg)");
        assert_eq!(Dim::VOLTAGE.describe(), "voltage (V)");
        assert_eq!(Dim([1, 0, 1, 0, 0, 0]).describe(), "`m s`");
    }
}
