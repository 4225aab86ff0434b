//! The generated C compiles warning-free under DESIGN.md's strict flags with every compiler we
//! can reach: the core with gcc, arm-none-eabi-gcc and avr-gcc; the F2812 firmware on the host.
//! A missing compiler fails under RIP_REQUIRE_TOOLS=1 and is otherwise skipped with one line.

mod common;

use rip_codegen::tools::{self, Tool};
use std::process::Command;

fn core_file(g: &rip_codegen::Generated) -> String {
    format!("{}.c", g.program.name)
}

fn compile_core(tool: Tool, extra: &[&str]) {
    let Some(cc) = tools::require_or_skip(tool) else { return };
    for example in common::EXAMPLES {
        for target in common::C_TARGETS {
            let Ok(g) = common::generate(example, target) else { continue };
            let dir = common::write_temp(&g, &format!("{}-{example}-{target}", tool.name));
            let obj = dir.join("core.o");
            common::run(
                Command::new(&cc)
                    .current_dir(&dir)
                    .args(common::STRICT)
                    .args(extra)
                    .arg("-c")
                    .arg(core_file(&g))
                    .arg("-o")
                    .arg(&obj),
            );
            assert!(obj.is_file());
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

#[test]
fn the_core_compiles_with_gcc() {
    compile_core(tools::GCC, &["-O2"]);
}

#[test]
fn the_core_compiles_with_arm_none_eabi_gcc() {
    compile_core(tools::ARM_GCC, &["-O2", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]);
}

#[test]
fn the_core_compiles_with_avr_gcc() {
    compile_core(tools::AVR_GCC, &["-Os", "-mmcu=atmega328p"]);
}

#[test]
fn the_f2812_firmware_compiles_and_runs_in_host_mode() {
    let Some(cc) = tools::require_or_skip(tools::GCC) else { return };
    // The fixed-point example too: its ISR path compiles under -Wconversion (which includes
    // -Wfloat-conversion) and -Wdouble-promotion with -Werror, and drives like the float one.
    for example in ["paper-rip", "encoder-cascade", "paper-rip-tuned-fixed"] {
        let g = common::generate(example, "f2812").expect("the example generates for f2812");
        let dir = common::write_temp(&g, &format!("host-{example}"));
        // Upright, then tilted beyond the gate, then back: the drive follows the paper's Table I.
        let exe = common::firmware::build(&g.program.name, &dir, &cc, common::firmware::Ram::Zeroed);
        let out = common::firmware::run(&exe, "2048\n2100\n2000\n3000\n2048\n");
        let rows: Vec<Vec<u32>> =
            out.lines().map(|l| l.split(' ').map(|v| v.parse().expect("a number")).collect()).collect();
        assert_eq!(rows.len(), 5, "{out}");
        for r in &rows {
            let actra = r[0];
            // PWM1 and PWM2 are never both driven high.
            assert!(!(actra & 0x3 == 0x3 && actra & 0xC == 0xC), "both directions at once: {out}");
        }
        if example != "encoder-cascade" {
            // Upright: no drive at all. Leaning (pot 2100 < 2048 + gate): error < 0, reverse (PWM2 high).
            assert_eq!(rows[0][0], 0, "{out}");
            assert_eq!(rows[1][0] & 0xF, 0xC, "reverse on PWM2: {out}");
            assert_ne!(rows[1][0] & 0xC0, 0, "PWM4 enabled: {out}");
            assert_eq!(rows[2][0] & 0xF, 0x3, "forward on PWM1: {out}");
            // Outside the ±10° gate: everything forced low.
            assert_eq!(rows[3][0], 0, "{out}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
