//! Property tests: no input makes `check_source` or `check_file` panic, and every diagnostic's
//! span lies inside the file. Inputs are random bytes and random mutations of the examples.

mod common;

use proptest::prelude::*;
use rip_model::{SourceFile, check_file, check_source};
use std::path::PathBuf;

/// The valid examples, as bytes.
fn examples() -> Vec<Vec<u8>> {
    let mut paths: Vec<_> = std::fs::read_dir("examples")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// Fragments that push a mutated model into the corners of the grammar and the elaborator.
const TOKENS: &[&str] = &[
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
enum Mutation {
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, Vec<u8>),
    Token(usize, usize),
    SwapLines(usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(i, x)| Mutation::Flip(i, x)),
        (any::<usize>(), 1..64usize).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..8)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Mutation::Token(i, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(mut bytes: Vec<u8>, m: &Mutation) -> Vec<u8> {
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
    }
    bytes
}

/// Checks `bytes` both ways: as text (lossily decoded) and as a file on disk, which also covers the
/// UTF-8 and size checks of the loader.
fn check_both(bytes: &[u8], file: &PathBuf) {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let checked = check_source(SourceFile::new("fuzz.toml", text));
    common::assert_well_formed(&checked);
    if let Some(m) = &checked.model {
        // A model that survives a mutation must still summarise.
        let _ = rip_model::summary::text(m);
    }
    std::fs::write(file, bytes).unwrap();
    let checked = check_file(file).expect("a readable file always gives a check result");
    common::assert_well_formed(&checked);
}

fn scratch(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("robustness-{name}-{}.toml", std::process::id()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        check_both(&bytes, &scratch("bytes"));
    }

    #[test]
    fn random_text_never_panics(text in "[\\[\\]{}=\",.#a-z0-9 \\-\n]{0,600}") {
        check_both(text.as_bytes(), &scratch("text"));
    }

    #[test]
    fn mutated_examples_never_panic(
        which in any::<usize>(),
        mutations in proptest::collection::vec(mutation(), 1..8),
    ) {
        let all = examples();
        let mut bytes = all[which % all.len()].clone();
        for m in &mutations {
            bytes = apply(bytes, m);
        }
        check_both(&bytes, &scratch("mutated"));
    }
}

/// A FIFO or a device as the model file is refused at once (never opened, never read to the end
/// of memory), with exit 2 and one line naming the file.
#[test]
fn special_files_are_refused_without_blocking() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("robustness-special-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("model.toml");
    let made = Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
    let mut paths = vec![PathBuf::from("/dev/zero")];
    if made {
        paths.push(fifo);
    }
    for path in paths {
        let started = Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_rip"))
            .arg("check")
            .arg(&path)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        while child.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(20));
        }
        if child.try_wait().unwrap().is_none() {
            let _ = child.kill();
            panic!("rip check {} hangs", path.display());
        }
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", path.display());
        assert!(err.contains("is not a regular file"), "{err}");
    }
}
