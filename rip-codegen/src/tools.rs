//! External tools (compilers, `size`): finding them, and the rule for tests that need them.
//!
//! One place for the policy of DESIGN.md: a missing tool is an error where the environment
//! requires tools (`RIP_REQUIRE_TOOLS=1`, as CI sets it), and elsewhere a test that needs it
//! prints one line, `skipped: <tool> missing (apt-get install <pkg>)`, and passes.

use std::path::PathBuf;

/// A tool and the Debian package that provides it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tool {
    /// Executable name.
    pub name: &'static str,
    /// Debian package.
    pub package: &'static str,
}

/// The host C compiler.
pub const GCC: Tool = Tool { name: "gcc", package: "gcc" };
/// The Arm cross compiler (with newlib for a bare-metal libc).
pub const ARM_GCC: Tool = Tool { name: "arm-none-eabi-gcc", package: "gcc-arm-none-eabi libnewlib-arm-none-eabi" };
/// The AVR cross compiler (with avr-libc).
pub const AVR_GCC: Tool = Tool { name: "avr-gcc", package: "gcc-avr avr-libc" };
/// Arm `size`.
pub const ARM_SIZE: Tool = Tool { name: "arm-none-eabi-size", package: "binutils-arm-none-eabi" };
/// AVR `size`.
pub const AVR_SIZE: Tool = Tool { name: "avr-size", package: "binutils-avr" };
/// QEMU for Arm boards (the Cortex-M4F's `mps2-an386`).
pub const QEMU_ARM: Tool = Tool { name: "qemu-system-arm", package: "qemu-system-arm" };
/// simavr's library headers, for the PIL host program. A name with a `/` is a header under
/// `/usr/include`, not an executable.
pub const LIBSIMAVR: Tool = Tool { name: "simavr/sim_avr.h", package: "libsimavr-dev" };

impl Tool {
    /// The executable on `PATH`, if any.
    pub fn find(&self) -> Option<PathBuf> {
        if self.name.contains('/') {
            return ["/usr/include", "/usr/local/include"]
                .iter()
                .map(|d| std::path::Path::new(d).join(self.name))
                .find(|p| p.is_file());
        }
        let path = std::env::var_os("PATH")?;
        std::env::split_paths(&path).map(|d| d.join(self.name)).find(|p| p.is_file())
    }

    /// The line a test prints when it skips for want of this tool.
    pub fn skip_line(&self) -> String {
        format!("skipped: {} missing (apt-get install {})", self.name, self.package)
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
