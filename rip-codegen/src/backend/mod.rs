//! Printers: they turn a [`Program`](crate::program::Program) into files and decide nothing.

pub mod c;
pub mod rust;
pub mod text;

/// Facts about the generation run that go into file headers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Meta {
    /// rip's version.
    pub version: &'static str,
    /// SHA-256 of the model file's bytes, lowercase hex.
    pub sha256: String,
    /// Target name.
    pub target: String,
}

/// A duration for people: `10 ms`, `250 us`, `2 s`.
pub fn duration(seconds: f64) -> String {
    let (v, unit) = if seconds >= 1.0 {
        (seconds, "s")
    } else if seconds >= 1e-3 {
        (seconds * 1e3, "ms")
    } else {
        (seconds * 1e6, "us")
    };
    format!("{} {unit}", trim(v))
}

/// A frequency for people: `20 kHz`, `100 Hz`.
pub fn frequency(hz: f64) -> String {
    let (v, unit) = if hz >= 1e6 {
        (hz / 1e6, "MHz")
    } else if hz >= 1e3 {
        (hz / 1e3, "kHz")
    } else {
        (hz, "Hz")
    };
    format!("{} {unit}", trim(v))
}

/// At most six decimals, without trailing zeros.
fn trim(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn durations_read_naturally() {
        assert_eq!(super::duration(0.01), "10 ms");
        assert_eq!(super::duration(0.005), "5 ms");
        assert_eq!(super::duration(250e-6), "250 us");
        assert_eq!(super::frequency(20e3), "20 kHz");
    }
}
