//! `rip monitor` from the command line: a write the model does not allow is refused before
//! anything is built or sent (exit 2, nothing written); a PIL session on simavr prints the hello
//! and the acknowledgement and writes the telemetry as CSV and SVG; a model without a link is
//! refused with the line to add. The frames themselves are tested on both emulators in
//! rip-codegen/tests/monitor.rs.

use rip_codegen::tools;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rip() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rip"));
    c.current_dir(root());
    c
}

fn tmp(tag: &str) -> PathBuf {
    rip_codegen::private::temp_dir_in(Path::new(env!("CARGO_TARGET_TMPDIR")), &format!("rip-monitor-cli-{tag}-"))
        .expect("a private folder")
        .keep()
}

const LIVE: &str = "examples/paper-rip-avr-live.toml";

#[test]
fn a_write_outside_the_bounds_is_refused_before_anything_runs() {
    let dir = tmp("bounds");
    let csv = dir.join("t.csv");
    for (write, why) in [
        ("pid.kp=25@1s", "outside `pid.kp`'s bounds [0, 20]"),
        ("pid.kp=2 V", "`pid.kp` is in %/count, not V"),
        ("pid.kb=1", "no live parameter `pid.kb`; there are `pid.kp`, `pid.ki`, `pid.kd`"),
        ("pid.kp", "expected NAME=VALUE[@T]"),
    ] {
        let out = rip()
            .args(["monitor", LIVE, "--pil", "--write", write, "--csv"])
            .arg(&csv)
            .arg("--out")
            .arg(dir.join("build"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{write}: {err}");
        assert!(err.contains(why), "{write}: {err}");
        assert!(!csv.exists() && !dir.join("build").exists(), "{write}: nothing is written");
    }
}

#[test]
fn a_model_without_telemetry_is_refused_with_the_fix() {
    let out = rip().args(["monitor", "examples/paper-rip-avr.toml", "--pil"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("has no rip link: give `[target] telemetry` a rate"), "{err}");
}

#[test]
fn a_pil_session_records_the_telemetry_and_the_acknowledgement() {
    if [tools::AVR_GCC, tools::AVR_SIZE, tools::GCC, tools::LIBSIMAVR]
        .iter()
        .any(|&t| tools::require_or_skip(t).is_none())
    {
        return;
    }
    let dir = tmp("pil");
    let (csv, svg) = (dir.join("t.csv"), dir.join("t.svg"));
    let out = rip()
        .args(["monitor", LIVE, "--pil", "atmega328p", "--duration", "2 s", "--write", "pid.kp=8@1s", "--csv"])
        .arg(&csv)
        .arg("--plot")
        .arg(&svg)
        .arg("--out")
        .arg(dir.join("build"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("t =   0.000 s  hello: the firmware of `paper_rip_avr_live`"), "{stdout}");
    assert!(stdout.contains("t =   1.000 s  pid.kp = 8 %/count: acknowledged"), "{stdout}");
    assert!(stdout.contains("100 telemetry frames up to t = 2.00 s"), "{stdout}");
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(csv.lines().count(), 101, "a header and 100 samples (50 Hz for 2 s)");
    assert!(csv.starts_with("time_s,step,gate_open,forward,reverse,pot [counts],pid [1]\n0.02,2,1,"), "{csv}");
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.contains("<svg") && svg.contains("pid.kp = 8"), "the plot marks the write");
    // A second run does not replace the files without --force.
    let again = rip().args(["monitor", LIVE, "--pil", "--csv"]).arg(dir.join("t.csv")).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("exists; pass --force"));
}
