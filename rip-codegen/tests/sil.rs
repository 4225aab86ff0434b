//! SIL: the generated code runs in the loop and is verified back to back; deliberately wrong code
//! (mutants patched into the generated files) must be caught, each safety property by a mutant of
//! its own. Needs a host C compiler (and rustc): skipped with one line without one, failing under
//! RIP_REQUIRE_TOOLS=1.

mod common;

use rip_codegen::sil::verify::{self, Report};
use rip_codegen::sil::{Kind, Unit};
use rip_codegen::tools;

fn unit(example: &str, kind: Kind) -> (rip_model::ir::Model, Vec<u8>, Unit) {
    let (model, text) = common::load(example);
    let u = Unit::generate(&model, text.as_bytes(), kind).expect("the example generates");
    (model, text.into_bytes(), u)
}

fn run(model: &rip_model::ir::Model, bytes: &[u8], units: &[Unit]) -> Report {
    verify::verify(model, bytes, units, 500).expect("the SIL code builds and runs")
}

fn pair<'r>(r: &'r Report, b: &str, output: &str) -> &'r verify::Pair {
    r.pairs.iter().find(|p| p.b == b && p.output == output).unwrap_or_else(|| panic!("no pair {b}/{output}"))
}

fn property<'r>(r: &'r Report, code: &str, name: &str) -> &'r rip_codegen::sil::safety::Property {
    r.safety.iter().find(|p| p.code == code && p.name == name).unwrap_or_else(|| panic!("no {code}/{name}"))
}

/// The paper model's C core with `patches` applied (each must match).
fn mutant(kind: Kind, file: &str, patches: &[(&str, &str)]) -> Option<Report> {
    tools::require_or_skip(tools::GCC)?;
    let (model, bytes, mut u) = unit("paper-rip", kind);
    for (from, to) in patches {
        assert!(u.patch(file, from, to), "`{from}` not found in {file}");
    }
    Some(run(&model, &bytes, &[u]))
}

#[test]
fn every_example_verifies_with_c_rust_and_firmware() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    for example in common::EXAMPLES {
        let (model, bytes, _) = unit(example, Kind::C);
        let units: Vec<Unit> = [Kind::C, Kind::Rust, Kind::Firmware]
            .into_iter()
            .filter_map(|k| Unit::generate(&model, &bytes, k).ok())
            .collect();
        assert!(units.len() >= 2, "{example}: C and Rust always generate");
        let r = run(&model, &bytes, &units);
        for p in r.pairs.iter().filter(|p| !p.pass) {
            panic!("{example}: {p:?}");
        }
        for p in r.safety.iter().filter(|p| !p.pass) {
            panic!("{example}: {p:?}");
        }
        assert!(r.pass);
        let bits = pair(&r, "SIL-Rust", "state+outputs");
        assert_eq!((bits.a.as_str(), bits.max_abs, bits.tolerance), ("SIL-C", 0.0, 0.0), "{example}: C and Rust differ");
        assert!(bits.steps > 1000);
        // The paper model's duty is within half a count plus the derived float32 margin.
        let duty = pair(&r, "SIL-C", "duty");
        assert!(duty.tolerance < 0.6 && duty.max_abs <= duty.tolerance, "{example}: {duty:?}");
    }
}

#[test]
fn mutant_pid_sign_flipped_is_caught() {
    let Some(r) = mutant(Kind::C, "paper_rip.c", &[("const float pid_unsat = error +", "const float pid_unsat = -error +")])
    else {
        return;
    };
    assert!(!r.pass);
    assert!(!pair(&r, "SIL-C", "pin_a").pass && !pair(&r, "SIL-C", "pin_b").pass, "{:?}", r.pairs);
    assert!(pair(&r, "SIL-C", "pin_a").first_violation_step.is_some());
}

#[test]
fn mutant_direction_pins_swapped_in_the_core_is_caught() {
    let Some(r) = mutant(
        Kind::C,
        "paper_rip.c",
        &[("out->motor_a = pid > 0.0f;", "out->motor_a = pid < 0.0f;"), ("out->motor_b = pid < 0.0f;", "out->motor_b = pid > 0.0f;")],
    ) else {
        return;
    };
    assert!(!r.pass && !pair(&r, "SIL-C", "pin_a").pass && !pair(&r, "SIL-C", "pin_b").pass);
    assert!(pair(&r, "SIL-C", "duty").pass, "only the pins are wrong");
}

#[test]
fn mutant_direction_pins_swapped_in_the_firmware_is_caught() {
    let Some(r) = mutant(Kind::Firmware, "main.c", &[("if (outputs.motor_a) {", "if (outputs.motor_TMP) {"), ("if (outputs.motor_b) {", "if (outputs.motor_a) {"), ("if (outputs.motor_TMP) {", "if (outputs.motor_b) {")])
    else {
        return;
    };
    assert!(!r.pass && !pair(&r, "SIL-firmware", "pin_a").pass);
}

#[test]
fn mutant_adc_shift_off_by_one_in_the_firmware_is_caught() {
    let Some(r) = mutant(Kind::Firmware, "main.c", &[("(AdcRegs.ADCRESULT0 >> 4)", "(AdcRegs.ADCRESULT0 >> 3)")]) else {
        return;
    };
    assert!(!r.pass);
    assert!(!pair(&r, "SIL-firmware", "duty").pass || !pair(&r, "SIL-firmware", "pin_a").pass, "{:?}", r.pairs);
}

#[test]
fn mutant_adc_plus_one_in_the_firmware_is_caught() {
    let Some(r) = mutant(Kind::Firmware, "main.c", &[("(AdcRegs.ADCRESULT0 >> 4)", "((AdcRegs.ADCRESULT0 >> 4) + 1u)")]) else {
        return;
    };
    assert!(!r.pass, "{:?}", r.pairs);
}

#[test]
fn safety_both_directions_driven_is_caught() {
    let Some(r) = mutant(Kind::C, "paper_rip.c", &[("out->motor_b = pid < 0.0f;", "out->motor_b = pid != 0.0f;")]) else {
        return;
    };
    let p = property(&r, "SIL-C", "directions_exclusive");
    assert!(!p.pass && p.violations > 0 && p.first.is_some(), "{p:?}");
}

#[test]
fn safety_drive_while_tripped_is_caught() {
    let Some(r) = mutant(Kind::C, "paper_rip.c", &[("if (gate && motor_m > 0.0f) {", "if (motor_m > 0.0f || !gate) {")]) else {
        return;
    };
    assert!(!property(&r, "SIL-C", "off_when_tripped").pass);
    assert!(property(&r, "SIL-C", "directions_exclusive").pass);
}

#[test]
fn safety_non_finite_state_is_caught() {
    let Some(r) =
        mutant(Kind::C, "paper_rip.c", &[("const float pid_inc = 0.1f * error;", "const float pid_inc = 0.1f * error / (error - error);")])
    else {
        return;
    };
    assert!(!property(&r, "SIL-C", "outputs_finite").pass);
}

#[test]
fn safety_duty_beyond_the_pwm_period_is_caught() {
    let Some(r) = mutant(
        Kind::C,
        "paper_rip.c",
        &[("(float)PAPER_RIP_MOTOR_PWM_PERIOD + 0.5f)", "(float)PAPER_RIP_MOTOR_PWM_PERIOD * 1.5f + 0.5f)")],
    ) else {
        return;
    };
    assert!(!property(&r, "SIL-C", "compare_in_period").pass);
}

#[test]
fn safety_integrator_windup_is_caught() {
    // Anti-windup removed: the integrator integrates through saturation.
    let Some(r) = mutant(Kind::C, "paper_rip.c", &[("if (pid_excess * pid_inc > 0.0f) {", "if (pid_excess * pid_inc > 0.0f && false) {")])
    else {
        return;
    };
    let b = property(&r, "SIL-C", "integrator_bounded");
    assert!(!b.pass, "{b:?}");
    assert!(!property(&r, "SIL-C", "integrator_recovers").pass);
    let good = mutant(Kind::C, "paper_rip.c", &[]).expect("gcc is there");
    assert!(good.pass, "{:?}", good.safety);
}
