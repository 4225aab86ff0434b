//! The generated C reads as written by hand: lines within 100 columns (the core, and every C file
//! of every chip's firmware and PIL build), integer literals
//! without `INT32_C` where their context fixes the type, integer comparisons the natural way
//! round, |x| through a named helper.

use crate::common;

/// Every example, for its own target and the portable core.
fn cores() -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(common::root().join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let (model, _) = common::load(&stem);
        let own = model.target.map_or_else(|| "c".to_string(), |t| t.name);
        for target in [own.as_str(), "c"] {
            if target == "rust" {
                continue;
            }
            let Ok(g) = common::generate(&stem, target) else { continue };
            for f in g
                .files
                .iter()
                .filter(|f| f.path == format!("{}.c", g.program.name) || f.path == format!("{}.h", g.program.name))
            {
                out.push((
                    format!("{stem} ({target}) {}", f.path),
                    String::from_utf8(f.contents.clone()).unwrap(),
                    target.to_string(),
                ));
            }
        }
    }
    assert!(out.len() >= 20, "the examples give {} core files", out.len());
    out
}

#[test]
fn every_line_of_every_generated_c_core_fits_in_100_columns() {
    for (what, text, _) in cores() {
        for (i, line) in text.lines().enumerate() {
            assert!(line.chars().count() <= 100, "{what}:{}: {} columns:\n{line}", i + 1, line.chars().count());
        }
    }
}

/// Every `.c` and `.h` of every example's firmware on every chip, and of its PIL build on every
/// emulated chip: `main.c`, the register headers, the link, the PIL main, the simavr host.
#[test]
fn every_line_of_every_generated_c_file_fits_in_100_columns() {
    let mut files = 0;
    let mut check = |what: String, text: &str| {
        files += 1;
        for (i, line) in text.lines().enumerate() {
            assert!(line.chars().count() <= 100, "{what}:{}: {} columns:\n{line}", i + 1, line.chars().count());
        }
    };
    for stem in common::examples() {
        for chip in ["f2812", "cortex-m4", "stm32f4", "atmega328p"] {
            let Ok(g) = common::generate(&stem, chip) else { continue };
            for f in g.files.iter().filter(|f| f.path.ends_with(".c") || f.path.ends_with(".h")) {
                check(format!("{stem} ({chip}) {}", f.path), &String::from_utf8_lossy(&f.contents));
            }
        }
        let (model, text) = common::load(&stem);
        for chip in rip_codegen::pil::Chip::ALL {
            let (_, pil) = rip_codegen::pil::files(&model, text.as_bytes(), chip).expect("the PIL files generate");
            for (name, body) in pil.iter().filter(|(n, _)| n.ends_with(".c") || n.ends_with(".h")) {
                check(format!("{stem} (PIL {chip}) {name}"), body);
            }
        }
    }
    assert!(files >= 200, "the examples give {files} C files");
}

fn core(example: &str, target: &str) -> String {
    let g = common::generate(example, target).expect("generates");
    let name = format!("{}.c", g.program.name);
    String::from_utf8(g.files.into_iter().find(|f| f.path == name).expect("the core").contents).unwrap()
}

#[test]
fn integer_literals_are_plain_where_the_type_is_fixed_and_32_bit_beside_a_16_bit_operand() {
    let c = core("paper-rip-avr-tuned-fixed", "atmega328p");
    for plain in [
        "int32_t pid = 0;",
        "state->gate_tripped = gate_m > 28;",
        "const int32_t motor_m = rip_abs_i32(pid);",
        "pid = pid_unsat < -4194304 ? -4194304 : (pid_unsat > 4194304 ? 4194304 : pid_unsat);",
        "rip_q_shr(31457280 + 5 * motor_m, 15u)",
        "static inline int32_t rip_abs_i32(int32_t x)",
        // No raw fixed-point number is left unexplained: kp = 0.04 in Q22.
        "const int32_t pid_p = 167772 * error; /* Q9.22 in [-20.44, 20.48]; 167772 = 0.04 in Q9.22 */",
    ] {
        assert!(c.contains(plain), "no `{plain}` in\n{c}");
    }
    // `error` and `pot` are int16_t: on the ATmega328P (16-bit int) the literal is what makes the
    // arithmetic 32-bit, so it keeps its INT32_C.
    for typed in ["INT32_C(16777) * error", "(int16_t)(INT32_C(512) - pot)"] {
        assert!(c.contains(typed), "no `{typed}` in\n{c}");
    }
    assert!(!c.contains("INT32_C(0)") && !c.contains("!(gate_m"), "{c}");
    assert!(!c.contains("rip_abs_f32"), "a fixed-point core takes no float |x|");
}

#[test]
fn float_comparisons_keep_the_form_that_is_true_for_nan() {
    // The encoder cascade gates on a tilt in radians: `!(m <= limit)` trips the gate on NaN, which
    // `m > limit` would not.
    let c = core("encoder-cascade", "f2812");
    assert!(c.contains("state->gate_tripped = !(gate_m <= 0.2617994f);"), "{c}");
    // The paper's gate is on counts: an integer comparison, the natural way round.
    let c = core("paper-rip", "f2812");
    assert!(c.contains("state->gate_tripped = gate_m > 114;"), "{c}");
    assert!(c.contains("const float motor_m = rip_abs_f32(pid);"), "{c}");
    assert!(c.contains("pid_unsat < -1.0f ? -1.0f"), "a negative literal is not bracketed after `<`:\n{c}");
}
