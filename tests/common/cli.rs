//! Helpers of the CLI tests: run the built `rip` from the repository root, read what it printed,
//! make scratch folders under target/tmp, and compare folders byte for byte.
// Each test binary uses a part of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `rip args…` in the repository root.
pub fn rip(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rip")).args(args).current_dir(root()).output().expect("rip runs")
}

/// What it printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Its stdout as one JSON value.
pub fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", String::from_utf8_lossy(&o.stdout)))
}

/// A private scratch folder with a random name under target/tmp.
pub fn scratch(tag: &str) -> PathBuf {
    rip_codegen::private::temp_dir_in(Path::new(env!("CARGO_TARGET_TMPDIR")), &format!("rip-{tag}-"))
        .expect("a private folder")
        .keep()
}

/// A copy of `examples/NAME` with the first `from` replaced by `to`, in a scratch folder.
pub fn edited_example(name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("examples").join(name)).unwrap();
    assert!(text.contains(from), "{name} holds {from:?}");
    let path = scratch("example").join(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

/// Every file under `dir` with its bytes, sorted by path.
pub fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(d) = pending.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.file_type().unwrap().is_dir() {
                pending.push(e.path());
            } else {
                files.push((e.path().strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(e.path()).unwrap()));
            }
        }
    }
    files.sort();
    files
}
