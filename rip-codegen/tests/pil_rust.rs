//! PIL-Rust: the generated `no_std` crate cross-compiled for each emulated chip, called by the
//! same PIL main as the C core, and compared with PIL-C step by step: every example on every chip
//! bit for bit (short runs), a mutated crate caught, and a missing toolchain named. A missing
//! tool fails under RIP_REQUIRE_TOOLS=1 and is otherwise skipped with one line.

use crate::common;

use rip_codegen::pil::{self, Chip, Lang};
use rip_codegen::tools;
use std::path::PathBuf;
use std::process::Command;

/// Simulated time of each test run.
const SECONDS: f64 = 1.0;

fn tools_present(chip: Chip) -> bool {
    chip.tools_for(Lang::Rust).iter().all(|&t| tools::require_or_skip(t).is_some())
}

fn work_dir(tag: &str) -> PathBuf {
    common::work_dir(&format!("rip-pil-rust-test-{tag}-"))
}

fn short_scenario(model: &rip_model::ir::Model) -> rip_model::ir::Scenario {
    let mut scenario = model.scenarios.first().cloned().expect("every example has a scenario");
    scenario.duration = scenario.duration.min(SECONDS);
    scenario
}

#[test]
fn every_example_runs_bit_identical_to_pil_c_on_every_chip() {
    for chip in Chip::ALL {
        if !tools_present(chip) {
            continue;
        }
        for example in common::examples() {
            let (model, text) = common::load(&example);
            let dir = work_dir(&format!("{example}-{chip}"));
            let r = pil::run_rust(&model, text.as_bytes(), chip, &short_scenario(&model), &dir)
                .unwrap_or_else(|e| panic!("{example} on {chip}: {e}"));
            assert_eq!(r.steps_differing, 0, "{example} on {chip}: first at {:?}", r.first_step);
            assert_eq!(r.rust.steps, (SECONDS / model.period).round() as usize, "{example} on {chip}");
            assert_eq!(r.rust.steps, r.c.steps);
            assert!(r.rust.equivalence.is_pass(), "{example} on {chip}: {:?}", r.rust.equivalence);
            assert_eq!(r.rust.lang, Lang::Rust);
            assert!(r.rust.cycles.min > 0 && r.rust.cycles.median <= r.rust.cycles.max, "{example} on {chip}");
            assert!(r.rust.core.text > 0 && r.rust.stack_bytes > 0, "{example} on {chip}: {:?}", r.rust.core);
            // The two images are distinct programs: the Rust one is not the C one under a new name.
            let elf = |n: &str| std::fs::read(dir.join(n)).unwrap();
            assert_ne!(elf("firmware-pil.elf"), elf("firmware-pil-rust.elf"), "{example} on {chip}");
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

#[test]
fn a_crate_that_computes_differently_fails_equivalence() {
    for (example, chip) in [("paper-rip-m4", Chip::CortexM4), ("paper-rip-avr", Chip::Atmega328p)] {
        if !tools_present(chip) {
            continue;
        }
        let (model, text) = common::load(example);
        let scenario = short_scenario(&model);
        let dir = work_dir(&format!("mutant-{chip}"));
        let c_fw = pil::build(&model, text.as_bytes(), chip, &dir).unwrap();
        let good = pil::build_rust(&model, text.as_bytes(), chip, &dir).unwrap();
        let c = pil::run_firmware(&model, &c_fw, &scenario).unwrap();
        let rust = pil::run_firmware(&model, &good, &scenario).unwrap();
        let (verdict, differing, _) = pil::rust_equivalence(&rust.records, &c);
        assert!(verdict.is_pass() && differing == 0, "{chip}: the unmutated crate: {verdict:?}");
        // The mutant: the error's setpoint one count off, in the crate only.
        let root = format!("{}_rs.rs", c_fw.program.name);
        let src = std::fs::read_to_string(dir.join(&root)).unwrap();
        let setpoint = if chip == Chip::Atmega328p { "512i32 - pot" } else { "2048i32 - pot" };
        assert!(src.contains(setpoint), "{chip}: the crate computes the error as {setpoint}");
        let mutated = src.replace(setpoint, &setpoint.replace("i32", "i32 + 1i32"));
        rip_codegen::private::replace_file(&dir.join(&root), mutated.as_bytes()).unwrap();
        let recipe = pil::Recipe::makefile(chip, &c_fw.program);
        let bad = pil::compile_rust_firmware(chip, &dir, c_fw.program.clone(), &recipe, &root).unwrap();
        let rust = pil::run_firmware(&model, &bad, &scenario).unwrap();
        let (verdict, differing, first) = pil::rust_equivalence(&rust.records, &c);
        assert!(verdict.is_fail(), "{chip}: the mutant passed");
        assert!(differing > 0 && first.is_some(), "{chip}");
        assert!(verdict.reason.as_deref().unwrap_or("").contains("differ from PIL-C"), "{chip}: {verdict:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn steps_compare_by_inputs_and_outputs_and_a_missing_step_differs() {
    let rec =
        |raw: i64, out: i64, cycles: u64| pil::Record { counts: vec![0], raw: vec![raw], outputs: vec![out], cycles };
    let a = vec![rec(1, 2, 10), rec(3, 4, 10)];
    // Cycles are the cores' own; they are not compared.
    assert_eq!(pil::records_differing(&a, &[rec(1, 2, 99), rec(3, 4, 7)]), (0, None));
    assert_eq!(pil::records_differing(&a, &[rec(1, 2, 10), rec(3, 5, 10)]), (1, Some(1)));
    assert_eq!(pil::records_differing(&a, &[rec(0, 2, 10), rec(3, 4, 10)]), (1, Some(0)));
    assert_eq!(pil::records_differing(&a, &a[..1]), (1, Some(1)));
}

#[test]
fn rip_pil_lang_rust_exits_3_naming_the_packages_when_rust_is_missing() {
    let chip = Chip::CortexM4;
    if !chip.tools().iter().all(|&t| tools::require_or_skip(t).is_some()) {
        return;
    }
    let dir = work_dir("missing");
    let out = Command::new(common::rip_exe())
        .env("RIP_RUSTC", dir.join("no-rustc-here"))
        .arg("pil")
        .arg(common::root().join("examples/paper-rip-m4.toml"))
        .args(["--target", "cortex-m4", "--lang", "rust", "--json", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("rustc for thumbv7em-none-eabihf missing: apt-get install rustc-web rust-web-src cargo-web"),
        "{err}"
    );
    assert!(!dir.join("out").exists(), "nothing is written when a tool is missing");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rip_pil_lang_rust_json_reports_both_cores() {
    let chip = Chip::Stm32f4;
    if !tools_present(chip) {
        return;
    }
    let dir = work_dir("json");
    let out = Command::new(common::rip_exe())
        .arg("pil")
        .arg(common::root().join("examples/paper-rip-stm32f4.toml"))
        .args(["--target", "stm32f4", "--lang", "rust", "--duration", "1 s", "--json", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {out:?}"));
    assert_eq!(v["lang"], "rust");
    assert_eq!(v["verdicts"]["equivalence"]["status"], "pass", "{v}");
    assert_eq!(v["vs_c"]["steps_differing"], 0, "{v}");
    assert_eq!(v["steps"], 100, "1 s at the 10 ms period");
    assert!(v["cycles_per_step"]["median"].as_u64().unwrap() > 0);
    assert!(v["vs_c"]["cycles_per_step"]["median"].as_u64().unwrap() > 0);
    assert!(v["text_bytes"].as_u64().unwrap() > 0 && v["vs_c"]["text_bytes"].as_u64().unwrap() > 0);
    assert!(v["toolchain"].as_str().unwrap().contains("thumbv7em-none-eabihf"), "{v}");
    assert!(dir.join("out/firmware-pil-rust.elf").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}
