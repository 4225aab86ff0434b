//! Numbers for people: rounded to three significant digits, with the unit that matches the value
//! (`9.13 s`, `12.5 ms`, `3.21°`, `16 MHz`). Machine output (`--json`, CSV) keeps full precision.

/// `v` to three significant digits, without trailing zeros (`9.13`, `60`, `0.0125`, `1.2e6`).
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// A duration: `60 s`, `9.13 s`, `12.5 ms`, `340 µs`.
pub fn time(s: f64) -> String {
    let a = s.abs();
    // Below half a microsecond is rounding noise of a sum of periods, not a duration.
    if a < 5e-7 {
        return "0 s".into();
    }
    if a >= 1.0 {
        format!("{} s", sig(s))
    } else if a >= 1e-3 {
        format!("{} ms", sig(s * 1e3))
    } else {
        format!("{} µs", sig(s * 1e6))
    }
}

/// An angle given in radians, shown in degrees: `3.21°`.
pub fn deg(rad: f64) -> String {
    format!("{}°", sig(rad.to_degrees()))
}

/// A frequency: `16 MHz`, `20 kHz`, `100 Hz`.
pub fn hz(f: f64) -> String {
    let a = f.abs();
    if a >= 1e6 {
        format!("{} MHz", sig(f / 1e6))
    } else if a >= 1e3 {
        format!("{} kHz", sig(f / 1e3))
    } else {
        format!("{} Hz", sig(f))
    }
}

/// A share as a percentage: `0.17 %`, `4.5 %`, `12 %`.
pub fn percent(share: f64) -> String {
    format!("{} %", sig(share * 100.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_and_units() {
        assert_eq!(time(1.044053046633488), "1.04 s");
        assert_eq!(time(60.0), "60 s");
        assert_eq!(time(0.0125), "12.5 ms");
        assert_eq!(time(0.01), "10 ms");
        assert_eq!(time(3.4e-4), "340 µs");
        assert_eq!(time(3.77e-16), "0 s");
        assert_eq!(deg(10f64.to_radians()), "10°");
        assert_eq!(deg(0.05), "2.86°");
        assert_eq!(hz(16e6), "16 MHz");
        assert_eq!(hz(20e3), "20 kHz");
        assert_eq!(percent(0.0017), "0.17 %");
        assert_eq!(percent(0.123), "12.3 %");
        assert_eq!(sig(-0.000123), "-0.000123");
        assert_eq!(sig(1234.6), "1235");
        assert_eq!(sig(2.5e7), "2.50e7");
        assert_eq!(sig(0.0), "0");
    }
}
