//! Compiling generated code into shared libraries for the SIL harness, through [`super::cache`].
//!
//! - C core: `NAME.c` with the host C compiler, `-std=c99 -O2 -ffp-contract=off -fPIC -shared`.
//! - Rust core: the generated `src/lib.rs` as the crate root, with its two crate attributes
//!   (`#![no_std]`, `#![forbid(unsafe_code)]`) taken off so that a generated `extern "C"` shim can
//!   sit next to it ([`super::shim::rust_shim`]), compiled by `rustc --crate-type cdylib -C opt-level=2`.
//!   The shim exports the same `NAME_init`/`NAME_step` over the C core's struct layout.
//! - F2812 firmware: `main.c`, `rip_f281x_regs.c` and the core with `-DRIP_HOST`, plus the
//!   harness's own C ([`super::shim::firmware_shim`]), which writes the ADC results and calls the
//!   timer ISR through the PIE vector, as the hardware would.

use super::SilError;
use super::cache;
use crate::emit::GeneratedFile;
use crate::private;
use crate::tools::{self, Tool};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Flags of every C build: the arithmetic of DESIGN.md (no contraction), optimised.
pub const C_FLAGS: &[&str] = &["-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=default"];

/// The rustc flags of the Rust core.
pub const RUSTC_FLAGS: &[&str] =
    &["--crate-type", "cdylib", "--edition", "2021", "-C", "opt-level=2", "-C", "panic=abort", "--cap-lints", "allow"];

/// The host C compiler: `$CC` if set, else `gcc`, `cc` or `clang` on `PATH`.
///
/// # Errors
/// [`SilError::ToolMissing`] naming the `gcc` package.
pub fn c_compiler() -> Result<PathBuf, SilError> {
    if let Some(cc) = std::env::var_os("CC").filter(|c| !c.is_empty()) {
        let p = PathBuf::from(&cc);
        if p.is_file() {
            return Ok(p);
        }
        if let Some(found) = on_path(&p.to_string_lossy()) {
            return Ok(found);
        }
    }
    ["gcc", "cc", "clang"].iter().find_map(|n| on_path(n)).ok_or(SilError::ToolMissing(tools::GCC))
}

/// `rustc`: `$RUSTC` if set, else on `PATH`.
///
/// # Errors
/// [`SilError::ToolMissing`].
pub fn rustc() -> Result<PathBuf, SilError> {
    if let Some(r) = std::env::var_os("RUSTC").filter(|c| !c.is_empty()).map(PathBuf::from) {
        if r.is_file() {
            return Ok(r);
        }
    }
    on_path("rustc").ok_or(SilError::ToolMissing(RUSTC))
}

/// The Rust compiler (installed with rustup; Debian's package is `rustc`).
pub const RUSTC: Tool = Tool::program("rustc", "rustc");

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(name)).find(|p| p.is_file())
}

fn file<'a>(files: &'a [GeneratedFile], path: &str) -> Result<&'a GeneratedFile, SilError> {
    files.iter().find(|f| f.path == path).ok_or_else(|| SilError::Build(format!("no generated `{path}`")))
}

fn run(cmd: &mut Command) -> Result<(), SilError> {
    let out = crate::cleanup::die_with_parent(cmd)
        .output()
        .map_err(|e| SilError::Build(format!("cannot run {cmd:?}: {e}")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(SilError::Build(format!(
            "{cmd:?} failed:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )))
    }
}

/// Builds (or finds in the cache) a C shared library from `sources` (all written to one folder,
/// the `.c` ones compiled), with `extra` flags after [`C_FLAGS`].
///
/// # Errors
/// A missing compiler, or the compiler's output when it fails.
pub fn c_library(kind: &str, sources: &[(&str, &[u8])], extra: &[&str]) -> Result<PathBuf, SilError> {
    let cc = c_compiler()?;
    let flags: Vec<&str> = C_FLAGS.iter().chain(extra).copied().collect();
    let key = cache::key(kind, &cc, &flags, sources);
    if let Some(lib) = cache::find(kind, &key)? {
        return Ok(lib);
    }
    let scratch = cache::scratch(kind)?;
    let dir = scratch.path();
    for (n, s) in sources {
        private::write_new(&dir.join(n), s).map_err(|e| SilError::Build(format!("cannot write {n}: {e}")))?;
    }
    let out = dir.join("lib.so");
    run(Command::new(&cc)
        .current_dir(dir)
        .args(&flags)
        .args(sources.iter().map(|(n, _)| *n).filter(|n| n.ends_with(".c")))
        .arg("-o")
        .arg(&out)
        .arg("-lm"))?;
    cache::install(&out, kind, &key)
}

/// The C core of `name` from generated `files` (target `c` or `f2812`).
///
/// # Errors
/// As [`c_library`].
pub fn c_core(name: &str, files: &[GeneratedFile], extra: &[&str]) -> Result<PathBuf, SilError> {
    let (c, h) = (file(files, &format!("{name}.c"))?, file(files, &format!("{name}.h"))?);
    c_library("core", &[(c.path.as_str(), &c.contents), (h.path.as_str(), &h.contents)], extra)
}

/// The F2812 host-mode firmware of `name` plus the harness shim.
///
/// # Errors
/// As [`c_library`].
pub fn firmware(name: &str, files: &[GeneratedFile], shim: &str, extra: &[&str]) -> Result<PathBuf, SilError> {
    let mut sources: Vec<(&str, &[u8])> = Vec::new();
    let names = [
        format!("{name}.c"),
        format!("{name}.h"),
        "main.c".into(),
        "rip_firmware.h".into(),
        "rip_f281x_regs.h".into(),
        "rip_f281x_regs.c".into(),
    ];
    for n in &names {
        let f = file(files, n)?;
        sources.push((f.path.as_str(), &f.contents));
    }
    sources.push(("rip_sil_shim.c", shim.as_bytes()));
    let flags: Vec<&str> = ["-DRIP_HOST"].iter().chain(extra).copied().collect();
    c_library("firmware", &sources, &flags)
}

/// The Rust core: generated `src/lib.rs` plus `shim`, as a cdylib.
///
/// # Errors
/// A missing rustc, or its output when it fails.
pub fn rust_core(files: &[GeneratedFile], shim: &str) -> Result<PathBuf, SilError> {
    let rustc = rustc()?;
    let lib = file(files, "src/lib.rs")?;
    let text = String::from_utf8_lossy(&lib.contents);
    let body: String = text
        .lines()
        .filter(|l| !matches!(l.trim(), "#![no_std]" | "#![forbid(unsafe_code)]"))
        .map(|l| format!("{l}\n"))
        .collect();
    let root = format!("{body}\n{shim}");
    let sources: [(&str, &[u8]); 1] = [("lib.rs", root.as_bytes())];
    let key = cache::key("rust", &rustc, RUSTC_FLAGS, &sources);
    if let Some(lib) = cache::find("rust", &key)? {
        return Ok(lib);
    }
    let scratch = cache::scratch("rust")?;
    let dir = scratch.path();
    let src = dir.join("lib.rs");
    private::write_new(&src, root.as_bytes()).map_err(|e| SilError::Build(format!("cannot write lib.rs: {e}")))?;
    let out = dir.join("lib.so");
    run(Command::new(&rustc)
        .current_dir(dir)
        .args(RUSTC_FLAGS)
        .args(["--crate-name", "rip_sil_core"])
        .arg(&src)
        .arg("-o")
        .arg(&out))?;
    cache::install(&out, "rust", &key)
}

/// Compiles `sources` with sanitizers into an executable `exe` (for the sanitizer test: an ASan
/// library does not load into a process built without ASan).
///
/// # Errors
/// As [`c_library`].
pub fn sanitized_executable(dir: &Path, sources: &[(&str, &[u8])], exe: &Path) -> Result<(), SilError> {
    sanitized_executable_with(dir, sources, exe, &[])
}

/// [`sanitized_executable`] with extra flags (`-DRIP_HOST` for the firmware).
///
/// # Errors
/// As [`c_library`].
pub fn sanitized_executable_with(
    dir: &Path,
    sources: &[(&str, &[u8])],
    exe: &Path,
    extra: &[&str],
) -> Result<(), SilError> {
    let cc = c_compiler()?;
    for (n, s) in sources {
        private::replace_file(&dir.join(n), s).map_err(|e| SilError::Build(format!("cannot write {n}: {e}")))?;
    }
    run(Command::new(&cc)
        .current_dir(dir)
        .args(["-std=c99", "-O1", "-g", "-ffp-contract=off", "-fno-omit-frame-pointer"])
        .args(["-fsanitize=address,undefined", "-fno-sanitize-recover=all"])
        .args(extra)
        .args(sources.iter().map(|(n, _)| *n).filter(|n| n.ends_with(".c")))
        .arg("-o")
        .arg(exe)
        .arg("-lm"))
}
