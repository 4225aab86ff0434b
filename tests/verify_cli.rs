//! `rip verify` and `rip build` end to end: every example verifies; the README's main command
//! exits 0 and writes a self-contained report; a missing C compiler exits 3 naming the package;
//! the report renders in headless Chromium with its verdicts.

use rip_codegen::tools::{self, Tool};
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
    // A private folder with a random name, never a predictable one in the shared /tmp.
    rip_codegen::private::temp_dir(&format!("rip-verify-cli-{tag}-")).expect("a private folder").keep()
}

#[test]
fn rip_verify_passes_for_every_example() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let mut names: Vec<String> = std::fs::read_dir(root().join("examples"))
        .expect("examples/")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 4);
    for n in names {
        let out = rip().args(["verify", "--json"]).arg(Path::new("examples").join(&n)).output().expect("rip runs");
        let text = String::from_utf8_lossy(&out.stdout);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{n}: {e}: {text}"));
        assert_eq!(out.status.code(), Some(0), "{n}: {text}");
        assert_eq!(v["pass"], true, "{n}");
        let pairs = v["pairs"].as_array().expect("pairs");
        assert!(pairs.len() >= 7, "{n}: MIL vs C and Rust, three outputs each, and C vs Rust");
        for p in pairs {
            for k in ["a", "b", "output", "max_abs", "max_rel", "first_violation_step", "tolerance"] {
                assert!(p.get(k).is_some(), "{n}: pair without `{k}`");
            }
        }
        assert!(pairs.iter().any(|p| p["a"] == "SIL-C" && p["b"] == "SIL-Rust" && p["max_abs"] == 0.0));
        assert_eq!(v["safety"].as_array().expect("safety").iter().filter(|p| p["pass"] != true).count(), 0, "{n}");
    }
}

#[test]
fn rip_build_of_the_paper_model_exits_0_and_writes_the_report() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let out_dir = tmp("build");
    let out = rip().args(["build", "examples/paper-rip.toml", "--out"]).arg(&out_dir).output().expect("rip runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("back-to-back MIL/SIL") && text.contains("pass"), "{text}");
    let html = std::fs::read_to_string(out_dir.join("report.html")).expect("report.html");
    assert!(html.contains("VERIFIED: PASS") && html.contains("<svg") && html.contains("directions_exclusive"));
    assert!(
        !html.contains("<script") && !html.contains("href=\"http") && !html.contains("<link"),
        "no network resources"
    );
    for f in ["c/paper_rip.c", "rust/src/lib.rs", "f2812/main.c", "model.json"] {
        assert!(out_dir.join(f).is_file(), "{f}");
        assert!(f == "model.json" || html.contains(&format!("href=\"{f}\"")), "link to {f}");
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// `rip build` runs PIL on the chips a model fits, lists it and puts it in the report; `--no-pil`
/// skips it.
#[test]
fn rip_build_runs_pil_where_the_model_fits_and_no_pil_skips_it() {
    for tool in [tools::GCC, tools::ARM_GCC, tools::QEMU_ARM] {
        if tools::require_or_skip(tool).is_none() {
            return;
        }
    }
    let out_dir = tmp("build-pil");
    let run = |extra: &[&str]| {
        let out =
            rip().args(["build", "examples/paper-rip-m4.toml", "--out"]).arg(&out_dir).args(extra).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{text}");
        (text, std::fs::read_to_string(out_dir.join("report.html")).expect("report.html"))
    };
    let (text, html) = run(&[]);
    assert!(text.contains("PIL cortex-m4") && text.contains("cycles/step"), "{text}");
    assert!(text.contains("atmega328p skipped"), "the AVR does not fit a 12-bit ADC model: {text}");
    assert!(html.contains("Processor in the loop") && html.contains("<td>cortex-m4</td>"));
    let (text, html) = run(&["--no-pil"]);
    assert!(!text.contains("PIL cortex-m4") && !html.contains("Processor in the loop"), "{text}");
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// `rip verify` includes PIL where the tools are present: the AVR model runs on simavr.
#[test]
fn rip_verify_includes_pil_on_the_chips_that_fit() {
    for tool in [tools::GCC, tools::AVR_GCC, tools::LIBSIMAVR] {
        if tools::require_or_skip(tool).is_none() {
            return;
        }
    }
    let out = rip().args(["verify", "examples/paper-rip-avr.toml", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let pil = v["pil"].as_array().expect("a pil array");
    assert_eq!(pil.len(), 1, "{pil:?}");
    assert_eq!(pil[0]["chip"], "atmega328p");
    assert_eq!(pil[0]["pass"], true);
    assert!(pil[0]["cycles"][1].as_u64().unwrap() > 0);
}

#[test]
fn no_c_compiler_exits_3_naming_the_package() {
    let empty = tmp("empty-path");
    std::fs::create_dir_all(&empty).expect("dir");
    let out = rip()
        .args(["verify", "examples/paper-rip.toml"])
        .env("PATH", &empty)
        .env_remove("CC")
        .env("RIP_CACHE_DIR", empty.join("cache"))
        .output()
        .expect("rip runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("apt-get install gcc"), "{err}");
    let _ = std::fs::remove_dir_all(&empty);
}

const CHROMIUM: Tool = Tool { name: "chromium", package: "chromium" };

#[test]
fn the_report_renders_in_headless_chromium() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let Some(chromium) = tools::require_or_skip(CHROMIUM) else { return };
    let dir = tmp("chromium");
    let out = rip().args(["build", "examples/paper-rip.toml", "--out"]).arg(&dir).output().expect("rip runs");
    assert_eq!(out.status.code(), Some(0));
    let report = dir.join("report.html");
    let profile = dir.join("profile");
    let png = dir.join("report.png");
    let run = |extra: &[&str]| {
        Command::new(&chromium)
            .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
            .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
            .arg(format!("--user-data-dir={}", profile.display()))
            .args(extra)
            .arg(format!("file://{}", report.display()))
            .output()
            .expect("chromium runs")
    };
    let shot = run(&[&format!("--screenshot={}", png.display()), "--window-size=1280,2000"]);
    assert!(shot.status.success(), "{}", String::from_utf8_lossy(&shot.stderr));
    let bytes = std::fs::read(&png).expect("the screenshot");
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000, "a real picture");
    // The rendered DOM shows the verdicts.
    let dom = run(&["--dump-dom"]);
    let text = String::from_utf8_lossy(&dom.stdout);
    assert!(
        text.contains("VERIFIED: PASS") && text.contains("integrator_recovers"),
        "{}",
        &text[..text.len().min(500)]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
