//! Mutations of the shipped examples, shared by the property tests (`robustness.rs`: nothing
//! panics; `check_gen.rs`: what checks also generates). Include it with
//! `#[path = "common/mutate.rs"] mod mutate;`.

#![allow(dead_code)]

use proptest::prelude::*;

/// The valid examples, as bytes.
pub fn examples() -> Vec<Vec<u8>> {
    let mut paths: Vec<_> = std::fs::read_dir("examples")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// Fragments that push a mutated model into the corners of the grammar and the elaborator.
pub const TOKENS: &[&str] = &[
    "\"",
    "'",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "#",
    "-",
    "+",
    ".",
    "\\",
    "\"\"\"",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "-0",
    "0",
    "1e-320",
    "9223372036854775808",
    "\"1e999 s\"",
    "\"-0 ms\"",
    "\"10 degs\"",
    "\"5 V\"",
    "\"NaN s\"",
    "\"µs\"",
    "\"°\"",
    "true",
    "1979-05-27T07:32:00Z",
    "[blocks]",
    "[model]",
    "[[scenario]]",
    "[plant]",
    "[[plant.sensor]]",
    "[target]",
    "kind = \"pid\"",
    "kind = \"unit_delay\"",
    "input = \"pid\"",
    "inputs = []",
    "inputs = [\"-\"]",
    "enable = \"motor\"",
    "x = { kind = \"sum\", inputs = [\"x\"] }",
    "é",
    "\u{feff}",
    "\u{fffd}",
    "\r\n",
    "\t",
    "\0",
];

#[derive(Debug, Clone)]
pub enum Mutation {
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, Vec<u8>),
    Token(usize, usize),
    SwapLines(usize, usize),
    Truncate(usize),
    /// Replace the n-th value (a number, or a string after `= `) with one of [`VALUES`].
    Value(usize, usize),
    /// Copy the n-th block line, its id suffixed (a second bridge, a 17th ADC).
    DuplicateBlock(usize, usize),
}

/// Values that sit at the edges of what the targets and float32 take: periods and PWM
/// frequencies beyond the timers, constants beyond float32 or below its normal range, channel and
/// pin names of other targets, negative times and noise.
pub const VALUES: &[&str] = &[
    "\"1 ns\"",
    "\"90 ns\"",
    "\"1 us\"",
    "\"100 us\"",
    "\"0.7 s\"",
    "\"1 s\"",
    "\"30 s\"",
    "\"100 s\"",
    "\"2000 s\"",
    "\"1 Hz\"",
    "\"5 Hz\"",
    "\"100 Hz\"",
    "\"1 kHz\"",
    "\"200 kHz\"",
    "\"3 MHz\"",
    "\"15 MHz\"",
    "\"40 MHz\"",
    "1e39",
    "-1e39",
    "3e38",
    "1e-39",
    "1e-45",
    "1e-300",
    "1e300",
    "\"1e40 counts\"",
    "\"1e-40 %\"",
    "\"1e37 %\"",
    "\"1e36 kg m^2\"",
    "\"1e-30 ohm\"",
    "0",
    "-1",
    "10",
    "17",
    "65536",
    "99999999999999999999",
    "\"QEP1\"",
    "\"QEP2\"",
    "\"ENC1\"",
    "\"PWM1\"",
    "\"PWM4\"",
    "\"PWM6\"",
    "\"PD7\"",
    "\"PB0\"",
    "\"OC1B\"",
    "\"ADCINA0\"",
    "\"ADCINB7\"",
    "\"ADC0\"",
    "\"ADC7\"",
    "\"f2812\"",
    "\"cortex-m4\"",
    "\"atmega328p\"",
    "\"c\"",
    "\"rust\"",
    "\"serviced\"",
    "300",
    "4000000",
    "1000000",
    "\"0 V/rev\"",
    "\"-5 mV\"",
    "\"-1 s\"",
    "\"1e-20 s\"",
    "\"1e20 s\"",
    "\"velocity\"",
    "\"back_calculation\"",
    "\"1e-12 ms\"",
    "\"1e12 ms\"",
];

/// Mutations that keep a model readable, to reach the checks behind the syntax: values swapped
/// for [`VALUES`], blocks duplicated.
pub fn semantic_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..VALUES.len()).prop_map(|(i, v)| Mutation::Value(i, v)),
        1 => (any::<usize>(), 1..20usize).prop_map(|(i, n)| Mutation::DuplicateBlock(i, n)),
    ]
}

/// Byte ranges of the values of `text`: each number or string that follows a `= `.
fn values(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'=' {
            let mut j = i + 1;
            while j < b.len() && b[j] == b' ' {
                j += 1;
            }
            let start = j;
            if j < b.len() && b[j] == b'"' {
                j += 1;
                while j < b.len() && b[j] != b'"' && b[j] != b'\n' {
                    j += 1;
                }
                if j < b.len() && b[j] == b'"' {
                    out.push(start..j + 1);
                }
            } else {
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b"+-._".contains(&b[j])) {
                    j += 1;
                }
                if j > start {
                    out.push(start..j);
                }
            }
            i = j.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(i, x)| Mutation::Flip(i, x)),
        (any::<usize>(), 1..64usize).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..8)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Mutation::Token(i, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

pub fn apply(mut bytes: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let at = |i: usize, len: usize| if len == 0 { 0 } else { i % (len + 1) };
    match m {
        Mutation::Flip(i, x) if !bytes.is_empty() => {
            let n = bytes.len();
            bytes[i % n] ^= x;
        }
        Mutation::Flip(..) => {}
        Mutation::Delete(i, n) => {
            let start = at(*i, bytes.len());
            let end = (start + n).min(bytes.len());
            bytes.drain(start..end);
        }
        Mutation::Insert(i, b) => {
            let p = at(*i, bytes.len());
            bytes.splice(p..p, b.iter().copied());
        }
        Mutation::Token(i, t) => {
            let p = at(*i, bytes.len());
            bytes.splice(p..p, TOKENS[*t].bytes());
        }
        Mutation::SwapLines(a, b) => {
            let mut lines: Vec<Vec<u8>> = bytes.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
            let n = lines.len();
            lines.swap(a % n, b % n);
            bytes = lines.join(&b'\n');
        }
        Mutation::Truncate(i) => {
            let p = at(*i, bytes.len());
            bytes.truncate(p);
        }
        Mutation::Value(i, v) => {
            // The ranges are of the (lossily decoded) text, which is what is edited.
            let mut text = String::from_utf8_lossy(&bytes).into_owned().into_bytes();
            let spots = values(&String::from_utf8_lossy(&text));
            if !spots.is_empty() {
                let r = spots[i % spots.len()].clone();
                text.splice(r, VALUES[*v].bytes());
            }
            bytes = text;
        }
        Mutation::DuplicateBlock(i, n) => {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let lines: Vec<&str> = text.split('\n').collect();
            let blocks: Vec<usize> = (0..lines.len()).filter(|&k| lines[k].contains("{ kind = \"")).collect();
            if !blocks.is_empty() {
                let k = blocks[i % blocks.len()];
                let line = lines[k];
                let id_end = line.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(0);
                let copies: Vec<String> =
                    (0..*n).map(|c| format!("{}_x{c}{}", &line[..id_end], &line[id_end..])).collect();
                let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                out.splice(k + 1..k + 1, copies);
                bytes = out.join("\n").into_bytes();
            }
        }
    }
    bytes
}
