//! The generated C compiles warning-free under DESIGN.md's strict flags with every compiler we
//! can reach: the core with gcc, arm-none-eabi-gcc and avr-gcc; the F2812 firmware on the host.
//! A missing compiler fails under RIP_REQUIRE_TOOLS=1 and is otherwise skipped with one line.

use crate::common;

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

/// The level of PWM4 (CMPR2's second output, ACTRA bits 7:6) at T1CNT = 0, where a debugger halt
/// stops GP Timer 1 (FREE = 0, SOFT = 1): forced low 00, active low 01 (high while T1CNT < CMPR),
/// active high 10 (high while T1CNT >= CMPR), forced high 11.
fn pwm4_high_at_zero(actra: u32, cmpr2: u32) -> bool {
    match (actra >> 6) & 3 {
        0 => false,
        1 => cmpr2 > 0,
        2 => cmpr2 == 0,
        _ => true,
    }
}

/// The paper model's F2812 firmware in host mode, main.c edited by `mutate`, run on `input`.
fn f2812_rows(
    model_edit: &dyn Fn(&str) -> String,
    mutate: &dyn Fn(&str) -> String,
    input: &str,
) -> Option<Vec<Vec<u32>>> {
    let (out, _) = f2812_host("paper-rip", model_edit, mutate, input)?;
    Some(out.lines().map(|l| l.split(' ').map(|v| v.parse().expect("a number")).collect()).collect())
}

#[test]
fn a_debugger_halt_at_any_duty_leaves_the_f2812_bridge_enable_low() {
    // The paper's gains saturate at one count of error: 2047 and 2049 are full duty both ways.
    let input: String = [2048, 2047, 2049, 2047, 2047, 2050, 2040, 2056, 2100, 2000, 2048]
        .iter()
        .chain(&(0..60).map(|k| 2048 + (k * 37) % 200 - 100).collect::<Vec<i32>>())
        .map(|p| format!("{p}\n"))
        .collect();
    let id = |t: &str| t.to_string();
    let Some(rows) = f2812_rows(&id, &id, &input) else { return };
    let mut full = 0;
    for r in &rows {
        assert_ne!((r[0] >> 6) & 3, 3, "PWM4 forced high, which a halt would keep: {r:?}");
        assert!(!pwm4_high_at_zero(r[0], r[2]), "PWM4 high at T1CNT = 0: ACTRA {:#06x} CMPR2 {}", r[0], r[2]);
        full += usize::from((r[0] >> 6) & 3 == 2 && r[2] == 1);
    }
    assert!(full >= 2, "full duty was reached (CMPR2 = 1) in {full} steps");
    // The mutant: full duty as CMPR2 = 0, high all period and at T1CNT = 0, is caught.
    let Some(bad) = f2812_rows(&id, &|m: &str| m.replace("        : 1u;", "        : 0u;"), &input) else { return };
    assert!(bad.iter().any(|r| pwm4_high_at_zero(r[0], r[2])), "the mutant goes unnoticed");
}

#[test]
fn a_pdpinta_trip_turns_the_f2812_bridge_pins_into_low_gpio_and_latches() {
    let wired = |t: &str| t.replace("driver = \"mc33887\", ", "driver = \"mc33887\", trip = \"PDPINTA\", ");
    let id = |t: &str| t.to_string();
    // Driving hard, then the fault, then readings that would drive again.
    let Some(rows) = f2812_rows(&wired, &id, "2047\n2100\ntrip\n2047\n2100\n2000\n") else { return };
    let (pins, dir, clear) = (rows[2][5], rows[2][6], rows[2][7]);
    // PWM1, PWM2, PWM4 are GPIOA0, A1, A3: mask 0x000B.
    assert_eq!(clear & 0x000B, 0x000B, "the data latches of PWM1/2/4 cleared: {rows:?}");
    assert_eq!(dir & 0x000B, 0x000B, "PWM1/2/4 made outputs: {rows:?}");
    assert_eq!(pins & 0x000B, 0, "PWM1/2/4 no longer EV-A outputs: {rows:?}");
    assert_ne!(rows[1][5] & 0x000B, 0, "before the trip they were: {rows:?}");
    for r in &rows[3..] {
        assert_eq!(r[5] & 0x000B, 0, "latched: the pins stay GPIO after the trip: {rows:?}");
        assert_eq!(
            r[..4],
            rows[2][..4],
            "latched: the control step writes no compare or action after the trip: {rows:?}"
        );
    }
    // Without `trip`, PDPINTA is the unexpected-interrupt trap, which also turns the bridge off
    // (its endless loop taken out, so that the harness returns).
    let no_spin = |m: &str| {
        let spin = "    ESTOP0;\n    for (;;) {\n    }\n";
        assert!(m.contains(spin), "the trap spins");
        m.replace(spin, "    ESTOP0;\n")
    };
    let Some(unwired) = f2812_rows(&id, &no_spin, "2047\ntrip\n") else { return };
    assert_eq!(unwired[1][5] & 0x000B, 0, "an unexpected interrupt turns the bridge off: {unwired:?}");
    // The mutant: a trip handler that forgets the bridge.
    let forgetful = |m: &str| m.replace("    rip_bridge_off();\n    rip_tripped = 1u;", "    rip_tripped = 1u;");
    let Some(bad) = f2812_rows(&wired, &forgetful, "2047\ntrip\n") else { return };
    assert_ne!(bad[1][5] & 0x000B, 0, "the mutant goes unnoticed");
}

/// The telemetry text of `example`'s F2812 firmware in host mode, the model edited by
/// `model_edit`, main.c by `mutate` and then with every SCITXBUF write routed to the harness
/// (`rip_host_sci_tx`, tests/c/firmware_host.c), run on `input`: what each line of input sent,
/// with CR LF as `\r\n` ("" for none).
fn f2812_sci(
    example: &str,
    model_edit: &dyn Fn(&str) -> String,
    mutate: &dyn Fn(&str) -> String,
    input: &str,
) -> Option<Vec<String>> {
    let capture = |main: &str| {
        let mut c = mutate(main);
        let include = "#include \"rip_firmware.h\"\n";
        assert!(c.contains(include));
        c = c.replacen(include, &format!("{include}void rip_host_sci_tx(uint16_t c); /* the test harness's */\n"), 1);
        let write = "SciaRegs.SCITXBUF = ";
        while let Some(at) = c.find(write) {
            let end = at + c[at..].find(';').expect("the write ends");
            let value = c[at + write.len()..end].to_string();
            c.replace_range(at..end, &format!("rip_host_sci_tx({value})"));
        }
        c
    };
    let (out, _) = f2812_host(example, model_edit, &capture, input)?;
    let mut sent = Vec::new();
    for line in out.lines() {
        match line.strip_prefix("SCI ") {
            Some(t) => *sent.last_mut().expect("a row before") = t.to_string(),
            None => sent.push(String::new()),
        }
    }
    Some(sent)
}

/// The F2812 firmware of `example` (its text through `model_edit`, main.c through `mutate`)
/// built in host mode with the harness and run on `input`: (stdout, stderr); `None` without a C
/// compiler.
fn f2812_host(
    example: &str,
    model_edit: &dyn Fn(&str) -> String,
    mutate: &dyn Fn(&str) -> String,
    input: &str,
) -> Option<(String, String)> {
    let cc = tools::require_or_skip(tools::GCC)?;
    let path = common::root().join(format!("examples/{example}.toml"));
    let text = model_edit(&std::fs::read_to_string(&path).expect("the example"));
    let checked = rip_model::check_source(rip_model::SourceFile::new(format!("{example}.toml"), text.clone()));
    let model = checked.model.unwrap_or_else(|| panic!("{:?}", checked.diagnostics));
    let g = rip_codegen::generate(&model, text.as_bytes(), rip_model::target::find("f2812").expect("f2812"))
        .expect("generates");
    let dir = common::write_temp(&g, "host-f2812");
    let main = dir.join("main.c");
    std::fs::write(&main, mutate(&std::fs::read_to_string(&main).expect("main.c"))).expect("main.c written");
    let exe = common::firmware::build(&g.program.name, &dir, &cc, common::firmware::Ram::Zeroed);
    let out = common::firmware::run_both(&exe, input);
    let _ = std::fs::remove_dir_all(&dir);
    Some(out)
}

/// The telemetry, every step (`telemetry = "100 Hz"` at the 10 ms period), and the trip wired.
fn every_step_and_tripped(t: &str) -> String {
    let t = t.replace("driver = \"mc33887\", ", "driver = \"mc33887\", trip = \"PDPINTA\", ");
    let out = t.replace("telemetry = \"10 Hz\"", "telemetry = \"100 Hz\"");
    assert!(out.contains("PDPINTA") && out.contains("100 Hz"), "the edits apply");
    out
}

/// The F2812's decimal telemetry says the trip: before PDPINTA each line is the reading alone;
/// after it the reading, a space and 8 (the rip link's TRIPPED bit), on every line (latched).
/// The mutant, a status that leaves the trip out, is caught.
#[test]
fn the_f2812_telemetry_line_says_tripped_after_a_pdpinta_trip() {
    let id = |t: &str| t.to_string();
    let input = "2047\n2100\ntrip\n2047\n2100\n2000\n";
    let says_tripped =
        |sent: &[String]| sent == ["2047\\r\\n", "2100\\r\\n", "", "2047 8\\r\\n", "2100 8\\r\\n", "2000 8\\r\\n"];
    let Some(good) = f2812_sci("paper-rip", &every_step_and_tripped, &id, input) else { return };
    assert!(says_tripped(&good), "{good:?}");
    let silent = |m: &str| {
        assert!(m.contains("(rip_tripped != 0u ? 8u : 0u)"), "the status reads the latch");
        m.replace("(rip_tripped != 0u ? 8u : 0u)", "0u")
    };
    let Some(bad) = f2812_sci("paper-rip", &every_step_and_tripped, &silent, input) else { return };
    assert!(!says_tripped(&bad), "the mutant is caught: {bad:?}");
}

/// A failed power-up calibration on the F2812 (examples/paper-rip-tuned-calibrated.toml: 16
/// readings, the mean within [1898, 2198]): with the pot at 3000 counts every line from the
/// 16th step on carries 16 (the link's CALIBRATION_FAILED bit); at 2050 no line does. The
/// mutant, a status without the calibration, is caught. (That the bridge stays off is the
/// core's, tests/calibration.rs.) No status pin on the eZdsp: see docs/boards.md.
#[test]
fn the_f2812_telemetry_line_says_a_failed_calibration() {
    let every_step = |t: &str| {
        let out = t.replace("telemetry = \"10 Hz\"", "telemetry = \"100 Hz\"");
        assert_ne!(out, t);
        out
    };
    let id = |t: &str| t.to_string();
    let steps = |mv: u32| format!("{mv}\n").repeat(24);
    let failed = |sent: &[String], at: u32| {
        sent.len() == 24
            && sent.iter().enumerate().all(|(k, l)| {
                let flagged = k + 1 >= 16;
                *l == if flagged { format!("{at} 16\\r\\n") } else { format!("{at}\\r\\n") }
            })
    };
    let Some(bad) = f2812_sci("paper-rip-tuned-calibrated", &every_step, &id, &steps(3000)) else { return };
    assert!(failed(&bad, 3000), "{bad:?}");
    let Some(good) = f2812_sci("paper-rip-tuned-calibrated", &every_step, &id, &steps(2050)) else { return };
    assert!(good.iter().all(|l| *l == "2050\\r\\n"), "{good:?}");
    let silent = |m: &str| {
        let from = "_calibration_failed ? 16u : 0u)";
        assert!(m.contains(from));
        m.replace(from, "_calibration_failed ? 0u : 0u)")
    };
    let Some(mutant) = f2812_sci("paper-rip-tuned-calibrated", &every_step, &silent, &steps(3000)) else { return };
    assert!(!failed(&mutant, 3000), "the mutant is caught: {mutant:?}");
}

/// The status pin XF after each step of `example` in host mode (`None`: no C compiler), with
/// `mutate` applied to main.c.
fn f2812_xf(example: &str, mutate: &dyn Fn(&str) -> String, input: &str) -> Option<Vec<String>> {
    let (_, err) = f2812_host(example, &|t: &str| t.to_string(), mutate, input)?;
    Some(err.lines().filter(|l| l.starts_with("XF ")).map(str::to_string).collect())
}

/// A failed power-up calibration drives the F2812's status pin XF (GPIOF14) high from the step
/// that decides it, latched; a calibration that passes leaves it low. The mutant that never
/// sets it is caught.
#[test]
fn the_f2812_status_pin_shows_a_failed_calibration() {
    let id = |t: &str| t.to_string();
    let steps = |mv: u32| format!("{mv}\n").repeat(24);
    let Some(bad) = f2812_xf("paper-rip-tuned-calibrated", &id, &steps(3000)) else { return };
    let lit = |xf: &[String]| {
        xf.len() == 24 && xf.iter().enumerate().all(|(k, l)| *l == if k + 1 >= 16 { "XF 1" } else { "XF 0" })
    };
    assert!(lit(&bad), "{bad:?}");
    let Some(good) = f2812_xf("paper-rip-tuned-calibrated", &id, &steps(2050)) else { return };
    assert!(good.len() == 24 && good.iter().all(|l| l == "XF 0"), "{good:?}");
    let dark = |m: &str| {
        let set = "GpioDataRegs.GPFSET.bit.GPIOF14 = 1u;";
        assert!(m.contains(set));
        m.replace(set, "(void)0;")
    };
    let Some(mutant) = f2812_xf("paper-rip-tuned-calibrated", &dark, &steps(3000)) else { return };
    assert!(!lit(&mutant), "the mutant is caught: {mutant:?}");
    // Without a calibration, no status pin: XF stays as reset left it.
    let Some(none) = f2812_xf("paper-rip-tuned", &id, &steps(2050)) else { return };
    assert!(none.is_empty(), "{none:?}");
}

#[test]
fn every_f2812_fact_the_safety_rests_on_is_sourced_and_used_as_stated() {
    use rip_codegen::target::f2812::{flag_mask, sources};
    let text = std::fs::read_to_string(common::root().join("examples/paper-rip.toml")).expect("the example");
    let text = text.replace("driver = \"mc33887\", ", "driver = \"mc33887\", trip = \"PDPINTA\", ");
    let checked = rip_model::check_source(rip_model::SourceFile::new("paper-rip.toml", text.clone()));
    let model = checked.model.expect("valid");
    let g = rip_codegen::generate(&model, text.as_bytes(), rip_model::target::find("f2812").expect("f2812"))
        .expect("generates");
    let file =
        |p: &str| String::from_utf8(g.files.iter().find(|f| f.path == p).expect(p).contents.clone()).expect("text");
    let (main, readme) = (file("main.c"), file("README.md"));
    for f in sources::FACTS {
        assert!(
            !f.source.is_empty()
                && (f.source.contains("SPRU") || f.source.contains("SPRS") || f.source.contains("TI ")),
            "{}: no TI source",
            f.id
        );
        assert!(main.contains(f.used_by), "{}: main.c no longer contains `{}`", f.id, f.used_by);
        assert!(readme.contains(&format!("**{}**", f.id)), "{}: not in the project README", f.id);
    }
    // The values the facts state are the ones written, from the register table.
    assert_eq!(flag_mask("EVAINTA"), 0x078F, "EVAIFRA: bits 3:0 and 10:7 (TI DSP281x_Ev.h)");
    assert_eq!(flag_mask("EVAINTB"), 0x000F);
    assert_eq!(flag_mask("EVAINTC"), 0x0007);
    assert!(main.contains("EvaRegs.EVAIFRA.all = 0x078Fu;") && !main.contains("0x079F"), "reserved bit 4 written");
    assert!(main.contains("EvaRegs.EVAIFRB.all = 0x000Fu;") && main.contains("EvaRegs.EVAIFRC.all = 0x0007u;"));
    // T1CON: FREE (bit 15) = 0, SOFT (bit 14) = 1, in the value written.
    let t1con = main.split("EvaRegs.T1CON.all = 0x").nth(1).expect("T1CON written");
    let t1con = u32::from_str_radix(&t1con[..4], 16).expect("hex");
    assert_eq!(t1con >> 14, 0b01, "FREE = 0, SOFT = 1: {t1con:#06x}");
    // PDPINTA enabled exactly when the model wires a trip.
    assert!(main.contains("EvaRegs.EVAIMRA.all = 0x0001u;"));
    let plain = common::generate("paper-rip", "f2812").expect("generates");
    let plain_main =
        String::from_utf8(plain.files.iter().find(|f| f.path == "main.c").unwrap().contents.clone()).unwrap();
    assert!(plain_main.contains("EvaRegs.EVAIMRA.all = 0x0000u;") && !plain_main.contains("rip_pdpinta_isr"));
}

/// The ATmega328P facts table (`rip-codegen/src/target/atmega328p/regs.rs`) against avr-libc's
/// `iom328p.h` and `wdt.h`: every address, bit and WDTO value as avr-libc defines it.
#[test]
fn the_atmega328p_facts_match_avr_libc() {
    use rip_codegen::target::atmega328p::regs;
    let dir = std::path::Path::new("/usr/lib/avr/include/avr");
    let (Ok(io), Ok(wdt)) =
        (std::fs::read_to_string(dir.join("iom328p.h")), std::fs::read_to_string(dir.join("wdt.h")))
    else {
        if std::env::var_os("RIP_REQUIRE_TOOLS").is_some() {
            panic!("avr-libc's headers are missing (apt install avr-libc)");
        }
        eprintln!("skipped: avr-libc's headers are missing (apt install avr-libc)");
        return;
    };
    let define = |text: &str, name: &str| -> String {
        text.lines()
            .find_map(|l| {
                let mut w = l.split_whitespace();
                (w.next() == Some("#define") && w.next() == Some(name)).then(|| w.collect::<Vec<_>>().join(" "))
            })
            .unwrap_or_else(|| panic!("avr-libc defines {name}"))
    };
    let number = |s: &str| -> u16 {
        let s = s.trim();
        s.strip_prefix("0x").map_or_else(|| s.parse().unwrap(), |h| u16::from_str_radix(h, 16).unwrap())
    };
    for r in regs::REGISTERS {
        let d = define(&io, r.name);
        let addr = if let Some(a) = d.strip_prefix("_SFR_IO8(").or(d.strip_prefix("_SFR_IO16(")) {
            number(a.trim_end_matches(')')) + 0x20
        } else if let Some(a) = d.strip_prefix("_SFR_MEM8(").or(d.strip_prefix("_SFR_MEM16(")) {
            number(a.trim_end_matches(')'))
        } else {
            panic!("{}: {d}", r.name)
        };
        assert_eq!(r.address, addr, "{} ({})", r.name, r.section);
    }
    for b in regs::BITS {
        assert_eq!(u16::from(b.bit), number(&define(&io, b.name)), "{} in {}", b.name, b.register);
    }
    for (name, v) in regs::WDTO {
        assert_eq!(u16::from(*v), number(&define(&wdt, name)), "{name}");
    }
}
