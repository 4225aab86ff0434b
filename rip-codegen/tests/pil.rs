//! Processor in the loop: every example's controller cross-compiled for every emulated chip and
//! run against its plant (short runs; `rip pil` runs the full scenarios). On the Cortex-M4F (QEMU
//! mps2-an386, and the STM32F4 firmware on netduinoplus2) the outputs must equal SIL's (the step program in f32) on every step; on the ATmega328P they must
//! be within the MIL tolerance of `rip_codegen::pil::compare`. Missing tools fail under
//! RIP_REQUIRE_TOOLS=1 and are otherwise skipped with one line.

mod common;

use rip_codegen::pil::{self, Chip, PilRun};
use rip_codegen::tools;
use std::path::PathBuf;
use std::process::Command;

/// Simulated time of each test run.
const SECONDS: f64 = 1.0;

fn tools_present(chip: Chip) -> bool {
    chip.tools().iter().all(|&t| tools::require_or_skip(t).is_some())
}

fn examples() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(common::root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn work_dir(tag: &str) -> PathBuf {
    rip_codegen::private::temp_dir_in(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")),
        &format!("rip-pil-test-{tag}-"),
    )
    .expect("a private folder")
    .keep()
}

fn run(example: &str, chip: Chip, tag: &str) -> PilRun {
    let (model, text) = common::load(example);
    let mut scenario = model.scenarios.first().cloned().expect("every example has a scenario");
    scenario.duration = scenario.duration.min(SECONDS);
    let dir = work_dir(&format!("{example}-{chip}-{tag}"));
    let r =
        pil::run(&model, text.as_bytes(), chip, &scenario, &dir).unwrap_or_else(|e| panic!("{example} on {chip}: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    r
}

#[test]
fn pil_passes_for_every_example_on_every_chip() {
    for chip in Chip::ALL {
        if !tools_present(chip) {
            continue;
        }
        for example in examples() {
            let r = run(&example, chip, "all");
            let d = &r.deviation;
            let period = common::load(&example).0.period;
            assert_eq!(r.steps, (SECONDS / period).round() as usize, "{example} on {chip}: one record per period");
            assert!(r.equivalence.is_pass(), "{example} on {chip}: {d:?}");
            assert!(d.mil_within_tolerance(), "{example} on {chip}: outside the MIL tolerance: {d:?}");
            if chip.counts_instructions() {
                assert_eq!(d.sil_steps_differing, 0, "{example} on {chip}: the Cortex-M4F differs from SIL: {d:?}");
            }
            assert!(r.cycles.min > 0 && r.cycles.min <= r.cycles.median && r.cycles.median <= r.cycles.max);
            assert!(r.core.text > 0 && r.stack_bytes > 0, "{example} on {chip}: sizes {:?}", r.core);
        }
    }
}

#[test]
fn lockstep_is_deterministic() {
    for chip in Chip::ALL {
        if !tools_present(chip) {
            continue;
        }
        let example = match chip {
            Chip::CortexM4 => "paper-rip-m4",
            Chip::Stm32f4 => "paper-rip-stm32f4",
            Chip::Atmega328p => "paper-rip-avr",
        };
        let a = run(example, chip, "a");
        let b = run(example, chip, "b");
        assert_eq!(a.records, b.records, "{chip}: two runs differ");
        assert_eq!(a.stack_bytes, b.stack_bytes);
        let distinct: std::collections::BTreeSet<u64> = a.records.iter().map(|r| r.cycles).collect();
        assert!(distinct.len() > 1, "{chip}: the step's cost should depend on its path: {distinct:?}");
    }
}

#[test]
fn the_chip_firmware_builds_with_the_makefile_flags() {
    for (example, chip) in [
        ("paper-rip-m4", Chip::CortexM4),
        ("paper-rip-avr", Chip::Atmega328p),
        ("paper-rip-avr-tuned-fixed", Chip::Atmega328p),
        ("paper-rip-stm32f4", Chip::Stm32f4),
    ] {
        if !tools_present(chip) {
            continue;
        }
        let g = common::generate(example, chip.name()).expect("generates");
        let dir = common::write_temp(&g, &format!("fw-{chip}"));
        let core = format!("{}.c", g.program.name);
        let sources: Vec<&str> = match chip {
            Chip::CortexM4 => vec!["main.c", "board_mps2.c", "startup.c", &core],
            Chip::Stm32f4 => vec!["main.c", "rip_clock.c", "startup.c", &core],
            Chip::Atmega328p => vec!["main.c", &core],
        };
        pil::compile(chip, &dir, &sources, "firmware.elf", true).unwrap_or_else(|e| panic!("{chip}: {e}"));
        let s = pil::sizes(chip, &dir, "firmware.elf").unwrap();
        assert!(s.text > 0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn rip_pil_exits_3_naming_the_package_when_a_tool_is_missing() {
    let rip = common::rip_exe();
    for (example, target) in [("paper-rip-m4", "cortex-m4"), ("paper-rip-stm32f4", "stm32f4")] {
        let model = common::root().join(format!("examples/{example}.toml"));
        let dir = work_dir("missing");
        let out = Command::new(&rip)
            .env("PATH", "")
            .arg("pil")
            .arg(&model)
            .args(["--target", target, "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(3), "{target}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("apt-get install gcc-arm-none-eabi"), "{target}: {err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// `rip pil --json` of `example` on `target`, its whole first scenario.
fn rip_pil_json(example: &str, target: &str) -> serde_json::Value {
    let dir = work_dir(&format!("verdicts-{target}"));
    let out = Command::new(common::rip_exe())
        .arg("pil")
        .arg(common::root().join(format!("examples/{example}.toml")))
        .args(["--target", target, "--json", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{target}: {out:?}");
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{target}: {e}: {out:?}"))
}

/// What a run concluded, without the model file's line numbers (the two examples differ in
/// their header comments): each verdict's status, and each requirement's metric, bounds, value
/// and status; with the metrics themselves.
fn conclusions(v: &serde_json::Value) -> serde_json::Value {
    let verdicts: Vec<(String, serde_json::Value)> =
        v["verdicts"].as_object().expect("verdicts").iter().map(|(k, x)| (k.clone(), x["status"].clone())).collect();
    let requirements: Vec<serde_json::Value> = v["requirements"]
        .as_array()
        .expect("requirements")
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r.as_object_mut().expect("a requirement").remove("line");
            r
        })
        .collect();
    serde_json::json!({ "verdicts": verdicts, "requirements": requirements, "metrics": v["metrics"] })
}

#[test]
fn the_stm32f4_on_netduinoplus2_gives_the_verdicts_of_the_cortex_m4_on_mps2() {
    if !tools_present(Chip::Stm32f4) {
        return;
    }
    let stm = rip_pil_json("paper-rip-stm32f4", "stm32f4");
    let m4 = rip_pil_json("paper-rip-m4", "cortex-m4");
    assert_eq!(stm["steps"], m4["steps"]);
    assert!(stm["verdicts"].as_object().is_some_and(|v| v.len() == 3), "{stm}");
    assert_eq!(conclusions(&stm), conclusions(&m4), "the two boards disagree");
    assert_eq!(stm["cycles_meaning"], m4["cycles_meaning"]);
}

#[test]
fn rip_pil_json_has_the_documented_keys() {
    if !tools_present(Chip::Atmega328p) {
        return;
    }
    let rip = common::rip_exe();
    let dir = work_dir("json");
    let out = Command::new(rip)
        .arg("pil")
        .arg(common::root().join("examples/paper-rip-avr.toml"))
        .args(["--target", "atmega328p", "--duration", "0.5 s", "--json", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "verdicts",
        "metrics",
        "requirements",
        "period_share",
        "steps",
        "cycles_per_step",
        "text_bytes",
        "data_bytes",
        "bss_bytes",
        "stack_bytes",
        "max_dev",
    ] {
        assert!(v.get(key).is_some(), "no `{key}` in {v}");
    }
    for key in ["min", "median", "max"] {
        assert!(v["cycles_per_step"][key].as_u64().is_some_and(|c| c > 0), "{v}");
    }
    assert_eq!(v["steps"], 50);
    let _ = std::fs::remove_dir_all(&dir);
}
