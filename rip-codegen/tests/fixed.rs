//! Fixed point: the formats are proven, the arithmetic is the same in MIL-fixed (`eval`), the C
//! core, the Rust core and the F2812 host firmware, and mutants of the proof are caught.

mod common;

use rip_codegen::program::{Numeric, Scalar};
use rip_codegen::sil::{Kind, Unit, verify};
use rip_codegen::tools;

const EXAMPLE: &str = "paper-rip-tuned-fixed";

#[test]
fn the_fixed_example_has_no_float_in_its_core_or_isr() {
    for target in ["c", "f2812", "rust"] {
        let g = common::generate(EXAMPLE, target).expect("the example generates");
        assert_eq!(g.program.numeric, Numeric::Fixed);
        assert!(g.program.state.iter().chain(&g.program.outputs).all(|f| f.ty != Scalar::F32));
        assert!(g.program.locals.iter().all(|l| l.ty != Scalar::F32));
        for f in g.files.iter().filter(|f| f.path.ends_with(".c") || f.path.ends_with(".rs")) {
            let text = String::from_utf8_lossy(&f.contents);
            for word in ["float", "double", "f32", "f64"] {
                // Comments aside, and the Rust crate's `PERIOD_S: f32` for its users, outside the step.
                let code: String = text
                    .lines()
                    .filter(|l| !l.trim_start().starts_with(['*', '/']) && !l.contains("PERIOD_S"))
                    .collect();
                assert!(!code.contains(word), "{target}: `{word}` in {}", f.path);
            }
        }
    }
}

#[test]
fn a_gain_raised_until_a_range_no_longer_fits_is_refused_at_its_block() {
    let (model, text) = common::load(EXAMPLE);
    let raised = text.replace("kp = 1,", "kp = 1e9,");
    assert_ne!(raised, text);
    let dir = tempfile::tempdir().expect("a scratch folder");
    let path = dir.path().join("raised.toml");
    std::fs::write(&path, &raised).expect("written");
    let checked = rip_model::check_file(&path).expect("reads");
    let m = checked.model.expect("still a valid model");
    let e = rip_codegen::generate(&m, raised.as_bytes(), rip_model::target::find("c").expect("c"))
        .expect_err("the range no longer fits");
    let pid = model.blocks.iter().find(|b| b.id == "pid").expect("a pid");
    assert_eq!(e.line, Some(pid.line), "{e}");
    assert!(e.to_string().contains("does not fit a 32-bit fixed-point word"), "{e}");
}

#[test]
fn mil_fixed_and_every_sil_agree_bit_for_bit_and_a_narrowed_format_is_caught() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let (model, text) = common::load(EXAMPLE);
    let units: Vec<Unit> = [Kind::C, Kind::Rust, Kind::Firmware]
        .into_iter()
        .map(|k| Unit::generate(&model, text.as_bytes(), k).expect("generates"))
        .collect();
    let r = verify::verify(&model, &units, 2000).expect("runs");
    let fixed: Vec<_> = r.pairs.iter().filter(|p| p.a == "MIL-fixed").collect();
    assert_eq!(fixed.len(), 3);
    for p in fixed {
        assert!(p.pass && p.max_abs == 0.0 && p.steps > 1000, "{p:?}");
        assert_eq!(p.status, rip_model::Status::Pass);
    }
    // SIL-C and SIL-Rust are compared field by field in fixed point too (the pair once went
    // unrecorded: every step's bits landed on another pair).
    let bits = r.pairs.iter().find(|p| p.output == "state+outputs").expect("the bit pair");
    assert!(bits.steps > 1000 && bits.status == rip_model::Status::Pass, "{bits:?}");
    // Against f64, the tolerance the formats give today covers the whole duty range: that
    // comparison cannot fail, so it is not checked (and says why), never a pass.
    for p in r.pairs.iter().filter(|p| p.a == "MIL" && p.output == "duty") {
        assert!(p.tolerance >= p.range && p.status == rip_model::Status::NotChecked, "{p:?}");
        assert!(
            r.verdicts.equivalence.not_checked.iter().any(|n| n.contains("cannot fail")),
            "{}",
            r.verdicts.terminal(false)
        );
    }
    assert!(r.verdicts.behaviour.is_pass(), "{}", r.verdicts.terminal(false));

    // The integrator's increment one fractional bit narrower than its proven format (Q9.22 from
    // 16777 · e in Q24): one shift more, so every later reader takes it at half its value.
    let mut c = units[0].clone();
    let name = "paper_rip_tuned_fixed.c";
    let line = "rip_q_shr(INT32_C(16777) * error, 2u)";
    assert!(c.patch(name, line, "rip_q_shr(INT32_C(16777) * error, 3u)"), "the line is there");
    let r = verify::verify(&model, &[c], 500).expect("runs");
    let p = r.pairs.iter().find(|p| p.a == "MIL-fixed").expect("the pair");
    assert!(!p.pass, "{p:?}");
    assert!(r.verdicts.equivalence.is_fail());
}
