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

/// The examples whose requirements hold in simulation; the others carry the paper's claim, which
/// fails (the paper's gains drop the rod).
const BEHAVES: [&str; 3] = ["encoder-cascade.toml", "paper-rip-tuned.toml", "state-feedback.toml"];

fn status<'a>(v: &'a serde_json::Value, verdict: &str) -> &'a str {
    v["verdicts"][verdict]["status"].as_str().unwrap_or_else(|| panic!("no verdicts.{verdict}.status in {v}"))
}

#[test]
fn rip_verify_gives_three_verdicts_for_every_example() {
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
        let out = rip()
            .args(["verify", "--json", "--no-pil"])
            .arg(Path::new("examples").join(&n))
            .output()
            .expect("rip runs");
        let text = String::from_utf8_lossy(&out.stdout);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{n}: {e}: {text}"));
        assert_eq!(status(&v, "equivalence"), "pass", "{n}: {}", v["verdicts"]);
        assert_eq!(status(&v, "safety"), "pass", "{n}: {}", v["verdicts"]);
        let behaves = BEHAVES.contains(&n.as_str()) || n.contains("backcalc");
        assert_eq!(status(&v, "behaviour"), if behaves { "pass" } else { "fail" }, "{n}: {}", v["verdicts"]);
        assert_eq!(out.status.code(), Some(if behaves { 0 } else { 1 }), "{n}: exit 1 when a checked verdict fails");
        let pairs = v["pairs"].as_array().expect("pairs");
        assert!(pairs.len() >= 7, "{n}: MIL vs C and Rust, three outputs each, and C vs Rust");
        for p in pairs {
            for k in ["a", "b", "output", "max_abs", "max_rel", "first_violation_step", "tolerance"] {
                assert!(p.get(k).is_some(), "{n}: pair without `{k}`");
            }
        }
        assert!(pairs.iter().any(|p| p["a"] == "SIL-C" && p["b"] == "SIL-Rust" && p["max_abs"] == 0.0));
        assert_eq!(v["safety"].as_array().expect("safety").iter().filter(|p| p["pass"] != true).count(), 0, "{n}");
        // Every model scenario's behaviour row carries its requirements.
        for row in v["closed_loop"].as_array().expect("closed_loop") {
            if row["model_scenario"] == true {
                assert!(!row["requirements"].as_array().expect("requirements").is_empty(), "{n}: {row}");
            }
        }
    }
}

fn build(model: &Path, out_dir: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let out = rip().arg("build").arg(model).arg("--out").arg(out_dir).args(extra).output().expect("rip runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let html = std::fs::read_to_string(out_dir.join("report.html")).unwrap_or_default();
    (out.status.code(), text, html)
}

/// The banner's verdict row `name`: its `data-status`.
fn banner_status<'a>(html: &'a str, name: &str) -> &'a str {
    let key = format!("data-verdict=\"{name}\" data-status=\"");
    let at = html.find(&key).unwrap_or_else(|| panic!("no banner row {name}")) + key.len();
    &html[at..at + html[at..].find('"').expect("closing quote")]
}

#[test]
fn rip_build_of_the_paper_model_fails_behaviour_honestly_and_writes_the_report() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let out_dir = tmp("build");
    let (code, text, html) = build(Path::new("examples/paper-rip.toml"), &out_dir, &["--no-pil"]);
    assert_eq!(code, Some(1), "a checked requirement fails: {text}");
    assert!(text.contains("verdict: FAIL") && text.contains("behaviour    FAIL"), "{text}");
    assert!(text.contains("equivalence  pass") && text.contains("safety       pass"), "{text}");
    assert!(text.contains("upright_time ≥ 60 s"), "the failed requirement is named: {text}");
    assert!(html.contains("class=\"banner fail\""), "a red banner");
    assert_eq!(banner_status(&html, "behaviour"), "fail");
    assert_eq!(banner_status(&html, "equivalence"), "pass");
    assert_eq!(banner_status(&html, "safety"), "pass");
    assert!(html.contains("<svg") && html.contains("directions_exclusive"));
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

#[test]
fn rip_build_of_the_tuned_model_is_green_on_all_three() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let out_dir = tmp("build-tuned");
    let (code, text, html) = build(Path::new("examples/paper-rip-tuned.toml"), &out_dir, &["--no-pil"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("verdict: PASS"), "{text}");
    assert!(html.contains("class=\"banner pass\""));
    for v in ["behaviour", "equivalence", "safety"] {
        assert_eq!(banner_status(&html, v), "pass", "{v}");
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// A model whose scenarios declare no requirement: amber `not checked`, never green, exit 0.
#[test]
fn rip_build_without_requirements_is_not_checked_never_green() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let dir = tmp("build-noreq");
    std::fs::create_dir_all(&dir).unwrap();
    let tuned = std::fs::read_to_string(root().join("examples/paper-rip-tuned.toml")).unwrap();
    // Drop every `[[scenario.require]]` table (each is three lines and a blank).
    let mut kept = Vec::new();
    let mut skip = 0;
    for line in tuned.lines() {
        if line.starts_with("[[scenario.require]]") {
            skip = 3;
        }
        if skip > 0 {
            skip -= 1;
            continue;
        }
        kept.push(line);
    }
    let model = dir.join("noreq.toml");
    std::fs::write(&model, kept.join("\n")).unwrap();
    let (code, text, html) = build(&model, &dir.join("out"), &["--no-pil"]);
    assert_eq!(code, Some(0), "nothing checked failed: {text}");
    assert!(text.contains("warning[no-requirements]"), "rip check's warning: {text}");
    assert!(text.contains("behaviour    not checked  no requirements declared"), "{text}");
    assert!(html.contains("class=\"banner not-checked\""), "amber");
    assert!(!html.contains("class=\"banner pass\""));
    assert_eq!(banner_status(&html, "behaviour"), "not-checked");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The README's Quick-start model has no `[plant]`: it builds, its verdicts are not checked.
#[test]
fn rip_build_without_a_plant_generates_the_code_and_exits_0() {
    let dir = tmp("build-noplant");
    std::fs::create_dir_all(&dir).unwrap();
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme.find("```toml\n[model]\nname = \"balance\"").expect("the Quick-start model") + 8;
    let model = dir.join("balance.toml");
    std::fs::write(&model, &readme[start..start + readme[start..].find("```").unwrap()]).unwrap();
    let (code, text, html) = build(&model, &dir.join("out"), &[]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("not checked  no [plant]"), "{text}");
    assert!(dir.join("out/c/balance.c").is_file() && dir.join("out/f2812/main.c").is_file(), "{text}");
    assert!(html.contains("class=\"banner not-checked\""));
    let out = rip().args(["verify"]).arg(&model).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "verify has nothing to run against: invalid input");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A model written for the ATmega328P gets that chip's firmware folder from `rip build`.
#[test]
fn rip_build_writes_the_firmware_of_the_models_own_chip() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let dir = tmp("build-avr");
    let (_, text, _) = build(Path::new("examples/paper-rip-avr.toml"), &dir, &["--no-pil"]);
    for f in ["atmega328p/main.c", "atmega328p/Makefile", "atmega328p/README.md"] {
        assert!(dir.join(f).is_file(), "{f}: {text}");
    }
    assert!(text.contains("f2812      skipped: block `pot`"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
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
        assert_eq!(out.status.code(), Some(1), "the paper's gains fail their requirement: {text}");
        (text, std::fs::read_to_string(out_dir.join("report.html")).expect("report.html"))
    };
    let (text, html) = run(&[]);
    assert!(text.contains("PIL cortex-m4") && text.contains("instructions per step"), "{text}");
    assert!(text.contains("upright_hold PIL cortex-m4: upright_time ≥ 60 s"), "PIL's behaviour: {text}");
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
    assert_eq!(out.status.code(), Some(1), "the paper's gains fail: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let pil = v["pil"].as_array().expect("a pil array");
    assert_eq!(pil.len(), 1, "{pil:?}");
    assert_eq!(pil[0]["chip"], "atmega328p");
    assert_eq!(pil[0]["equivalence"]["status"], "pass");
    assert_eq!(pil[0]["behaviour"]["status"], "fail", "the rod falls on the chip too");
    assert!(pil[0]["metrics"]["upright_time_s"].as_f64().unwrap() < 60.0);
    assert!(pil[0]["cycles"][1].as_u64().unwrap() > 0);
    let share = pil[0]["period_share"][1].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0, "the slowest step fits the period: {share}");
    assert_eq!(status(&v, "behaviour"), "fail");
    assert_eq!(status(&v, "equivalence"), "pass");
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
    let out =
        rip().args(["build", "examples/paper-rip.toml", "--no-pil", "--out"]).arg(&dir).output().expect("rip runs");
    assert_eq!(out.status.code(), Some(1));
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
        text.contains("FAIL: a checked verdict failed") && text.contains("integrator_recovers"),
        "{}",
        &text[..text.len().min(500)]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The processes whose command line mentions `needle`.
fn processes_mentioning(needle: &str) -> Vec<u32> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            if String::from_utf8_lossy(&cmd).contains(needle) {
                found.push(pid);
            }
        }
    }
    found
}

/// SIGINT to `rip pil` stops the emulator with it and leaves no scratch folder.
#[test]
fn an_interrupted_pil_run_leaves_no_emulator_running() {
    for tool in [tools::ARM_GCC, tools::QEMU_ARM] {
        if tools::require_or_skip(tool).is_none() {
            return;
        }
    }
    let dir = tmp("sigint");
    let child = rip()
        .args(["pil", "examples/paper-rip-m4.toml", "--target", "cortex-m4", "--quiet", "--out"])
        .arg(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let elf = dir.join("firmware-pil.elf").display().to_string();
    let started = std::time::Instant::now();
    while processes_mentioning(&elf).is_empty() && started.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(!processes_mentioning(&elf).is_empty(), "the emulator started");
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(processes_mentioning(&elf), Vec::<u32>::new(), "no emulator left running");
    let _ = std::fs::remove_dir_all(&dir);
}
