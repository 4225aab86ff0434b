//! External tools (compilers, `size`): finding them, and the rule for tests that need them.
//!
//! One place for the policy of DESIGN.md: a missing tool is an error where the environment
//! requires tools (`RIP_REQUIRE_TOOLS=1`, as CI sets it), and elsewhere a test that needs it
//! prints one line, `skipped: <tool> missing (apt-get install <pkg>)`, and passes.

use std::path::PathBuf;

/// A tool and the Debian package that provides it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tool {
    /// Executable name (or what is looked for, as [`Tool::probe`] says).
    pub name: &'static str,
    /// Debian package.
    pub package: &'static str,
    /// How it is found.
    pub probe: Probe,
}

/// How a [`Tool`] is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Probe {
    /// An executable of that name on `PATH`.
    Path,
    /// A header under `/usr/include` or `/usr/local/include`.
    Header,
    /// A Rust compiler that builds `core` for this target triple ([`crate::pil::rust::toolchain`]).
    RustTarget(&'static str),
}

/// The host C compiler.
pub const GCC: Tool = Tool::program("gcc", "gcc");
/// The Arm cross compiler (with newlib for a bare-metal libc).
pub const ARM_GCC: Tool = Tool::program("arm-none-eabi-gcc", "gcc-arm-none-eabi libnewlib-arm-none-eabi");
/// The AVR cross compiler (with avr-libc).
pub const AVR_GCC: Tool = Tool::program("avr-gcc", "gcc-avr avr-libc");
/// Arm `size`.
pub const ARM_SIZE: Tool = Tool::program("arm-none-eabi-size", "binutils-arm-none-eabi");
/// AVR `size`.
pub const AVR_SIZE: Tool = Tool::program("avr-size", "binutils-avr");
/// QEMU for Arm boards (the Cortex-M4F's `mps2-an386`).
pub const QEMU_ARM: Tool = Tool::program("qemu-system-arm", "qemu-system-arm");
/// simavr's library headers, for the PIL host program.
pub const LIBSIMAVR: Tool = Tool { name: "simavr/sim_avr.h", package: "libsimavr-dev", probe: Probe::Header };
/// The packages of a Rust compiler with its library source, for `-Zbuild-std` (Debian's Rust 1.96).
const RUST_CROSS_PACKAGES: &str = "rustc-web rust-web-src cargo-web";
/// Rust for the Cortex-M4F (the `thumbv7em-none-eabihf` target's `core`).
pub const RUST_THUMBV7EM: Tool = Tool {
    name: "rustc for thumbv7em-none-eabihf",
    package: RUST_CROSS_PACKAGES,
    probe: Probe::RustTarget("thumbv7em-none-eabihf"),
};
/// Rust for the ATmega328P (the `avr-none` target's `core`).
pub const RUST_AVR: Tool =
    Tool { name: "rustc for avr-none", package: RUST_CROSS_PACKAGES, probe: Probe::RustTarget("avr-none") };

impl Tool {
    /// An executable on `PATH` from Debian `package`.
    pub const fn program(name: &'static str, package: &'static str) -> Tool {
        Tool { name, package, probe: Probe::Path }
    }

    /// The executable on `PATH` (the header, the Rust compiler), if any.
    pub fn find(&self) -> Option<PathBuf> {
        match self.probe {
            Probe::Header => ["/usr/include", "/usr/local/include"]
                .iter()
                .map(|d| std::path::Path::new(d).join(self.name))
                .find(|p| p.is_file()),
            Probe::Path => {
                let path = std::env::var_os("PATH")?;
                std::env::split_paths(&path).map(|d| d.join(self.name)).find(|p| p.is_file())
            }
            Probe::RustTarget(triple) => crate::pil::rust::toolchain(triple).map(|t| t.rustc.clone()),
        }
    }

    /// `<tool> missing (apt-get install <pkg>)`: why something needing it was not run.
    pub fn missing(&self) -> String {
        format!("{} missing (apt-get install {})", self.name, self.package)
    }

    /// The line a test prints when it skips for want of this tool.
    pub fn skip_line(&self) -> String {
        format!("skipped: {}", self.missing())
    }
}

/// True when missing tools must fail (`RIP_REQUIRE_TOOLS=1`).
pub fn tools_required() -> bool {
    std::env::var("RIP_REQUIRE_TOOLS").is_ok_and(|v| v == "1")
}

/// For tests: the tool's path, or `None` after printing the skip line. Panics (failing the test)
/// when the tool is missing and [`tools_required`].
pub fn require_or_skip(tool: Tool) -> Option<PathBuf> {
    match tool.find() {
        Some(p) => Some(p),
        None if tools_required() => {
            panic!("{} missing and RIP_REQUIRE_TOOLS=1 (apt-get install {})", tool.name, tool.package)
        }
        None => {
            println!("{}", tool.skip_line());
            None
        }
    }
}
