//! Live parameters and the power-up calibration (examples/paper-rip-tuned-calibrated.toml): the
//! calibrated setpoint balances the rod in SIL with the pot 60 counts off either way, where the
//! fixed default does not; the step program (`eval`) runs the calibration as the reference
//! interpreter does; the generated C setter uses only values within the bounds. Needs a host C
//! compiler (and rustc for the verify run): skipped with one line without one, failing under
//! RIP_REQUIRE_TOOLS=1.

mod common;

use rip_codegen::eval::Machine;
use rip_codegen::program::Value;
use rip_codegen::sil::verify;
use rip_codegen::sil::{Kind, Unit};
use rip_codegen::tools;
use rip_model::interp::Interpreter;
use rip_model::verdict::Status;
use std::process::Command;

const EXAMPLE: &str = "paper-rip-tuned-calibrated";

/// Behaviour of the generated C core of `model` on each of its scenarios.
fn sil_c(model: &rip_model::ir::Model) -> Vec<(String, Status)> {
    let mut ctl = Unit::generate(model, b"", Kind::C).expect("generates").load(model).expect("builds and loads");
    model
        .scenarios
        .iter()
        .map(|sc| {
            let run = rip_model::sim::report::run(model, sc, &mut ctl, false).expect("runs");
            (sc.name.clone(), run.behaviour().status)
        })
        .collect()
}

#[test]
fn the_calibrated_setpoint_balances_with_a_60_count_offset_where_the_fixed_one_falls() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let (model, _) = common::load(EXAMPLE);
    let offsets: Vec<i64> = model
        .scenarios
        .iter()
        .flat_map(|s| &s.faults)
        .filter_map(|f| match f.kind {
            rip_model::ir::FaultKind::AdcJump { counts, .. } if f.at == 0.0 && f.duration.is_none() => Some(counts),
            _ => None,
        })
        .collect();
    assert_eq!(offsets, [60, -60], "the scenarios inject a lasting ±60 count pot offset from the start");
    let calibrated = sil_c(&model);
    let fixed = sil_c(&model.without_calibration());
    for ((name, cal), (_, fix)) in calibrated.iter().zip(&fixed) {
        assert_eq!(*cal, Status::Pass, "{name}: the calibrated setpoint must balance the rod in SIL-C");
        assert_eq!(*fix, Status::Fail, "{name}: the fixed 2048 must not (else the scenario shows nothing)");
    }
    assert_eq!(calibrated.len(), 2);
}

#[test]
fn verify_reports_both_verdicts_and_mil_equals_sil() {
    if tools::require_or_skip(tools::GCC).is_none() || tools::require_or_skip(rip_codegen::sil::build::RUSTC).is_none()
    {
        return;
    }
    let (model, text) = common::load(EXAMPLE);
    let units: Vec<Unit> = [Kind::C, Kind::Rust, Kind::Firmware]
        .into_iter()
        .map(|k| Unit::generate(&model, text.as_bytes(), k).expect("generates"))
        .collect();
    let report = verify::verify(&model, &units, 500).expect("the SIL code builds and runs");
    assert_eq!(report.verdicts.equivalence.status, Status::Pass, "MIL = SIL-C = SIL-Rust = SIL-firmware");
    assert_eq!(report.verdicts.behaviour.status, Status::Pass);
    let rows: Vec<_> =
        report.calibration.iter().map(|c| (c.scenario.as_str(), c.calibrated.status, c.fixed.status)).collect();
    assert_eq!(rows, [("offset_plus_60", Status::Pass, Status::Fail), ("offset_minus_60", Status::Pass, Status::Fail)]);
    let html = rip_codegen::report::render(&model, "paper-rip-tuned-calibrated.toml", &report, &[], &[]);
    assert!(html.contains(r#"data-scenario="offset_plus_60"><td>offset_plus_60</td><td>SIL-C</td><td class="pass" data-verdict="calibrated">pass</td><td class="fail" data-verdict="fixed">FAIL"#));
    assert!(html.contains(r#"<tr class="param" data-param="setpoint"><td><code>setpoint</code></td>"#));
    // The same model without a calibration has no such section.
    let plain = rip_codegen::report::render(
        &model.without_calibration(),
        "x.toml",
        &verify::Report::unchecked(&model, "-"),
        &[],
        &[],
    );
    assert!(!plain.contains("What the calibration buys"));
}

#[test]
fn the_step_program_calibrates_as_the_interpreter_does() {
    let (model, _) = common::load(EXAMPLE);
    let prog = rip_codegen::lower::lower(&model, &rip_codegen::backend::rust::RustCrate).expect("lowers");
    let mut machine = Machine::new(&prog);
    let mut interp = Interpreter::new(&model);
    let duty = prog.bridges[0].duty;
    // 16 calibration readings around 2108, then a reading 10 counts below the mean.
    let readings: Vec<i64> = (0..16).map(|k| 2100 + (k * 7) % 17).chain([2098, 2098, 2120]).collect();
    let mean = readings[..16].iter().sum::<i64>() as f64 / 16.0;
    for (k, &r) in readings.iter().enumerate() {
        let out = machine.step(&[r]).to_vec();
        let b = interp.step(&[r])[0];
        if k < 16 {
            assert_eq!(out[duty], Value::U16(0), "step {k}: off while calibrating");
            assert!(!b.a && !b.b && b.duty == 0.0);
        } else {
            assert_ne!(out[duty], Value::U16(0), "step {k}: armed after calibration");
            assert!(b.duty > 0.0);
        }
    }
    assert_eq!(interp.param("setpoint"), Some(mean));
    assert_eq!(machine.params(), [mean as f32]);
    // The setter: out of bounds is not used, in bounds is.
    assert_eq!(machine.set_params(&[2199.0]), 1);
    assert_eq!(machine.params(), [mean as f32]);
    assert_eq!(machine.set_params(&[1898.0]), 0);
    assert_eq!(machine.params(), [1898.0]);
}

/// A C harness over the generated core: defaults, a rejected write, an accepted one, read-back.
const SETTER_TEST: &str = r#"
#include <stdio.h>
#include "paper_rip_tuned_calibrated.h"
int main(void)
{
    paper_rip_tuned_calibrated_state s;
    volatile paper_rip_tuned_calibrated_parameters p;
    paper_rip_tuned_calibrated_init(&s);
    paper_rip_tuned_calibrated_params_init(&p);
    printf("default %g\n", (double)p.setpoint);
    p.setpoint = 2500.0f;
    printf("rejected %u\n", (unsigned)paper_rip_tuned_calibrated_set_params(&s, &p));
    paper_rip_tuned_calibrated_get_params(&s, &p);
    printf("after %g\n", (double)p.setpoint);
    p.setpoint = 2100.0f;
    printf("rejected %u\n", (unsigned)paper_rip_tuned_calibrated_set_params(&s, &p));
    paper_rip_tuned_calibrated_get_params(&s, &p);
    printf("after %g\n", (double)p.setpoint);
    return 0;
}
"#;

#[test]
fn the_c_setter_uses_only_values_within_the_bounds() {
    let Some(cc) = tools::require_or_skip(tools::GCC) else { return };
    let g = common::generate(EXAMPLE, "c").expect("generates");
    let dir = common::write_temp(&g, "setter");
    std::fs::write(dir.join("setter_test.c"), SETTER_TEST).expect("writes");
    let exe = dir.join("setter_test");
    common::run(
        Command::new(&cc)
            .args(common::STRICT)
            .arg("-I")
            .arg(&dir)
            .arg(dir.join("paper_rip_tuned_calibrated.c"))
            .arg(dir.join("setter_test.c"))
            .arg("-o")
            .arg(&exe),
    );
    let out = common::run(&mut Command::new(&exe));
    assert_eq!(out, "default 2048\nrejected 1\nafter 2048\nrejected 0\nafter 2100\n");
}
