//! Processor in the loop: the generated controller cross-compiled for an emulated chip, stepped
//! in lockstep with the plant model.
//!
//! [`build`] writes the core of a model, lowered for the chip (its PWM period), with the chip's
//! PIL main (`rip_pil.c`, see [`crate::target::pil_source`]) and compiles it with the flags of
//! the generated Makefile. [`Link`] starts the emulator — QEMU `mps2-an386` for the Cortex-M4F,
//! QEMU `netduinoplus2` (an STM32F405) for the STM32F4, simavr's ATmega328P through `rip_simavr_host` — and speaks the frames over its UART, one
//! line per period. [`PilController`] puts the link behind [`Controller`], so
//! [`rip_model::sim::simulate`] runs the real firmware against the plant; [`run`] does that for
//! a scenario and compares the recorded steps with SIL ([`crate::eval`], the step program in f32)
//! and MIL (the f64 interpreter) on the same inputs.
//!
//! ## What "cycles" means
//! - **atmega328p**: CPU cycles of `NAME_step`, exact, from simavr's cycle counter between the
//!   firmware's two writes to GPIOR0 (the bracket adds 2 cycles: `LDI` + `OUT`).
//! - **cortex-m4**: instructions executed, counted by QEMU under `-icount shift=7` (each
//!   instruction advances virtual time by 128 ns) and read from SysTick (25 MHz: 40 ns a tick):
//!   `instructions = round(ticks · 40 / 128)`, exact to the instruction. QEMU does not model the
//!   M4's pipeline, so this is not clock cycles: a real M4 takes ≥ 1 cycle per instruction, more
//!   for loads, taken branches, VDIV.F32 (14) and flash wait states.
//! - **stm32f4**: the same count on `netduinoplus2`, whose SysTick runs at the 168 MHz HCLK
//!   (5.95 ns a tick): `instructions = round(ticks · 5.95 / 128)`.
//!
//! Both are deterministic: the same run gives the same figures.

mod compare;
pub mod rust;

pub use compare::{Deviation, compare};

use crate::backend::{self, Meta};
use crate::error::CodegenError;
use crate::private;
use crate::program::Program;
use crate::target::{self, atmega328p, cortex_m4, stm32f4};
use crate::tools::{self, Tool};
use crate::{lower, sha256_hex, trace};
use rip_model::ir::{Model, Scenario};
use rip_model::plant::bridge::Actuation;
use rip_model::sim::{self, Controller, Metrics, Probe, RequirementResult, SimError, Trace};
use rip_model::target::TargetDesc;
use rip_model::verdict::Verdict;
use std::fmt;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::time::Instant;

/// QEMU's `-icount` shift: each instruction advances virtual time by 2^7 ns.
pub const ICOUNT_SHIFT: u32 = 7;

/// An emulated chip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chip {
    /// Arm Cortex-M4F on QEMU `mps2-an386`.
    CortexM4,
    /// ATmega328P on simavr.
    Atmega328p,
    /// STM32F407 firmware on QEMU `netduinoplus2` (STM32F405, the same peripheral map).
    Stm32f4,
}

impl Chip {
    /// Every chip.
    pub const ALL: [Chip; 3] = [Chip::CortexM4, Chip::Atmega328p, Chip::Stm32f4];

    /// The chip of target `name` (`cortex-m4`, `atmega328p`, `stm32f4`).
    pub fn from_target(name: &str) -> Option<Chip> {
        match name {
            "cortex-m4" => Some(Chip::CortexM4),
            "atmega328p" => Some(Chip::Atmega328p),
            "stm32f4" => Some(Chip::Stm32f4),
            _ => None,
        }
    }

    /// Its target name.
    pub fn name(self) -> &'static str {
        match self {
            Chip::CortexM4 => "cortex-m4",
            Chip::Atmega328p => "atmega328p",
            Chip::Stm32f4 => "stm32f4",
        }
    }

    /// Its target description.
    pub fn target(self) -> &'static TargetDesc {
        rip_model::target::find(self.name()).expect("the chip's target is built in")
    }

    /// The external tools a PIL run needs, in the order they are used.
    pub fn tools(self) -> &'static [Tool] {
        match self {
            Chip::CortexM4 | Chip::Stm32f4 => &[tools::ARM_GCC, tools::ARM_SIZE, tools::QEMU_ARM],
            Chip::Atmega328p => &[tools::AVR_GCC, tools::AVR_SIZE, tools::GCC, tools::LIBSIMAVR],
        }
    }

    /// The first missing tool, if any.
    pub fn missing_tool(self) -> Option<Tool> {
        self.tools().iter().copied().find(|t| t.find().is_none())
    }

    /// The external tools a PIL run of the core in `lang` needs: the C ones (the PIL main is C),
    /// and for Rust a Rust compiler for the chip.
    pub fn tools_for(self, lang: Lang) -> Vec<Tool> {
        let mut tools = self.tools().to_vec();
        if lang == Lang::Rust {
            tools.push(self.rust_tool());
        }
        tools
    }

    /// The first missing tool for a PIL run in `lang`, if any.
    pub fn missing_tool_for(self, lang: Lang) -> Option<Tool> {
        self.tools_for(lang).into_iter().find(|t| t.find().is_none())
    }

    /// The Rust target triple of the chip.
    pub fn rust_triple(self) -> &'static str {
        match self {
            Chip::CortexM4 | Chip::Stm32f4 => "thumbv7em-none-eabihf",
            Chip::Atmega328p => "avr-none",
        }
    }

    /// The `-C` option naming the chip's CPU, for `core` and the crate alike (`avr-none` needs it).
    pub fn rust_cpu_flag(self) -> &'static str {
        match self {
            Chip::CortexM4 | Chip::Stm32f4 => "target-cpu=cortex-m4",
            Chip::Atmega328p => "target-cpu=atmega328p",
        }
    }

    /// The Rust toolchain this chip needs, as a [`Tool`] (for the skip line and exit code 3).
    pub fn rust_tool(self) -> Tool {
        match self {
            Chip::CortexM4 | Chip::Stm32f4 => tools::RUST_THUMBV7EM,
            Chip::Atmega328p => tools::RUST_AVR,
        }
    }

    /// rustc's flags for the crate: the C build's optimisation (`-O2` on the Cortex-M4F, `-Os`
    /// on the AVR), one codegen unit (so `NAME_rs.o` is the whole core), `panic=abort`. Rust
    /// never contracts `a * b + c` into a fused multiply-add, as `-ffp-contract=off` asks of C.
    /// rustc's `thumbv7em-none-eabihf` keeps a frame pointer (`"frame-pointer": "always"` in its
    /// target spec; `-C force-frame-pointers=no` does not override it): two instructions a step.
    pub fn rust_flags(self) -> [&'static str; 12] {
        let opt = match self {
            Chip::CortexM4 | Chip::Stm32f4 => "opt-level=2",
            Chip::Atmega328p => "opt-level=s",
        };
        [
            "--target",
            self.rust_triple(),
            "-C",
            self.rust_cpu_flag(),
            "-C",
            opt,
            "-C",
            "panic=abort",
            "-C",
            "codegen-units=1",
            "-C",
            "debuginfo=0",
        ]
    }

    fn flags(self) -> (&'static [&'static str], &'static [&'static str], &'static [&'static str]) {
        match self {
            Chip::CortexM4 => (cortex_m4::ARCH_FLAGS, cortex_m4::CFLAGS, cortex_m4::LDFLAGS),
            Chip::Atmega328p => (atmega328p::ARCH_FLAGS, atmega328p::CFLAGS, atmega328p::LDFLAGS),
            Chip::Stm32f4 => (stm32f4::ARCH_FLAGS, stm32f4::CFLAGS, stm32f4::LDFLAGS),
        }
    }

    /// True where the firmware sends SysTick ticks that rip turns into instructions (QEMU).
    pub fn counts_instructions(self) -> bool {
        matches!(self, Chip::CortexM4 | Chip::Stm32f4)
    }

    /// Nanoseconds per SysTick tick on the QEMU boards: the processor clock's period.
    fn tick_ns(self) -> f64 {
        1e9 / self.target().cpu.clock_hz as f64
    }

    fn compiler(self) -> Tool {
        self.tools()[0]
    }

    fn size_tool(self) -> Tool {
        self.tools()[1]
    }
}

/// The language of the controller core in a PIL image (its main is always C). In JSON, `c` or
/// `rust`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Lang {
    /// The generated C core (`NAME.c`).
    #[default]
    C,
    /// The generated `no_std` Rust crate (`src/lib.rs`), behind its C-ABI shim.
    Rust,
}

impl Lang {
    /// `c` or `rust`, as `--lang` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Lang::C => "c",
            Lang::Rust => "rust",
        }
    }

    /// The label of its rows: `PIL` or `PIL-Rust`.
    pub fn label(self) -> &'static str {
        match self {
            Lang::C => "PIL",
            Lang::Rust => "PIL-Rust",
        }
    }
}

impl fmt::Display for Chip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a PIL build or run failed.
#[derive(Debug)]
pub enum PilError {
    /// A tool is not installed.
    ToolMissing(Tool),
    /// The model cannot be generated for the chip.
    Codegen(CodegenError),
    /// Compiling or linking failed (the compiler's output).
    Build(String),
    /// The emulator or the link misbehaved.
    Link(String),
    /// The closed loop failed.
    Sim(SimError),
}

impl fmt::Display for PilError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PilError::ToolMissing(t) => f.write_str(&t.missing()),
            PilError::Codegen(e) => e.fmt(f),
            PilError::Build(m) => write!(f, "the PIL firmware does not build: {m}"),
            PilError::Link(m) => write!(f, "PIL link: {m}"),
            PilError::Sim(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for PilError {}

impl From<CodegenError> for PilError {
    fn from(e: CodegenError) -> Self {
        PilError::Codegen(e)
    }
}

/// Section sizes, bytes, as `size` reports them (Berkeley format).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sizes {
    /// Code and read-only data.
    pub text: u64,
    /// Initialised data (also stored in flash).
    pub data: u64,
    /// Zeroed data.
    pub bss: u64,
}

/// A built PIL firmware.
#[derive(Debug, Clone)]
pub struct Firmware {
    /// The chip.
    pub chip: Chip,
    /// The language of its core.
    pub lang: Lang,
    /// The folder it was built in.
    pub dir: PathBuf,
    /// The PIL ELF.
    pub elf: PathBuf,
    /// The simavr host program (ATmega328P only).
    pub host: Option<PathBuf>,
    /// The step program compiled into it.
    pub program: Program,
    /// The controller core alone (`NAME.o`).
    pub core: Sizes,
    /// The whole PIL ELF.
    pub image: Sizes,
}

fn run_tool(tool: Tool, dir: &Path, args: &[&str]) -> Result<String, PilError> {
    let exe = tool.find().ok_or(PilError::ToolMissing(tool))?;
    let out = crate::cleanup::die_with_parent(&mut Command::new(&exe))
        .current_dir(dir)
        .args(args)
        .output()
        .map_err(|e| PilError::Build(format!("cannot run {}: {e}", exe.display())))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(PilError::Build(format!("{} {}:\n{text}", tool.name, args.join(" "))));
    }
    Ok(text)
}

/// Sizes of `file` by the chip's `size`.
pub fn sizes(chip: Chip, dir: &Path, file: &str) -> Result<Sizes, PilError> {
    let text = run_tool(chip.size_tool(), dir, &[file])?;
    let nums: Vec<u64> = text
        .lines()
        .nth(1)
        .map(|l| l.split_whitespace().take(3).filter_map(|n| n.parse().ok()).collect())
        .unwrap_or_default();
    match nums[..] {
        [text, data, bss] => Ok(Sizes { text, data, bss }),
        _ => Err(PilError::Build(format!("cannot read the sizes of {file}: {text}"))),
    }
}

/// Compiles `sources` (relative to `dir`) for `chip` with the generated Makefile's flags into
/// `out`: objects with `-c`, else a linked ELF.
pub fn compile(chip: Chip, dir: &Path, sources: &[&str], out: &str, link: bool) -> Result<(), PilError> {
    let (arch, cflags, ldflags) = chip.flags();
    let cflags: Vec<&str> = arch.iter().chain(cflags).copied().collect();
    compile_with(chip, dir, &cflags, ldflags, sources, out, link)
}

/// [`compile`] with the flags given: `cflags` before the sources, `ldflags` after them when
/// linking.
pub fn compile_with(
    chip: Chip,
    dir: &Path,
    cflags: &[&str],
    ldflags: &[&str],
    sources: &[&str],
    out: &str,
    link: bool,
) -> Result<(), PilError> {
    let mut args: Vec<&str> = cflags.to_vec();
    if !link {
        args.push("-c");
    }
    args.extend(sources);
    if link {
        args.extend(ldflags);
    }
    args.extend(["-o", out]);
    run_tool(chip.compiler(), dir, &args).map(drop)
}

/// How a PIL firmware is compiled from files already in its folder: the generated Makefile's
/// way ([`Recipe::makefile`]), or another project's (the Uno's PlatformIO layout, whose test
/// reads the flags out of `platformio.ini`). Paths are relative to the folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Recipe {
    /// Arguments before the sources, when compiling and when linking.
    pub cflags: Vec<String>,
    /// Arguments after the sources, when linking.
    pub ldflags: Vec<String>,
    /// The controller core's C file, also compiled alone for its sizes.
    pub core: String,
    /// The other sources of the PIL image: its main first.
    pub sources: Vec<String>,
    /// The simavr host program's C source (ATmega328P).
    pub host: Option<String>,
}

impl Recipe {
    /// The compile flags and the link flags.
    fn flags(&self) -> (Vec<&str>, Vec<&str>) {
        (self.cflags.iter().map(String::as_str).collect(), self.ldflags.iter().map(String::as_str).collect())
    }

    /// The generated Makefile's `make pil` (and `make host`) for `program`.
    pub fn makefile(chip: Chip, program: &Program) -> Recipe {
        let (arch, cflags, ldflags) = chip.flags();
        let owned = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let mut cflags: Vec<String> = owned(arch).into_iter().chain(owned(cflags)).collect();
        let mut sources = vec!["rip_pil.c".to_string()];
        if program.link.is_some() {
            sources.push("rip_link.c".into());
        }
        match chip {
            Chip::CortexM4 => sources.push("startup.c".into()),
            // The emulator switch of rip_clock.c: QEMU never sets the RCC's ready flags.
            Chip::Stm32f4 => {
                cflags.push(stm32f4::PIL_DEFINE.into());
                sources.extend(["rip_clock.c".to_string(), "startup.c".to_string()]);
            }
            Chip::Atmega328p => {}
        }
        Recipe {
            cflags,
            ldflags: owned(ldflags),
            core: format!("{}.c", program.name),
            sources,
            host: (chip == Chip::Atmega328p).then(|| "rip_simavr_host.c".to_string()),
        }
    }
}

/// The files of the PIL build of `model` for `chip`: the core lowered for the chip and its PIL
/// main, port header and (Cortex-M4, STM32F4) start-up and memory map (and the STM32F4's clock
/// set-up and register header: the PIL build runs the clock tree as the board does). Unlike `rip gen`, the model's
/// channel and pin names are not checked against the chip: the PIL build reads no peripheral.
pub fn files(model: &Model, model_bytes: &[u8], chip: Chip) -> Result<(Program, Vec<(String, String)>), CodegenError> {
    let target = chip.target();
    let meta = meta(model_bytes, chip);
    let plan = target::Plan::for_target(target)?;
    let program = lower::lower(model, plan.info().as_ref())?;
    let mut marked = backend::c::core(&program, &meta);
    marked.push(trace::Marked { path: "rip_pil.c".into(), text: target::pil_source(&program, &meta) });
    let link_port = match chip {
        Chip::CortexM4 | Chip::Stm32f4 => cortex_m4::LINK_PORT_H,
        Chip::Atmega328p => atmega328p::LINK_PORT_H,
    };
    marked.extend(target::link::files(&program, &meta, link_port, None));
    match chip {
        Chip::CortexM4 => {
            for (path, text) in [
                ("rip_pil_port.h", cortex_m4::PIL_PORT_H),
                ("startup.c", cortex_m4::STARTUP_C),
                ("mps2-an386.ld", cortex_m4::LINKER),
            ] {
                marked.push(trace::Marked { path: path.into(), text: text.into() });
            }
        }
        Chip::Atmega328p => {
            for (path, text) in
                [("rip_pil_port.h", atmega328p::PIL_PORT_H), ("rip_simavr_host.c", atmega328p::SIMAVR_HOST_C)]
            {
                marked.push(trace::Marked { path: path.into(), text: text.into() });
            }
        }
        Chip::Stm32f4 => {
            marked.push(trace::Marked { path: "rip_pil_port.h".into(), text: stm32f4::PIL_PORT_H.into() });
            marked.extend(stm32f4::board_files(target, meta.version)?);
        }
    }
    let header = trace::TraceHeader { file: program.file.clone(), sha256: meta.sha256.clone(), target: meta.target };
    let (files, _) = trace::collect(model, &header, marked, &program);
    let files =
        files.into_iter().map(|f| (f.path, String::from_utf8(f.contents).expect("generated text is UTF-8"))).collect();
    Ok((program, files))
}

/// Writes and builds the PIL firmware of `model` for `chip` in `dir` (created; files in it are
/// replaced; `pil.json` marks it as rip's). A file or link already at a name it writes, the compilers' outputs included, is
/// removed first, never written through ([`private::replace_file`]).
pub fn build(model: &Model, model_bytes: &[u8], chip: Chip, dir: &Path) -> Result<Firmware, PilError> {
    if let Some(t) = chip.missing_tool() {
        return Err(PilError::ToolMissing(t));
    }
    let program = write_files(model, model_bytes, chip, dir)?;
    let recipe = Recipe::makefile(chip, &program);
    compile_firmware(chip, dir, program, &recipe)
}

/// [`build`] with the generated Rust crate as the core: the same files and PIL main, plus the
/// crate root `NAME_rs.rs` ([`rust::crate_root`]), linked into `firmware-pil-rust.elf`.
pub fn build_rust(model: &Model, model_bytes: &[u8], chip: Chip, dir: &Path) -> Result<Firmware, PilError> {
    if let Some(t) = chip.missing_tool_for(Lang::Rust) {
        return Err(PilError::ToolMissing(t));
    }
    let program = write_files(model, model_bytes, chip, dir)?;
    let meta = meta(model_bytes, chip);
    let lib_rs = backend::rust::lib_rs(&program, &meta);
    let header = trace::TraceHeader { file: program.file.clone(), sha256: meta.sha256.clone(), target: meta.target };
    let (mut crate_files, _) = trace::collect(model, &header, vec![lib_rs], &program);
    let lib_rs = String::from_utf8(crate_files.remove(0).contents).expect("generated text is UTF-8");
    let root = format!("{}_rs.rs", program.name);
    private::replace_file(&dir.join(&root), rust::crate_root(&lib_rs, &program).as_bytes())
        .map_err(|e| PilError::Build(format!("cannot write {root}: {e}")))?;
    let recipe = Recipe::makefile(chip, &program);
    compile_rust_firmware(chip, dir, program, &recipe, &root)
}

fn meta(model_bytes: &[u8], chip: Chip) -> Meta {
    Meta { version: env!("CARGO_PKG_VERSION"), sha256: sha256_hex(model_bytes), target: chip.target().name.clone() }
}

/// Writes the files of the PIL build ([`files`]) and `pil.json` into `dir`.
fn write_files(model: &Model, model_bytes: &[u8], chip: Chip, dir: &Path) -> Result<Program, PilError> {
    let (program, files) = files(model, model_bytes, chip)?;
    std::fs::create_dir_all(dir).map_err(|e| PilError::Build(format!("cannot create {}: {e}", dir.display())))?;
    // The mark that rip made the folder (a later run may replace it), and what it holds.
    let marker = serde_json::json!({ "generator": "rip", "model": model.name, "chip": chip.name() });
    let marker = ("pil.json".to_string(), serde_json::to_string_pretty(&marker).expect("JSON") + "\n");
    for (path, text) in files.iter().chain([&marker]) {
        crate::emit::check_relative_path(path)?;
        private::replace_file(&dir.join(path), text.as_bytes())
            .map_err(|e| PilError::Build(format!("cannot write {path}: {e}")))?;
    }
    Ok(program)
}

/// Compiles the PIL firmware of `program` for `chip` from the files in `dir` as `recipe` says:
/// the core alone (`NAME.o`, for its sizes), then the image `firmware-pil.elf`, and the simavr
/// host program. Outputs already there are removed first, never written through.
pub fn compile_firmware(chip: Chip, dir: &Path, program: Program, recipe: &Recipe) -> Result<Firmware, PilError> {
    let core_o = format!("{}.o", program.name);
    remove_outputs(dir, &[core_o.as_str(), "firmware-pil.elf"])?;
    let (cflags, ldflags) = recipe.flags();
    compile_with(chip, dir, &cflags, &ldflags, &[&recipe.core], &core_o, false)?;
    link_image(chip, dir, program, recipe, Lang::C, &core_o, &[&core_o], "firmware-pil.elf")
}

/// [`compile_firmware`] with the Rust crate root `root_rs` (in `dir`) as the core, linked into
/// `firmware-pil-rust.elf`: the crate's object `NAME_rs.o` (also for the core's sizes), then the
/// C library's maths (`-lm`), then `libNAME_rs.a` for what else of `core` the crate calls. So the
/// float routines the AVR does in software are avr-libc's for both cores, as a C project links
/// them, and the comparison is of the generated code; `compiler_builtins`' own (generic Rust,
/// about twice the cycles on the AVR) would otherwise come first from the static library.
pub fn compile_rust_firmware(
    chip: Chip,
    dir: &Path,
    program: Program,
    recipe: &Recipe,
    root_rs: &str,
) -> Result<Firmware, PilError> {
    remove_outputs(dir, &["firmware-pil-rust.elf"])?;
    let (lib, obj) = rust::compile_core(chip, dir, &program, root_rs)?;
    link_image(chip, dir, program, recipe, Lang::Rust, &obj, &[&obj, "-lm", &lib], "firmware-pil-rust.elf")
}

/// The compilers and the linker open their outputs without O_EXCL: clear the way first.
fn remove_outputs(dir: &Path, outputs: &[&str]) -> Result<(), PilError> {
    for out in outputs.iter().chain(&["rip_simavr_host"]) {
        private::remove_entry(&dir.join(out)).map_err(|e| PilError::Build(format!("cannot replace {out}: {e}")))?;
    }
    Ok(())
}

/// Links the recipe's sources with the compiled `core` into `elf`, builds the simavr host, and
/// reads the sizes (of the core object `core_o`, and of the image).
#[allow(clippy::too_many_arguments)]
fn link_image(
    chip: Chip,
    dir: &Path,
    program: Program,
    recipe: &Recipe,
    lang: Lang,
    core_o: &str,
    core: &[&str],
    elf: &str,
) -> Result<Firmware, PilError> {
    let (cflags, ldflags) = recipe.flags();
    let mut sources: Vec<&str> = recipe.sources.iter().map(String::as_str).collect();
    sources.extend(core);
    compile_with(chip, dir, &cflags, &ldflags, &sources, elf, true)?;
    let host = match &recipe.host {
        None => None,
        Some(src) => {
            run_tool(tools::GCC, dir, &["-O2", src, "-lsimavr", "-o", "rip_simavr_host"])?;
            Some(dir.join("rip_simavr_host"))
        }
    };
    Ok(Firmware {
        chip,
        lang,
        core: sizes(chip, dir, core_o)?,
        image: sizes(chip, dir, elf)?,
        elf: dir.join(elf),
        dir: dir.to_path_buf(),
        host,
        program,
    })
}

/// A running emulator with the PIL firmware, and its frames.
#[derive(Debug)]
pub struct Link {
    chip: Chip,
    child: Child,
    stdin: ChildStdin,
    /// Lines from the emulator, read on a thread of their own so that a read can time out.
    lines: std::sync::mpsc::Receiver<std::io::Result<String>>,
    outputs: usize,
}

/// How long one frame may take to come back: a step takes microseconds to milliseconds of
/// emulated time; an emulator silent this long has hung.
pub const LINK_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(20);

impl Link {
    /// Starts the emulator on `fw` and waits for the firmware's hello.
    pub fn start(fw: &Firmware) -> Result<Link, PilError> {
        let mut cmd = match fw.chip {
            Chip::CortexM4 | Chip::Stm32f4 => {
                let qemu = tools::QEMU_ARM.find().ok_or(PilError::ToolMissing(tools::QEMU_ARM))?;
                let mut c = Command::new(qemu);
                // netduinoplus2 connects its first serial port to USART1.
                let board = if fw.chip == Chip::Stm32f4 { "netduinoplus2" } else { "mps2-an386" };
                c.args(["-M", board, "-display", "none", "-monitor", "none", "-serial", "stdio"])
                    .arg("-icount")
                    .arg(format!("shift={ICOUNT_SHIFT}"))
                    .arg("-kernel")
                    .arg(&fw.elf);
                c
            }
            Chip::Atmega328p => {
                let host = fw.host.as_ref().ok_or_else(|| PilError::Link("no simavr host program".into()))?;
                let mut c = Command::new(host);
                c.arg(&fw.elf);
                c
            }
        };
        // A group of its own, so that stopping rip stops the emulator and anything it started;
        // killed with rip even by SIGKILL, which no handler sees.
        use std::os::unix::process::CommandExt;
        let mut child = crate::cleanup::die_with_parent(&mut cmd)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .map_err(|e| PilError::Link(format!("cannot start the emulator: {e}")))?;
        crate::cleanup::register_group(child.id());
        let stdin = child.stdin.take().expect("piped");
        let mut stdout = BufReader::new(child.stdout.take().expect("piped"));
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            loop {
                let mut line = String::new();
                match stdout.read_line(&mut line) {
                    Ok(0) => break,
                    Ok(_) => {
                        if tx.send(Ok(line)).is_err() {
                            break;
                        }
                    }
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        break;
                    }
                }
            }
        });
        let mut link = Link { chip: fw.chip, child, stdin, lines, outputs: fw.program.outputs.len() };
        // simavr's ELF loader prints a line or two on stdout before the firmware runs.
        let mut hello = link.read()?;
        for _ in 0..8 {
            if hello.starts_with("H ") {
                break;
            }
            hello = link.read()?;
        }
        if hello != format!("H {}", fw.program.name) {
            return Err(PilError::Link(format!("expected the firmware's hello, got {hello:?}")));
        }
        Ok(link)
    }

    fn read(&mut self) -> Result<String, PilError> {
        use std::sync::mpsc::RecvTimeoutError;
        match self.lines.recv_timeout(LINK_TIMEOUT) {
            Ok(Ok(line)) => Ok(line.trim_end().to_string()),
            Ok(Err(e)) => Err(PilError::Link(format!("read: {e}"))),
            Err(RecvTimeoutError::Disconnected) => Err(PilError::Link("the emulator closed the link".into())),
            Err(RecvTimeoutError::Timeout) => Err(PilError::Link(format!(
                "the emulator did not answer within {} s; it was stopped",
                LINK_TIMEOUT.as_secs()
            ))),
        }
    }

    fn send(&mut self, frame: &str) -> Result<(), PilError> {
        self.stdin
            .write_all(frame.as_bytes())
            .and_then(|()| self.stdin.flush())
            .map_err(|e| PilError::Link(format!("write: {e}")))
    }

    fn exchange(&mut self, frame: &str, tag: char) -> Result<Vec<u64>, PilError> {
        self.send(frame)?;
        let reply = self.read()?;
        let mut fields = reply.split(' ');
        if fields.next() != Some(tag.encode_utf8(&mut [0; 4])) {
            return Err(PilError::Link(format!("sent {:?}, got {reply:?}", frame.trim_end())));
        }
        fields.map(|f| f.parse().map_err(|_| PilError::Link(format!("bad field in {reply:?}")))).collect()
    }

    /// `NAME_init` on the chip.
    pub fn init(&mut self) -> Result<(), PilError> {
        self.exchange("I\n", 'I').map(drop)
    }

    /// One step with `raw` inputs (program order); returns the outputs (program order; bools as
    /// 0/1) and the step's cycles (see the module docs for their meaning).
    pub fn step(&mut self, raw: &[i64]) -> Result<(Vec<i64>, u64), PilError> {
        let mut frame = String::from("S");
        for r in raw {
            frame.push_str(&format!(" {r}"));
        }
        frame.push('\n');
        if frame.len() > 63 {
            return Err(PilError::Link(format!("a frame of {} bytes exceeds the firmware's 63", frame.len())));
        }
        let fields = self.exchange(&frame, 'A')?;
        if fields.len() != self.outputs + 1 {
            return Err(PilError::Link(format!("expected {} outputs and the cycles, got {fields:?}", self.outputs)));
        }
        let raw_cycles = fields[self.outputs];
        let cycles = if self.chip.counts_instructions() {
            (raw_cycles as f64 * self.chip.tick_ns() / f64::from(1u32 << ICOUNT_SHIFT)).round() as u64
        } else {
            raw_cycles
        };
        Ok((fields[..self.outputs].iter().map(|&v| v as i64).collect(), cycles))
    }

    /// Hands `bytes` to the firmware's rip link (`rip_link_receive`) and returns every byte it
    /// had queued to send: the hello, telemetry and answers. Only a firmware built with a link
    /// (a model with a `telemetry` rate) takes the `L` frame; others answer `E`.
    pub fn link_bytes(&mut self, bytes: &[u8]) -> Result<Vec<u8>, PilError> {
        // The firmware's line buffer holds 63 characters: "L" and 30 bytes of hex.
        let mut chunks: Vec<&[u8]> = bytes.chunks(30).collect();
        if chunks.is_empty() {
            chunks.push(&[]);
        }
        let mut answer = Vec::new();
        for chunk in chunks {
            let mut frame = String::from("L");
            for b in chunk {
                frame.push_str(&format!("{b:02x}"));
            }
            frame.push('\n');
            self.send(&frame)?;
            let reply = self.read()?;
            let hex = reply.strip_prefix('L').ok_or_else(|| {
                PilError::Link(format!("sent link bytes, got {reply:?} (a firmware without the link?)"))
            })?;
            if hex.len() % 2 != 0 {
                return Err(PilError::Link(format!("an odd number of hex digits in {reply:?}")));
            }
            for i in (0..hex.len()).step_by(2) {
                let b = u8::from_str_radix(&hex[i..i + 2], 16)
                    .map_err(|_| PilError::Link(format!("bad hex in {reply:?}")))?;
                answer.push(b);
            }
        }
        Ok(answer)
    }

    /// Stack bytes used since the firmware started (by painting).
    pub fn stack_bytes(&mut self) -> Result<u64, PilError> {
        let f = self.exchange("Q\n", 'Q')?;
        f.first().copied().ok_or_else(|| PilError::Link("no stack figure".into()))
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        crate::cleanup::kill_group(self.child.id());
        let _ = self.child.kill();
        let _ = self.child.wait();
        crate::cleanup::unregister_group(self.child.id());
    }
}

/// One recorded PIL step.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The plant's counts (plant sensor order).
    pub counts: Vec<i32>,
    /// The inputs sent (program order).
    pub raw: Vec<i64>,
    /// The outputs received (program order).
    pub outputs: Vec<i64>,
    /// The step's cycles.
    pub cycles: u64,
}

/// The PIL firmware as the plant's [`Controller`]. A link failure turns the motor off and is
/// kept in [`PilController::error`]; check it after the run.
#[derive(Debug)]
pub struct PilController<'p> {
    link: Link,
    prog: &'p Program,
    /// For each program input, the plant sensor wired to it.
    order: Vec<usize>,
    /// Every step so far.
    pub records: Vec<Record>,
    /// The first link failure, if any.
    pub error: Option<PilError>,
}

/// For each input of `prog`, the index of the plant sensor on its channel.
pub fn input_order(model: &Model, prog: &Program) -> Result<Vec<usize>, String> {
    let plant = model.plant.as_ref().ok_or_else(|| format!("model `{}` has no [plant]", model.name))?;
    (0..prog.inputs.len())
        .map(|f| {
            let s = prog.sensors.iter().find(|s| s.field == f).ok_or("an input without a sensor")?;
            plant
                .sensors
                .iter()
                .position(|p| p.channel == s.channel)
                .ok_or_else(|| format!("no plant sensor is wired to `{}`", s.channel))
        })
        .collect()
}

/// The actuation of `prog`'s first bridge from its outputs (program order).
pub fn actuation(prog: &Program, outputs: &[i64]) -> Actuation {
    match prog.bridges.first() {
        None => Actuation::OFF,
        Some(b) => {
            let period = match prog.params[b.period].value {
                crate::program::Value::U16(n) => f64::from(n),
                _ => 1.0,
            };
            Actuation { in1: outputs[b.a] != 0, in2: outputs[b.b] != 0, duty: outputs[b.duty] as f64 / period }
        }
    }
}

impl<'p> PilController<'p> {
    /// The controller on `link`, running `prog`, wired to `model`'s plant.
    pub fn new(model: &Model, prog: &'p Program, link: Link) -> Result<Self, PilError> {
        let order = input_order(model, prog).map_err(PilError::Link)?;
        Ok(PilController { link, prog, order, records: Vec::new(), error: None })
    }

    /// The link, for the stack figure after a run.
    pub fn link(&mut self) -> &mut Link {
        &mut self.link
    }

    /// The program the firmware runs.
    pub fn program(&self) -> &Program {
        self.prog
    }
}

impl Controller for PilController<'_> {
    fn reset(&mut self) {
        self.records.clear();
        if let Err(e) = self.link.init() {
            self.error.get_or_insert(e);
        }
    }

    fn step(&mut self, counts: &[i32]) -> Actuation {
        if self.error.is_some() {
            return Actuation::OFF;
        }
        let raw: Vec<i64> = self.order.iter().map(|&i| i64::from(counts[i])).collect();
        match self.link.step(&raw) {
            Ok((outputs, cycles)) => {
                let act = actuation(self.prog, &outputs);
                self.records.push(Record { counts: counts.to_vec(), raw, outputs, cycles });
                act
            }
            Err(e) => {
                self.error = Some(e);
                Actuation::OFF
            }
        }
    }

    fn probe(&self) -> Probe {
        Probe::default()
    }
}

/// Cycles per step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CycleStats {
    /// Fewest.
    pub min: u64,
    /// Median (the lower of the middle two).
    pub median: u64,
    /// Most.
    pub max: u64,
}

impl CycleStats {
    /// Of `cycles` (zeros when empty).
    pub fn of(cycles: &[u64]) -> Self {
        let mut c = cycles.to_vec();
        c.sort_unstable();
        if c.is_empty() {
            return CycleStats::default();
        }
        CycleStats { min: c[0], median: c[(c.len() - 1) / 2], max: c[c.len() - 1] }
    }
}

/// The result of [`run`].
#[derive(Debug, Clone)]
pub struct PilRun {
    /// The chip.
    pub chip: Chip,
    /// The language of the core that ran.
    pub lang: Lang,
    /// The scenario's name.
    pub scenario: String,
    /// Steps run.
    pub steps: usize,
    /// Every step, in order.
    pub records: Vec<Record>,
    /// Cycles per step.
    pub cycles: CycleStats,
    /// The controller core's sections.
    pub core: Sizes,
    /// The PIL image's sections.
    pub image: Sizes,
    /// Stack high-water of the PIL firmware (its `main` included), bytes.
    pub stack_bytes: u64,
    /// Against SIL and MIL on the same inputs.
    pub deviation: Deviation,
    /// The equivalence verdict: bit-identical to SIL on the Cortex-M4F (both boards); within the tolerance of
    /// MIL on the ATmega328P.
    pub equivalence: Verdict,
    /// The closed-loop trace.
    pub trace: Trace,
    /// The trace's metrics, computed as MIL's are.
    pub metrics: Metrics,
    /// The scenario's requirements against those metrics.
    pub requirements: Vec<RequirementResult>,
    /// The behaviour verdict of the firmware in closed loop.
    pub behaviour: Verdict,
    /// Wall time of the closed loop (emulator start to stack query), s.
    pub wall_seconds: f64,
}

/// Builds the PIL firmware of `model` for `chip` in `dir`, runs `scenario` in closed loop with
/// the plant, and compares the steps with SIL and MIL.
pub fn run(model: &Model, model_bytes: &[u8], chip: Chip, scenario: &Scenario, dir: &Path) -> Result<PilRun, PilError> {
    if model.plant.is_none() {
        // Before building: there is nothing to run the firmware against.
        return Err(PilError::Link(format!("model `{}` has no [plant] to run against", model.name)));
    }
    let fw = build(model, model_bytes, chip, dir)?;
    run_firmware(model, &fw, scenario)
}

/// Runs `scenario` in closed loop on the built firmware `fw` and compares its steps with SIL
/// and MIL, as [`run`] does after building.
pub fn run_firmware(model: &Model, fw: &Firmware, scenario: &Scenario) -> Result<PilRun, PilError> {
    let chip = fw.chip;
    let plant = model
        .plant
        .as_ref()
        .ok_or_else(|| PilError::Link(format!("model `{}` has no [plant] to run against", model.name)))?;
    let started = Instant::now();
    let link = Link::start(fw)?;
    let mut ctl = PilController::new(model, &fw.program, link)?;
    let trace = sim::simulate(plant, scenario, model.period, &mut ctl).map_err(PilError::Sim)?;
    if let Some(e) = ctl.error.take() {
        return Err(e);
    }
    let stack_bytes = ctl.link().stack_bytes()?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let records = std::mem::take(&mut ctl.records);
    let deviation = compare(model, &fw.program, &records).map_err(PilError::Link)?;
    let equivalence = match chip {
        Chip::CortexM4 | Chip::Stm32f4 => Verdict::check(deviation.sil_steps_differing == 0, || {
            format!(
                "{} of {} steps differ from SIL, first at step {}",
                deviation.sil_steps_differing,
                records.len(),
                deviation.sil_first_step.unwrap_or(0)
            )
        }),
        Chip::Atmega328p => Verdict::check(deviation.mil_within_tolerance(), || {
            format!(
                "outside the MIL tolerance from step {} (duty deviation {:.2e}, tolerance {:.2e}; {} direction mismatches)",
                deviation.mil_first_step.unwrap_or(0),
                deviation.mil_max_duty,
                deviation.mil_duty_tolerance,
                deviation.mil_direction_steps
            )
        }),
    };
    let metrics = Metrics::compute(&trace, rip_model::analyze::gate_tilt_limit(model));
    let requirements = rip_model::sim::check_requirements(&scenario.requirements, &metrics);
    let behaviour = rip_model::sim::behaviour_of(&metrics, &requirements);
    let cycles = CycleStats::of(&records.iter().map(|r| r.cycles).collect::<Vec<_>>());
    Ok(PilRun {
        chip,
        lang: fw.lang,
        scenario: scenario.name.clone(),
        steps: records.len(),
        records,
        cycles,
        core: fw.core,
        image: fw.image,
        stack_bytes,
        deviation,
        equivalence,
        trace,
        metrics,
        requirements,
        behaviour,
        wall_seconds,
    })
}

/// PIL-Rust and PIL-C of one model on one chip and scenario ([`run_rust`]).
#[derive(Debug, Clone)]
pub struct RustPilRun {
    /// The Rust core's run. Its equivalence verdict: every step bit-identical to PIL-C (inputs
    /// sent and outputs received), and PIL-C's own verdict (against SIL or MIL) held.
    pub rust: PilRun,
    /// The C core's run on the same chip: the reference, and the figures beside Rust's.
    pub c: PilRun,
    /// Steps whose inputs or outputs differ between the two runs (a step one run lacks counts).
    pub steps_differing: usize,
    /// The first of them.
    pub first_step: Option<usize>,
}

/// Steps where `a` and `b` differ (inputs or outputs), and the first of them.
pub fn records_differing(a: &[Record], b: &[Record]) -> (usize, Option<usize>) {
    let n = a.len().max(b.len());
    let differs = |k: usize| match (a.get(k), b.get(k)) {
        (Some(x), Some(y)) => x.raw != y.raw || x.outputs != y.outputs,
        _ => true,
    };
    let steps: Vec<usize> = (0..n).filter(|&k| differs(k)).collect();
    (steps.len(), steps.first().copied())
}

/// The equivalence verdict of a PIL-Rust run whose steps are `rust` against the PIL-C run `c` of
/// the same chip and scenario: every step bit-identical (inputs and outputs), and PIL-C's own
/// verdict held. Also returns the steps differing and the first of them.
pub fn rust_equivalence(rust: &[Record], c: &PilRun) -> (Verdict, usize, Option<usize>) {
    let (steps_differing, first_step) = records_differing(rust, &c.records);
    let identical = Verdict::check(steps_differing == 0, || {
        format!(
            "{steps_differing} of {} steps differ from PIL-C on {}, first at step {}",
            rust.len().max(c.records.len()),
            c.chip,
            first_step.unwrap_or(0)
        )
    });
    let verdict = Verdict::combine(
        [("bit-identical to PIL-C".to_string(), identical), ("PIL-C".to_string(), c.equivalence.clone())],
        "nothing compared",
    );
    (verdict, steps_differing, first_step)
}

/// Builds the PIL firmware of `model` for `chip` twice in `dir`, with the C core and with the
/// Rust crate, runs `scenario` on each and compares them step by step.
pub fn run_rust(
    model: &Model,
    model_bytes: &[u8],
    chip: Chip,
    scenario: &Scenario,
    dir: &Path,
) -> Result<RustPilRun, PilError> {
    if model.plant.is_none() {
        return Err(PilError::Link(format!("model `{}` has no [plant] to run against", model.name)));
    }
    if let Some(t) = chip.missing_tool_for(Lang::Rust) {
        return Err(PilError::ToolMissing(t));
    }
    let c_fw = build(model, model_bytes, chip, dir)?;
    let c = run_firmware(model, &c_fw, scenario)?;
    run_rust_beside(model, model_bytes, scenario, dir, c)
}

/// PIL-Rust beside the finished PIL-C run `c` of `model` on `scenario`, built in the folder `c`
/// was built in (`dir`), and compared with it ([`rust_equivalence`]).
pub fn run_rust_beside(
    model: &Model,
    model_bytes: &[u8],
    scenario: &Scenario,
    dir: &Path,
    c: PilRun,
) -> Result<RustPilRun, PilError> {
    let rust_fw = build_rust(model, model_bytes, c.chip, dir)?;
    let mut rust = run_firmware(model, &rust_fw, scenario)?;
    let (verdict, steps_differing, first_step) = rust_equivalence(&rust.records, &c);
    rust.equivalence = verdict;
    Ok(RustPilRun { rust, c, steps_differing, first_step })
}

/// One processor-in-the-loop run, as `rip verify --json`, `rip build` and the report list it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PilRow {
    /// Chip name.
    pub chip: String,
    /// The language of the core: `c`, or `rust` (its equivalence is against PIL-C).
    pub lang: Lang,
    /// Scenario name.
    pub scenario: String,
    /// Steps run.
    pub steps: usize,
    /// What `cycles` counts: exact CPU cycles (ATmega328P, simavr) or executed instructions
    /// (Cortex-M4F under QEMU, which does not model the pipeline).
    pub cycles_unit: &'static str,
    /// Cycles per step: min, median, max.
    pub cycles: [u64; 3],
    /// The chip's core clock, Hz.
    pub clock_hz: u64,
    /// The median and max step as a share of the control period at that clock (0.01 = 1 %;
    /// for instructions, at one instruction per cycle, a lower bound).
    pub period_share: [f64; 2],
    /// The controller core's `.text`, `.data`, `.bss`, bytes.
    pub core: [u64; 3],
    /// Stack high-water, bytes.
    pub stack: u64,
    /// The run's metrics, as MIL's (`rip sim --json` keys).
    pub metrics: serde_json::Value,
    /// The scenario's requirements against them.
    pub requirements: Vec<serde_json::Value>,
    /// The behaviour verdict.
    pub behaviour: Verdict,
    /// The equivalence verdict (against SIL and MIL on the same inputs).
    pub equivalence: Verdict,
}

impl PilRow {
    /// `PIL cortex-m4`, `PIL-Rust cortex-m4`: how verdicts and reports name the run.
    pub fn label(&self) -> String {
        format!("{} {}", self.lang.label(), self.chip)
    }

    /// What its equivalence verdict compares against.
    pub fn reference(&self) -> &'static str {
        match self.lang {
            Lang::C => "SIL/MIL",
            Lang::Rust => "PIL-C",
        }
    }
}

impl PilRun {
    /// The run as a [`PilRow`], with the share of `period` (s) that a step takes.
    pub fn row(&self, period: f64) -> PilRow {
        let clock_hz = self.chip.target().cpu.clock_hz;
        let budget = clock_hz as f64 * period;
        PilRow {
            chip: self.chip.name().to_string(),
            lang: self.lang,
            scenario: self.scenario.clone(),
            steps: self.steps,
            cycles_unit: if self.chip.counts_instructions() { "instructions" } else { "cycles" },
            cycles: [self.cycles.min, self.cycles.median, self.cycles.max],
            clock_hz,
            period_share: [self.cycles.median as f64 / budget, self.cycles.max as f64 / budget],
            core: [self.core.text, self.core.data, self.core.bss],
            stack: self.stack_bytes,
            metrics: self.metrics.to_json(),
            requirements: self.requirements.iter().map(RequirementResult::to_json).collect(),
            behaviour: self.behaviour.clone(),
            equivalence: self.equivalence.clone(),
        }
    }
}
