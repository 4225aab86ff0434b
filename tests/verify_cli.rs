//! `rip verify` and `rip build` end to end: every example verifies; the README's main command
//! writes a self-contained report (red for the paper's gains, which fail its requirement in
//! simulation; green for the tuned ones); a missing C compiler exits 3 naming the package; the
//! report renders in headless Chromium at 1280 and 800 px with its verdicts, plots and tables, and
//! nothing wider than the window.

use crate::support as cli;

use cli::tree;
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
    // A private folder with a random name under target/tmp, not littering the shared /tmp.
    rip_codegen::private::temp_dir_in(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")),
        &format!("rip-verify-cli-{tag}-"),
    )
    .expect("a private folder")
    .keep()
}

/// The examples whose requirements hold in simulation; the others carry the paper's claim, which
/// fails (the paper's gains drop the rod).
const BEHAVES: [&str; 8] = [
    "encoder-cascade.toml",
    "paper-rip-avr-live.toml",
    "paper-rip-avr-tuned-fixed.toml",
    "paper-rip-tuned.toml",
    "paper-rip-tuned-calibrated.toml",
    "paper-rip-tuned-fixed.toml",
    "state-feedback.toml",
    "uno-cascade.toml",
];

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

/// `rip build MODEL --out DIR`, with its exit code, output and `DIR/report.html`.
fn build(example: &str, out_dir: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let out = rip()
        .args(["build", &format!("examples/{example}.toml"), "--out"])
        .arg(out_dir)
        .args(extra)
        .output()
        .expect("rip runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let html =
        std::fs::read_to_string(out_dir.join("report.html")).unwrap_or_else(|e| panic!("report.html: {e}\n{text}"));
    (out.status.code(), text, html)
}

/// `rip build MODEL --out DIR` for any model file; the report may be missing.
fn build_path(model: &Path, out_dir: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let out = rip().arg("build").arg(model).arg("--out").arg(out_dir).args(extra).output().expect("rip runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let html = std::fs::read_to_string(out_dir.join("report.html")).unwrap_or_default();
    (out.status.code(), text, html)
}

/// The `data-status` of verdict row `verdict` in the banner.
fn verdict_status<'a>(html: &'a str, verdict: &str) -> &'a str {
    let key = format!("data-verdict=\"{verdict}\" data-status=\"");
    let at = html.find(&key).unwrap_or_else(|| panic!("no `{verdict}` row in the banner")) + key.len();
    &html[at..at + html[at..].find('"').expect("a closing quote")]
}

/// What every report holds: the banner with three verdict rows, the four plots of every model
/// scenario and its requirement table, the analysis; offline (no script, no network); small.
fn assert_report_shape(html: &str, scenarios: &[&str]) {
    assert!(html.contains("id=\"banner\""), "the banner");
    assert_eq!(html.matches("class=\"verdict-row\"").count(), 3, "three verdict rows");
    for sc in scenarios {
        for signal in ["tilt", "arm", "command", "duty"] {
            let plot = format!("data-scenario=\"{sc}\" data-signal=\"{signal}\"");
            assert!(html.contains(&plot), "plot {signal} of {sc}");
        }
        assert!(html.contains(&format!("class=\"requirements\" data-scenario=\"{sc}\"")), "requirements of {sc}");
    }
    assert!(html.contains("tilt from upright (°)") && html.contains("time (s)") && html.contains("arm angle (°)"));
    assert!(html.contains("class=\"poles\"") && html.contains("Warnings"), "the analysis");
    for bad in ["<script", "src=\"http", "href=\"http", "<link", "url(http"] {
        assert!(!html.contains(bad), "no script, no network resources: {bad}");
    }
    assert!(html.len() < 400_000, "the report stays small: {} bytes", html.len());
}

/// The paper's gains fail its own requirement in simulation: the report says so in red, with
/// equivalence and safety still checked and passing, and links the generated files.
#[test]
fn rip_build_of_the_paper_model_fails_behaviour_honestly_and_writes_the_report() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let out_dir = tmp("build");
    let (code, text, html) = build("paper-rip", &out_dir, &[]);
    assert_eq!(code, Some(1), "a requirement fails: {text}");
    assert!(text.contains("behaviour    FAIL") && text.contains("equivalence  pass"), "{text}");
    assert_report_shape(&html, &["upright_hold", "tap"]);
    assert_eq!(verdict_status(&html, "behaviour"), "fail");
    assert_eq!(verdict_status(&html, "equivalence"), "pass");
    assert_eq!(verdict_status(&html, "safety"), "pass");
    assert!(html.contains("class=\"banner fail\"") && html.contains("directions_exclusive"));
    assert!(html.contains("upright_time ≥ 60 s (line"), "the failed requirement with its line");
    // Why, in one paragraph, from the linear analysis.
    let why = &html[html.find("id=\"why\"").expect("the why paragraph")..];
    assert!(why.contains("relay on the sensor") && why.contains("nothing measures the arm"), "the cause");
    assert!(text.contains("why the behaviour fails:"), "{text}");
    assert!(text.contains("--pid --dry-run` searches PID gains that pass"), "it points at the tuner: {text}");
    for code in ["MIL", "SIL-C", "SIL-Rust", "SIL-firmware"] {
        assert!(html.contains(&format!("<th>{code}</th>")), "a requirement column for {code}");
    }
    for f in ["c/paper_rip.c", "rust/src/lib.rs", "f2812/main.c", "model.json"] {
        assert!(out_dir.join(f).is_file(), "{f}");
        assert!(f == "model.json" || html.contains(&format!("href=\"{f}\"")), "link to {f}");
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

/// The retuned gains hold every requirement: the only green banner, and the logged pid plotted.
#[test]
fn rip_build_of_the_tuned_model_is_green_and_plots_its_logged_block() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let out_dir = tmp("build-tuned");
    let (code, text, html) = build("paper-rip-tuned", &out_dir, &["--no-pil"]);
    assert_eq!(code, Some(0), "{text}");
    assert_report_shape(&html, &["upright_hold", "tap"]);
    for v in ["behaviour", "equivalence", "safety"] {
        assert_eq!(verdict_status(&html, v), "pass", "{v}");
    }
    assert!(html.contains("class=\"banner pass\""));
    assert!(html.contains("data-signal=\"log_pid\""), "the pid, logged with log = true");
    assert!(html.contains("max_tilt ≤ 5°"), "the requirement band");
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
    let (code, text, html) = build_path(&model, &dir.join("out"), &["--no-pil"]);
    assert_eq!(code, Some(0), "nothing checked failed: {text}");
    assert!(text.contains("warning[no-requirements]"), "rip check's warning: {text}");
    assert!(text.contains("behaviour    not checked"), "{text}");
    assert!(text.contains("upright_hold MIL: no requirements declared"), "{text}");
    assert!(text.contains("not checked PIL: not run (--no-pil)"), "said, not hidden: {text}");
    assert!(html.contains("class=\"banner not-checked\""), "amber");
    assert!(!html.contains("class=\"banner pass\""));
    assert_eq!(verdict_status(&html, "behaviour"), "not-checked");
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
    let (code, text, html) = build_path(&model, &dir.join("out"), &[]);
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
    let (_, text, _) = build_path(Path::new("examples/paper-rip-avr.toml"), &dir, &["--no-pil"]);
    for f in ["atmega328p/main.c", "atmega328p/Makefile", "atmega328p/README.md"] {
        assert!(dir.join(f).is_file(), "{f}: {text}");
    }
    // The other chips are named once, not tried one by one nor listed as not checked rows.
    let line = "not built for f2812, cortex-m4, stm32f4 (the model's [target] is atmega328p;";
    assert_eq!(text.matches(line).count(), 1, "{text}");
    assert!(!text.contains("skipped") && !text.contains("SIL-firmware") && !text.contains("PIL stm32f4"), "{text}");
    assert!(!dir.join("f2812").exists() && !dir.join("cortex-m4").exists(), "{text}");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(html.matches("not built for f2812, cortex-m4, stm32f4").count(), 1);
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
    // The paper's gains fail its upright requirement (exit 1) in every code, PIL included.
    let run = |extra: &[&str]| {
        let (code, text, html) = build("paper-rip-m4", &out_dir, extra);
        assert_eq!(code, Some(1), "{text}");
        (text, html)
    };
    let (text, html) = run(&[]);
    assert!(text.contains("PIL cortex-m4") && text.contains("instructions per step"), "{text}");
    assert!(text.contains("upright_hold PIL cortex-m4: upright_time ≥ 60 s"), "PIL's behaviour: {text}");
    assert!(text.contains("not built for f2812, stm32f4, atmega328p"), "only the model's chip: {text}");
    assert!(!text.contains("skipped"), "{text}");
    assert!(html.contains("Processor in the loop") && html.contains("<th>cortex-m4</th>"));
    assert!(
        html.contains("of the period") && html.contains("instructions"),
        "cycles with their unit, share of the period"
    );
    assert!(html.contains("<th>PIL cortex-m4</th>"), "PIL in the requirement table");
    assert!(html.contains("— MIL, SIL-C, PIL cortex-m4"), "the PIL trace overlaid on the plots");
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
    let rows = v["pil"].as_array().expect("a pil array");
    let pil: Vec<&serde_json::Value> = rows.iter().filter(|r| r["lang"] == "c").collect();
    assert_eq!(pil.len(), 1, "{rows:?}");
    assert_eq!(pil[0]["chip"], "atmega328p");
    assert_eq!(pil[0]["equivalence"]["status"], "pass");
    assert_eq!(pil[0]["behaviour"]["status"], "fail", "the rod falls on the chip too");
    assert!(pil[0]["metrics"]["upright_time_s"].as_f64().unwrap() < 60.0);
    assert!(pil[0]["cycles"][1].as_u64().unwrap() > 0);
    let share = pil[0]["period_share"][1].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0, "the slowest step fits the period: {share}");
    assert_eq!(status(&v, "behaviour"), "fail");
    assert_eq!(status(&v, "equivalence"), "pass");
    // The Rust crate on the same chip, beside it: bit for bit the C run's steps.
    let rust: Vec<&serde_json::Value> = rows.iter().filter(|r| r["lang"] == "rust").collect();
    if tools::require_or_skip(tools::RUST_AVR).is_some() {
        assert_eq!(rust.len(), 1, "{rows:?}");
        assert_eq!(rust[0]["chip"], "atmega328p");
        assert_eq!(rust[0]["equivalence"]["status"], "pass", "{:?}", rust[0]);
        assert_eq!(rust[0]["metrics"], pil[0]["metrics"], "the same trajectory");
        assert_ne!(rust[0]["core"], pil[0]["core"], "a different build");
    } else {
        assert!(rust.is_empty());
        let listed = v["verdicts"]["equivalence"]["not_checked"].to_string();
        assert!(listed.contains("PIL-Rust atmega328p: rustc for avr-none missing"), "{listed}");
    }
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

const CHROMIUM: Tool = Tool::program("chromium", "chromium");

/// Headless Chromium on `page` at `width` × `height`, with a fresh profile under `dir`.
fn chromium(exe: &Path, dir: &Path, page: &Path, width: u32, height: u32, extra: &[&str]) -> std::process::Output {
    let profile = dir.join(format!("profile-{width}"));
    Command::new(exe)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={width},{height}"))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs")
}

/// A script appended to a copy of the report (the report itself has none): after layout it writes
/// the viewport width, the document's scroll width and every element whose box ends right of the
/// viewport into `<pre id="rip-layout">`, as JSON.
const LAYOUT_PROBE: &str = r#"<script>
(function () {
  var vw = document.documentElement.clientWidth, wide = [];
  document.querySelectorAll("body *").forEach(function (e) {
    var r = e.getBoundingClientRect();
    if (r.width > 0 && r.right > vw + 0.5) {
      var c = e.getAttribute("class");
      wide.push(e.tagName.toLowerCase() + (c ? "." + c : "") + " ends at " + Math.round(r.right));
    }
  });
  var p = document.createElement("pre");
  p.id = "rip-layout";
  p.textContent = JSON.stringify({ viewport: vw, inner: window.innerWidth,
    scroll: document.documentElement.scrollWidth, wide: wide.slice(0, 20) });
  document.body.appendChild(p);
})();
</script>"#;

/// The reports of the paper model and the tuned one render in headless Chromium at 1280 and 800 px:
/// the DOM has the banner with its three verdict rows, every plot and the requirement tables;
/// nothing is wider than the viewport (measured by a probe script in a copy of the page); the
/// screenshots are real pictures of the window's width.
#[test]
fn the_report_renders_in_headless_chromium_at_1280_and_800_px() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let Some(exe) = tools::require_or_skip(CHROMIUM) else { return };
    let dir = tmp("chromium");
    for (example, behaviour) in [("paper-rip", "fail"), ("paper-rip-tuned", "pass")] {
        let out_dir = dir.join(example);
        let (_, text, html) = build(example, &out_dir, &["--no-pil"]);
        assert_eq!(verdict_status(&html, "behaviour"), behaviour, "{example}: {text}");
        let report = out_dir.join("report.html");
        let probe = out_dir.join("layout-probe.html");
        std::fs::write(&probe, html.replace("</body>", &format!("{LAYOUT_PROBE}\n</body>"))).unwrap();
        for width in [1280u32, 800] {
            // The rendered DOM: banner, verdicts, plots, requirement tables.
            let dom = chromium(&exe, &dir, &report, width, 2000, &["--dump-dom"]);
            let dom = String::from_utf8_lossy(&dom.stdout);
            assert!(dom.contains("id=\"banner\""), "{example} @ {width}: {}", &dom[..dom.len().min(300)]);
            assert_eq!(dom.matches("class=\"verdict-row\"").count(), 3, "{example} @ {width}");
            assert!(dom.contains(&format!("data-verdict=\"behaviour\" data-status=\"{behaviour}\"")));
            assert!(dom.matches("class=\"plot\"").count() >= 8, "{example} @ {width}: four plots per scenario");
            assert_eq!(dom.matches("class=\"requirements\"").count(), 2, "{example} @ {width}");
            // Nothing wider than the viewport.
            let probed = chromium(&exe, &dir, &probe, width, 2000, &["--dump-dom"]);
            let probed = String::from_utf8_lossy(&probed.stdout);
            let json = probed
                .split("<pre id=\"rip-layout\">")
                .nth(1)
                .and_then(|t| t.split("</pre>").next())
                .unwrap_or_else(|| panic!("{example} @ {width}: the probe did not run"));
            let layout: serde_json::Value = serde_json::from_str(json).unwrap_or_else(|e| panic!("{e}: {json}"));
            assert_eq!(layout["inner"], width, "{example}: the window is {width} px wide: {layout}");
            let viewport = layout["viewport"].as_f64().unwrap();
            assert!(
                layout["scroll"].as_f64().unwrap() <= viewport,
                "{example} @ {width}: the page scrolls sideways: {layout}"
            );
            assert_eq!(layout["wide"].as_array().unwrap().len(), 0, "{example} @ {width}: clipped: {layout}");
            // A screenshot of that width.
            let png = dir.join(format!("{example}-{width}.png"));
            let shot = chromium(&exe, &dir, &report, width, 2000, &[&format!("--screenshot={}", png.display())]);
            assert!(shot.status.success(), "{}", String::from_utf8_lossy(&shot.stderr));
            let bytes = std::fs::read(&png).expect("the screenshot");
            assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000, "{example} @ {width}: a real picture");
            let png_width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
            assert_eq!(png_width, width, "{example}: the screenshot's width");
        }
    }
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
    let scratch = dir.join("tmp");
    std::fs::create_dir_all(&scratch).unwrap();
    let child = rip()
        .args(["pil", "examples/paper-rip-m4.toml", "--target", "cortex-m4", "--quiet", "--out"])
        .arg(dir.join("pil"))
        .env("TMPDIR", &scratch)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The firmware is built and run in rip's private scratch folder, named after its pid.
    let elf = format!("rip-pil-{}-", child.id());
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
    assert_eq!(std::fs::read_dir(&scratch).unwrap().count(), 0, "no scratch folder left");
    assert!(!dir.join("pil").exists(), "nothing half-written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The children of `parent` whose command line mentions `needle`.
fn children_mentioning(parent: u32, needle: &str) -> Vec<u32> {
    processes_mentioning(needle)
        .into_iter()
        .filter(|pid| {
            // `/proc/PID/stat`: "pid (comm) state ppid …"; comm may hold spaces, so split after ')'.
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            let ppid = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
            ppid == Some(parent)
        })
        .collect()
}

/// SIGINT while `rip build` runs the chip leaves the previous build in the folder exactly as it
/// was (no new code beside an old report), no scratch folder beside it, and exit 130.
#[test]
fn an_interrupted_build_leaves_the_previous_build_whole() {
    for tool in [tools::GCC, tools::ARM_GCC, tools::QEMU_ARM] {
        if tools::require_or_skip(tool).is_none() {
            return;
        }
    }
    let parent = tmp("interrupted");
    let out = parent.join("out");
    let first = rip()
        .args(["build", "examples/state-feedback.toml", "--no-pil", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(first.status.code(), Some(0), "{}", String::from_utf8_lossy(&first.stderr));
    let before = tree(&out);
    assert!(before.iter().any(|(p, _)| p == Path::new("report.html")));

    let child = rip()
        .args(["build", "examples/paper-rip-m4.toml", "--quiet", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while children_mentioning(child.id(), "qemu-system-arm").is_empty()
        && started.elapsed() < std::time::Duration::from_secs(120)
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(!children_mentioning(child.id(), "qemu-system-arm").is_empty(), "the build reached the chip");
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let done = child.wait_with_output().unwrap();
    assert_eq!(done.status.code(), Some(130), "{}", String::from_utf8_lossy(&done.stderr));
    assert!(tree(&out) == before, "the folder holds the previous build, unchanged");
    // The lock file (an flock, free once rip ends) stays if the handler's exit comes before the
    // build drops its lock; no other file may.
    let mut left: Vec<String> = std::fs::read_dir(&parent)
        .unwrap()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n != ".out.rip-lock")
        .collect();
    left.sort();
    assert_eq!(left, ["out"], "nothing but the folder (and its lock file)");
    let _ = std::fs::remove_dir_all(&parent);
}

#[test]
fn verify_with_variants_reports_passed_total_and_the_lower_bound() {
    let out = rip()
        .args(["verify", "examples/paper-rip-tuned.toml", "--no-pil", "--variants", "8", "--json"])
        .output()
        .expect("rip runs");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let rate = &v["variants"]["pass_rate"];
    let (passed, total) = (rate["passed"].as_u64().unwrap(), rate["total"].as_u64().unwrap());
    assert_eq!(total, 8, "{rate}");
    let bound = rate["lower_bound"].as_f64().unwrap();
    if passed == total {
        assert!((bound - 0.05f64.powf(1.0 / 8.0)).abs() < 1e-12);
    } else {
        assert!(bound < 0.05f64.powf(1.0 / 8.0));
    }
    // The behaviour verdict is the nominal plant's and the variants' together.
    let behaviour = &v["verdicts"]["behaviour"];
    if rate["verdict"]["status"] == "fail" {
        assert_eq!(behaviour["status"], "fail");
        assert!(
            behaviour["failed"].as_array().unwrap().iter().any(|f| f.as_str().unwrap().starts_with("variants: ")),
            "{behaviour}"
        );
        assert_eq!(out.status.code(), Some(1));
    }
    // Equivalence is the nominal plant's, as without --variants.
    assert_eq!(status(&v, "equivalence"), "pass");
}
