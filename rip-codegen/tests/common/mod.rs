//! Helpers shared by the code-generation tests.
#![allow(dead_code)]

pub mod firmware;

use rip_codegen::Generated;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the crate sits in the workspace").to_path_buf()
}

/// Every example model in `examples/`, by file stem, sorted.
pub fn examples() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A new private folder under the test target folder, named `prefix` and a random tail, kept
/// after the test (the test removes it when it passes).
pub fn work_dir(prefix: &str) -> PathBuf {
    rip_codegen::private::temp_dir_in(Path::new(env!("CARGO_TARGET_TMPDIR")), prefix).expect("a private folder").keep()
}

/// The example models, by file stem.
pub const EXAMPLES: &[&str] = &["paper-rip", "encoder-cascade", "state-feedback"];

/// The targets generated today.
pub const TARGETS: &[&str] = &["f2812", "c", "rust"];

/// The targets whose output is C.
pub const C_TARGETS: &[&str] = &["f2812", "c"];

/// The strict warning flags of DESIGN.md.
pub const STRICT: &[&str] = &[
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Wconversion",
    "-Wshadow",
    "-Wdouble-promotion",
    "-Werror",
    "-ffp-contract=off",
];

/// Loads an example model and its source text.
pub fn load(example: &str) -> (rip_model::ir::Model, String) {
    let path = root().join("examples").join(format!("{example}.toml"));
    let checked = rip_model::check_file(&path).expect("the example reads");
    let model = checked.model.unwrap_or_else(|| panic!("{example} is valid"));
    (model, checked.source.text)
}

/// Generates an example for a target.
pub fn generate(example: &str, target: &str) -> Result<Generated, rip_codegen::CodegenError> {
    let (model, text) = load(example);
    rip_codegen::generate(&model, text.as_bytes(), rip_model::target::find(target).expect("a built-in target"))
}

/// Writes a generated tree into a fresh temporary folder and returns it.
pub fn write_temp(g: &Generated, tag: &str) -> PathBuf {
    // A private folder with a random name under target/tmp, not littering the shared /tmp.
    let dir = rip_codegen::private::temp_dir_in(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")),
        &format!("rip-codegen-test-{tag}-"),
    )
    .expect("a private folder")
    .keep();
    rip_codegen::emit::write_tree(&dir, &g.files).expect("the tree writes");
    dir
}

/// Runs a command, panicking with its output if it fails.
pub fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{cmd:?} failed:\n{text}");
    text
}

/// The workspace's `rip` binary, (re)built first in this test's profile so it is never stale.
pub fn rip_exe() -> PathBuf {
    let root = root();
    let release = !cfg!(debug_assertions);
    // The binary `cargo test --workspace` has already built (for the `rip` package's tests): the
    // same selection and dev-dependencies, so the same features and nothing to do. `--bin rip`
    // alone resolves features without the dev-dependencies and builds rip and its crates again.
    let mut build = Command::new(env!("CARGO"));
    build.current_dir(&root).args(["build", "-q", "--workspace", "--tests"]);
    if release {
        build.arg("--release");
    }
    run(&mut build);
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    target.join(if release { "release" } else { "debug" }).join("rip")
}
