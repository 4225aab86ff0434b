//! The tests of code generation, SIL, PIL and the firmware, one binary for all of them (one
//! link instead of twenty): each module is one area, named after its file (`cargo test -p
//! rip-codegen --test codegen stm32f4::` runs one). `snapshots.rs` is the module of the generated files' snapshots.

#[path = "common/mod.rs"]
mod common;

#[path = "c_style.rs"]
mod c_style;
#[path = "calibration.rs"]
mod calibration;
#[path = "cli_gen.rs"]
mod cli_gen;
#[path = "compile.rs"]
mod compile;
#[path = "determinism.rs"]
mod determinism;
#[path = "f2812_project.rs"]
mod f2812_project;
#[path = "f2812_regs.rs"]
mod f2812_regs;
#[path = "f2812_startup.rs"]
mod f2812_startup;
#[path = "fixed.rs"]
mod fixed;
#[path = "injection.rs"]
mod injection;
#[path = "monitor.rs"]
mod monitor;
#[path = "names.rs"]
mod names;
#[path = "pil.rs"]
mod pil;
#[path = "pil_rust.rs"]
mod pil_rust;
#[path = "pin_trace.rs"]
mod pin_trace;
#[path = "random_models.rs"]
mod random_models;
#[path = "rust.rs"]
mod rust;
#[path = "semantics.rs"]
mod semantics;
#[path = "sil.rs"]
mod sil;
#[path = "snapshots.rs"]
mod snapshots;
#[path = "stm32f4.rs"]
mod stm32f4;
#[path = "uno_aliases.rs"]
mod uno_aliases;
#[path = "windup.rs"]
mod windup;
