//! The generated Rust core on the chip (PIL-Rust): a Rust cross toolchain found, its `core` built
//! once, and the crate compiled into a static library that the chip's C PIL main calls.
//!
//! - **Toolchain** ([`toolchain`]): `$RIP_RUSTC` if set (and then only it), else `rustc` on
//!   `PATH`, then `/usr/bin/rustc` (Debian's `rustc-web`). A compiler whose sysroot already holds the target's `core` (`rustup target
//!   add`) is used as it is, and is preferred; else one whose sysroot holds the library source
//!   (rustup's `rust-src`, Debian's `rust-web-src`), with a `cargo` beside it, builds `core` with
//!   `-Zbuild-std=core,panic_abort` (`RUSTC_BOOTSTRAP=1`, as that flag is unstable).
//! - **`core`** ([`sysroot`]): built once per compiler, target and CPU into the SIL cache folder
//!   ([`crate::sil::cache`], the same privacy rules) as a sysroot folder
//!   `rust-core-<key>-<sha256>`, named by the hash of its manifest (the sha256 of each library in
//!   it), and checked against it before each process first uses it; about 25 s to build.
//! - **The crate** ([`compile_core`]): the generated `src/lib.rs` of the program as lowered for
//!   the chip, with the C-ABI shim of SIL-Rust ([`crate::sil::shim::rust_shim`], and
//!   [`crate::sil::shim::rust_params_shim`] for live parameters) and a panic handler, by `rustc --crate-type staticlib` with the chip's flags ([`Chip::rust_flags`]):
//!   `libNAME_rs.a` for the image, `NAME_rs.o` (one codegen unit) for the core's sizes.

use super::{Chip, PilError};
use crate::private;
use crate::program::Program;
use crate::sil::cache;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// A Rust compiler that can build for a bare-metal target.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Toolchain {
    /// The compiler.
    pub rustc: PathBuf,
    /// What it says of itself (`rustc 1.96.0 (…)`).
    pub version: String,
    /// Where the target's `core` comes from.
    pub core: CoreSource,
}

/// Where a [`Toolchain`]'s `core` for the target comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CoreSource {
    /// Installed in the compiler's own sysroot (`rustup target add`).
    Installed,
    /// Built from the library source in its sysroot by this `cargo` (`-Zbuild-std`).
    BuildStd {
        /// The `cargo` beside the compiler.
        cargo: PathBuf,
    },
}

impl Toolchain {
    /// One line for the build output: which compiler, and where `core` comes from.
    pub fn describe(&self, triple: &str) -> String {
        let how = match &self.core {
            CoreSource::Installed => format!("{triple} installed"),
            CoreSource::BuildStd { .. } => format!("core for {triple} built from its library source, cached"),
        };
        format!("{} ({}; {how})", self.version, self.rustc.display())
    }
}

fn output(cmd: &mut Command) -> Option<String> {
    let out = crate::cleanup::die_with_parent(cmd).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn probe(rustc: &Path, triple: &str) -> Option<Toolchain> {
    let version = output(Command::new(rustc).arg("--version"))?;
    let sysroot = PathBuf::from(output(Command::new(rustc).args(["--print", "sysroot"]))?);
    let installed = std::fs::read_dir(sysroot.join("lib/rustlib").join(triple).join("lib")).is_ok_and(|d| {
        d.filter_map(Result::ok).any(|e| e.file_name().to_str().is_some_and(|n| n.starts_with("libcore-")))
    });
    if installed {
        return Some(Toolchain { rustc: rustc.to_path_buf(), version, core: CoreSource::Installed });
    }
    let source = sysroot.join("lib/rustlib/src/rust/library/core/Cargo.toml").is_file();
    let cargo = rustc.with_file_name("cargo");
    (source && cargo.is_file()).then(|| Toolchain {
        rustc: rustc.to_path_buf(),
        version,
        core: CoreSource::BuildStd { cargo },
    })
}

fn candidates() -> Vec<PathBuf> {
    if let Some(only) = std::env::var_os("RIP_RUSTC").filter(|v| !v.is_empty()) {
        return vec![PathBuf::from(only)];
    }
    let mut found: Vec<PathBuf> = Vec::new();
    let on_path =
        std::env::var_os("PATH").and_then(|p| std::env::split_paths(&p).map(|d| d.join("rustc")).find(|p| p.is_file()));
    for c in on_path.into_iter().chain([PathBuf::from("/usr/bin/rustc")]) {
        let real = std::fs::canonicalize(&c).unwrap_or(c.clone());
        if c.is_file() && !found.iter().any(|f| std::fs::canonicalize(f).unwrap_or(f.clone()) == real) {
            found.push(c);
        }
    }
    found
}

/// The Rust toolchain for `triple`, found once per process (see the module docs for the order).
pub fn toolchain(triple: &str) -> Option<Toolchain> {
    static FOUND: OnceLock<Mutex<HashMap<String, Option<Toolchain>>>> = OnceLock::new();
    let mut found = FOUND.get_or_init(Default::default).lock().unwrap_or_else(|p| p.into_inner());
    found
        .entry(triple.to_string())
        .or_insert_with(|| {
            let all: Vec<Toolchain> = candidates().iter().filter_map(|c| probe(c, triple)).collect();
            let installed = all.iter().find(|t| t.core == CoreSource::Installed).cloned();
            installed.or_else(|| all.into_iter().next())
        })
        .clone()
}

const CORE_CRATES: [&str; 4] = ["core", "compiler_builtins", "panic_abort", "rustc_std_workspace_core"];

fn manifest_of(lib: &Path) -> Result<String, String> {
    let mut names: Vec<String> = std::fs::read_dir(lib)
        .map_err(|e| format!("{}: {e}", lib.display()))?
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    let mut manifest = String::new();
    for n in names {
        private::check_file(&lib.join(&n))?;
        let bytes = std::fs::read(lib.join(&n)).map_err(|e| format!("{n}: {e}"))?;
        manifest.push_str(&format!("{}  {n}\n", crate::sha256_hex(&bytes)));
    }
    Ok(manifest)
}

/// True when the sysroot folder `root` is private and its libraries hash to its name.
fn verified(root: &Path, triple: &str) -> Result<(), String> {
    private::check_dir(root)?;
    let name = root.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let want = name.rsplit_once('-').map(|(_, h)| h).unwrap_or_default();
    let got = crate::sha256_hex(manifest_of(&root.join("lib/rustlib").join(triple).join("lib"))?.as_bytes());
    if got != want {
        return Err(format!("{} does not have the libraries it was built with", root.display()));
    }
    Ok(())
}

fn build_error(what: &str, out: &std::process::Output) -> PilError {
    PilError::Build(format!(
        "{what} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    ))
}

/// The `--sysroot` for `chip` with `tc`: `None` where `core` is installed with the compiler, else
/// the cached sysroot, built first if there is none (see the module docs).
///
/// # Errors
/// The cache folder cannot be used, or building `core` failed (cargo's output).
pub fn sysroot(tc: &Toolchain, chip: Chip) -> Result<Option<PathBuf>, PilError> {
    let CoreSource::BuildStd { cargo } = &tc.core else { return Ok(None) };
    let triple = chip.rust_triple();
    let cpu = chip.rust_cpu_flag();
    let cache_err = |e: crate::sil::SilError| PilError::Build(e.to_string());
    let key = cache::key("rust-core", &tc.rustc, &[triple, cpu, &tc.version], &[]);
    // One build per process at a time: tests in parallel share it.
    static BUILDING: Mutex<()> = Mutex::new(());
    let _one = BUILDING.lock().unwrap_or_else(|p| p.into_inner());
    let dir = cache::dir().map_err(cache_err)?;
    let prefix = format!("rust-core-{key}-");
    let existing: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.file_name().to_str().is_some_and(|n| n.starts_with(&prefix)))
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default();
    static CHECKED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    for root in existing {
        if CHECKED.lock().unwrap_or_else(|p| p.into_inner()).contains(&root) {
            return Ok(Some(root));
        }
        match verified(&root, triple) {
            Ok(()) => {
                CHECKED.lock().unwrap_or_else(|p| p.into_inner()).push(root.clone());
                return Ok(Some(root));
            }
            Err(_) => {
                let _ = std::fs::remove_dir_all(&root);
            }
        }
    }
    let scratch = cache::scratch("rust-core").map_err(cache_err)?;
    let work = scratch.path();
    let write = |name: &str, text: &str| {
        private::write_new(&work.join(name), text.as_bytes())
            .map_err(|e| PilError::Build(format!("cannot write {name}: {e}")))
    };
    write(
        "Cargo.toml",
        "[package]\nname = \"rip_core_sysroot\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n[lib]\npath = \"lib.rs\"\n\n\
         [profile.release]\npanic = \"abort\"\n",
    )?;
    write("lib.rs", "#![no_std]\n")?;
    let out = crate::cleanup::die_with_parent(
        Command::new(cargo)
            .current_dir(work)
            .args(["build", "--release", "-Zbuild-std=core,panic_abort", "--target", triple])
            .arg("--target-dir")
            .arg(work.join("target"))
            .env("RUSTC", &tc.rustc)
            .env("RUSTC_BOOTSTRAP", "1")
            .env("RUSTFLAGS", format!("-C {cpu}"))
            .env_remove("RUSTC_WRAPPER")
            .env_remove("RUSTC_WORKSPACE_WRAPPER")
            .env_remove("CARGO_BUILD_RUSTFLAGS")
            .env_remove("CARGO_ENCODED_RUSTFLAGS"),
    )
    .output()
    .map_err(|e| PilError::Build(format!("cannot run {}: {e}", cargo.display())))?;
    if !out.status.success() {
        return Err(build_error(&format!("building core for {triple} (cargo -Zbuild-std)"), &out));
    }
    let lib = work.join("sysroot/lib/rustlib").join(triple).join("lib");
    private::create_dir_all(&lib).map_err(|e| PilError::Build(format!("cannot create {}: {e}", lib.display())))?;
    let deps = work.join("target").join(triple).join("release/deps");
    for entry in std::fs::read_dir(&deps).map_err(|e| PilError::Build(format!("{}: {e}", deps.display())))? {
        let entry = entry.map_err(|e| PilError::Build(e.to_string()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let crate_name =
            name.strip_prefix("lib").and_then(|n| n.strip_suffix(".rlib")).and_then(|n| n.rsplit_once('-'));
        if crate_name.is_some_and(|(c, _)| CORE_CRATES.contains(&c)) {
            std::fs::rename(entry.path(), lib.join(&name)).map_err(|e| PilError::Build(format!("{name}: {e}")))?;
        }
    }
    let manifest = manifest_of(&lib).map_err(PilError::Build)?;
    let root = dir.join(format!("{prefix}{}", crate::sha256_hex(manifest.as_bytes())));
    std::fs::rename(work.join("sysroot"), &root)
        .map_err(|e| PilError::Build(format!("cannot install {}: {e}", root.display())))?;
    CHECKED.lock().unwrap_or_else(|p| p.into_inner()).push(root.clone());
    Ok(Some(root))
}

/// The crate root compiled for the chip: the generated `src/lib.rs` (its `forbid(unsafe_code)`
/// taken off for the shim, `no_std` kept), the C-ABI shim, and the panic handler.
pub fn crate_root(lib_rs: &str, prog: &Program) -> String {
    let body: String =
        lib_rs.lines().filter(|l| l.trim() != "#![forbid(unsafe_code)]").map(|l| format!("{l}\n")).collect();
    format!(
        "{body}\n{}\n\
         // rip PIL: nothing in the step is expected to panic; if it did, the step would not\n\
         // answer and the run fails on the link's timeout.\n\
         #[panic_handler]\n\
         fn rip_pil_panic(_: &core::panic::PanicInfo) -> ! {{\n    loop {{}}\n}}\n",
        crate::sil::shim::rust_shim(prog) + &crate::sil::shim::rust_params_shim(prog)
    )
}

/// Compiles the crate root `root_rs` (a file in `dir`) of `prog` for `chip`: `libNAME_rs.a` and
/// `NAME_rs.o`. Returns the two file names.
///
/// # Errors
/// A missing toolchain, or rustc's output when it fails.
pub fn compile_core(chip: Chip, dir: &Path, prog: &Program, root_rs: &str) -> Result<(String, String), PilError> {
    let tool = chip.rust_tool();
    let tc = toolchain(chip.rust_triple()).ok_or(PilError::ToolMissing(tool))?;
    let sysroot = sysroot(&tc, chip)?;
    let (lib, obj) = (format!("lib{}_rs.a", prog.name), format!("{}_rs.o", prog.name));
    for out in [&lib, &obj] {
        private::remove_entry(&dir.join(out)).map_err(|e| PilError::Build(format!("cannot replace {out}: {e}")))?;
    }
    let mut cmd = Command::new(&tc.rustc);
    cmd.current_dir(dir);
    if let Some(s) = &sysroot {
        cmd.arg("--sysroot").arg(s);
    }
    cmd.args(chip.rust_flags())
        .args(["--crate-type", "staticlib", "--edition", "2021", "--cap-lints", "allow"])
        .args(["--crate-name", &format!("{}_rs", prog.name)])
        .arg(format!("--emit=obj={obj},link={lib}"))
        .arg(root_rs);
    let out = crate::cleanup::die_with_parent(&mut cmd)
        .output()
        .map_err(|e| PilError::Build(format!("cannot run {}: {e}", tc.rustc.display())))?;
    if !out.status.success() {
        return Err(build_error(&format!("rustc {root_rs} for {}", chip.rust_triple()), &out));
    }
    Ok((lib, obj))
}
