//! Processor in the loop: every example's controller cross-compiled for every emulated chip and
//! run against its plant (short runs; `rip pil` runs the full scenarios). On the Cortex-M4F (QEMU
//! mps2-an386, and the STM32F4 firmware on netduinoplus2) the outputs must equal SIL's (the step program in f32) on every step; on the ATmega328P they must
//! be within the MIL tolerance of `rip_codegen::pil::compare`. Missing tools fail under
//! RIP_REQUIRE_TOOLS=1 and are otherwise skipped with one line.

use crate::common;

use rip_codegen::pil::{self, Chip, PilRun};
use rip_codegen::tools;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;

/// Simulated time of each test run.
const SECONDS: f64 = 1.0;

fn tools_present(chip: Chip) -> bool {
    chip.tools().iter().all(|&t| tools::require_or_skip(t).is_some())
}

fn work_dir(tag: &str) -> PathBuf {
    common::work_dir(&format!("rip-pil-test-{tag}-"))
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
        for example in common::examples() {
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

/// `platformio.ini` as PlatformIO reads it, as far as the generated project uses it: `[section]`,
/// `key = value`, indented continuation lines (one value each), `;` and `#` comments, and
/// `extends` (the named section's keys, overridden by the section's own).
fn ini_env(text: &str, env: &str) -> BTreeMap<String, Vec<String>> {
    let mut sections: BTreeMap<String, BTreeMap<String, Vec<String>>> = BTreeMap::new();
    let (mut section, mut key) = (String::new(), None::<String>);
    for line in text.lines() {
        let content = line.split([';', '#']).next().unwrap_or("");
        if content.trim().is_empty() {
            continue;
        }
        if line.starts_with([' ', '\t']) {
            let k = key.clone().expect("a continuation line follows a key");
            sections.entry(section.clone()).or_default().entry(k).or_default().push(content.trim().to_string());
        } else if let Some(name) = content.trim().strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            section = name.to_string();
        } else {
            let (k, v) = content.split_once('=').unwrap_or_else(|| panic!("not `key = value`: {line:?}"));
            let values = if v.trim().is_empty() { vec![] } else { vec![v.trim().to_string()] };
            sections.entry(section.clone()).or_default().insert(k.trim().to_string(), values);
            key = Some(k.trim().to_string());
        }
    }
    let own = sections.get(env).unwrap_or_else(|| panic!("no [{env}] in platformio.ini")).clone();
    let mut merged = match own.get("extends") {
        Some(base) => ini_env(text, &base[0]),
        None => BTreeMap::new(),
    };
    merged.extend(own);
    merged
}

/// The `src/` files `build_src_filter` keeps: `+<*>` takes every C file, `-<name>` drops one.
fn src_filter(filter: &str, files: &[String]) -> Vec<String> {
    let mut kept: Vec<String> = Vec::new();
    for rule in filter.split_whitespace() {
        let pattern = rule[1..].strip_prefix('<').and_then(|p| p.strip_suffix('>')).expect("+<…> or -<…>");
        let hit = |f: &String| pattern == "*" || f == pattern;
        match &rule[..1] {
            "+" => {
                let new: Vec<String> = files.iter().filter(|f| hit(f) && !kept.contains(f)).cloned().collect();
                kept.extend(new);
            }
            "-" => kept.retain(|f| !hit(f)),
            _ => panic!("unknown filter rule {rule}"),
        }
    }
    kept
}

/// What `board = uno` adds to every compile and link: PlatformIO's `boards/uno.json` gives
/// `build.mcu = atmega328p` and `build.f_cpu = 16000000L`, which its bare-metal build script
/// (platform-atmelavr `builder/frameworks/_bare.py`) passes as `-mmcu=$BOARD_MCU` and
/// `F_CPU=$BOARD_F_CPU`. PlatformIO also puts the project's `include/` and `src/` on the path.
fn board_flags(board: &str) -> Vec<String> {
    assert_eq!(board, "uno", "the test knows the Uno's board manifest only");
    ["-mmcu=atmega328p", "-DF_CPU=16000000L", "-Iinclude", "-Isrc"].map(String::from).to_vec()
}

/// A [`pil::Recipe`] for one env of the project in `dir`: the flags and files its
/// `platformio.ini` names, split as PlatformIO splits `build_flags` (`-Wl,…` to the linker).
fn platformio_recipe(dir: &std::path::Path, env: &str, core: &str) -> (pil::Recipe, Vec<String>) {
    let ini = std::fs::read_to_string(dir.join("platformio.ini")).expect("platformio.ini");
    let e = ini_env(&ini, env);
    assert_eq!(e["platform"], ["atmelavr"]);
    assert!(!e.contains_key("framework"), "no Arduino core in the control path: {e:?}");
    let flags = &e["build_flags"];
    let mut cflags = board_flags(&e["board"][0]);
    cflags.extend(flags.iter().filter(|f| !f.starts_with("-Wl,")).cloned());
    let ldflags: Vec<String> = flags.iter().filter(|f| f.starts_with("-Wl,")).cloned().collect();
    let mut files: Vec<String> = std::fs::read_dir(dir.join("src"))
        .unwrap()
        .map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".c"))
        .collect();
    files.sort();
    let kept = src_filter(&e["build_src_filter"][0], &files);
    let sources: Vec<String> = kept.iter().filter(|f| *f != core).map(|f| format!("src/{f}")).collect();
    assert!(kept.iter().any(|f| f == core), "[{env}] leaves out the core: {kept:?}");
    let recipe = pil::Recipe {
        cflags,
        ldflags,
        core: format!("src/{core}"),
        sources,
        host: Some("../rip_simavr_host.c".into()),
    };
    (recipe, kept)
}

#[test]
fn the_platformio_project_builds_with_its_ini_flags_and_gives_the_makefiles_verdicts() {
    let chip = Chip::Atmega328p;
    if !tools_present(chip) {
        return;
    }
    // The tuned fixed-point example: its tap scenario passes, so the verdicts compared are
    // passes and measured metrics, not two failures.
    let example = "paper-rip-avr-tuned-fixed";
    let (model, text) = common::load(example);
    let g = common::generate(example, chip.name()).expect("generates");
    let out = common::write_temp(&g, "platformio");
    let dir = out.join(rip_codegen::target::atmega328p::PLATFORMIO_DIR);
    let core = format!("{}.c", g.program.name);

    // The flashable firmware, env `uno`: main.c and the core, with exactly the ini's flags.
    let (uno, kept) = platformio_recipe(&dir, "env:uno", &core);
    assert_eq!(kept, ["main.c".to_string(), core.clone()]);
    let flags: Vec<&str> = uno.cflags.iter().map(String::as_str).collect();
    let ldflags: Vec<&str> = uno.ldflags.iter().map(String::as_str).collect();
    let mut sources: Vec<&str> = uno.sources.iter().map(String::as_str).collect();
    sources.push(&uno.core);
    pil::compile_with(chip, &dir, &flags, &ldflags, &sources, "firmware.elf", true).unwrap_or_else(|e| panic!("{e}"));
    // The ini carries the Makefile's flags, no fewer: the Makefile's -Werror set among them.
    let make = std::fs::read_to_string(out.join("Makefile")).unwrap();
    let make_cflags = make.lines().find_map(|l| l.strip_prefix("CFLAGS  = ")).expect("CFLAGS in the Makefile");
    for f in make_cflags.split_whitespace() {
        assert!(uno.cflags.iter().any(|g| g == f), "platformio.ini lacks the Makefile's {f}");
    }

    // The PIL build, env `uno_pil`, against the Makefile's `make pil` on the same scenario.
    let (recipe, kept) = platformio_recipe(&dir, "env:uno_pil", &core);
    assert!(kept.contains(&"rip_pil.c".to_string()) && !kept.contains(&"main.c".to_string()), "{kept:?}");
    let scenario = model.scenarios.iter().find(|s| s.name == "tap").expect("a `tap` scenario").clone();
    let fw = pil::compile_firmware(chip, &dir, g.program.clone(), &recipe).unwrap_or_else(|e| panic!("{e}"));
    let pio = pil::run_firmware(&model, &fw, &scenario).unwrap_or_else(|e| panic!("platformio: {e}"));
    let make_dir = work_dir("platformio-make");
    let made = pil::run(&model, text.as_bytes(), chip, &scenario, &make_dir).unwrap_or_else(|e| panic!("make: {e}"));
    assert_eq!(pio.behaviour, made.behaviour);
    assert_eq!(pio.equivalence, made.equivalence);
    assert_eq!(pio.requirements, made.requirements);
    assert_eq!(pio.records, made.records, "the two builds run differently");
    assert!(made.behaviour.is_pass(), "the tap scenario should pass: {:?}", made.requirements);
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&make_dir);
}

/// The simavr board harness (`tests/c/simavr_board.c`), built into `dir`.
fn board_harness(dir: &std::path::Path) -> PathBuf {
    let exe = dir.join("simavr_board");
    common::run(
        Command::new("gcc")
            .args(["-O2", "-Wall", "-Wextra", "-Werror"])
            .arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c/simavr_board.c"))
            .arg("-o")
            .arg(&exe)
            .arg("-lsimavr"),
    );
    exe
}

/// The Uno firmware a user flashes, whole, as the plant's controller: each step the ADC
/// conversion reads the plant's count (as millivolts, the smallest that simavr's `mV · 1023 /
/// 5000` turns into it), and the plant gets what the board puts out: the direction pins' levels
/// and Timer1's duty from its registers.
struct UnoBoard {
    child: std::process::Child,
    out: std::io::BufReader<std::process::ChildStdout>,
    started: bool,
    /// (direction a, direction b, duty counts, top) after each step.
    outputs: Vec<(bool, bool, u32, u32)>,
}

impl UnoBoard {
    fn next_state(&mut self) -> (bool, bool, u32, u32) {
        use std::io::BufRead as _;
        loop {
            let mut line = String::new();
            assert!(self.out.read_line(&mut line).unwrap() > 0, "the board harness ended early");
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.first() == Some(&"S") {
                let n = |i: usize| f[i].parse::<u32>().unwrap();
                return (n(2) != 0, n(3) != 0, n(4), n(5));
            }
        }
    }
}

impl rip_model::sim::Controller for UnoBoard {
    fn reset(&mut self) {}

    fn step(&mut self, counts: &[i32]) -> rip_model::plant::bridge::Actuation {
        use std::io::Write as _;
        if !self.started {
            self.started = true;
            let s = self.next_state();
            assert_eq!((s.0, s.1, s.2), (false, false, 0), "the bridge is off before the first step");
        }
        let c = counts[0];
        let mv = (c * 5000 + 1022) / 1023;
        assert_eq!(mv * 1023 / 5000, c);
        writeln!(self.child.stdin.as_mut().unwrap(), "{mv}").unwrap();
        let s = self.next_state();
        self.outputs.push(s);
        rip_model::plant::bridge::Actuation { in1: s.0, in2: s.1, duty: f64::from(s.2) / f64::from(s.3) }
    }
}

/// The Uno firmware of `example` (its main.c as `edit` leaves it) on the board harness against
/// the plant: the program, the board's outputs each step, and the trajectory.
type BoardRun = (rip_codegen::Generated, Vec<(bool, bool, u32, u32)>, rip_model::sim::Trace);

fn board_run(example: &str, edit: &dyn Fn(String) -> String) -> BoardRun {
    let (model, _) = common::load(example);
    let mut scenario = model.scenarios.first().cloned().unwrap();
    scenario.duration = scenario.duration.min(SECONDS);
    let g = common::generate(example, "atmega328p").expect("generates");
    let dir = common::write_temp(&g, "uno-board");
    let main = std::fs::read_to_string(dir.join("main.c")).unwrap();
    std::fs::write(dir.join("main.c"), edit(main)).unwrap();
    let core = format!("{}.c", g.program.name);
    pil::compile(Chip::Atmega328p, &dir, &["main.c", &core], "firmware.elf", true).unwrap();
    let b = &g.program.bridges[0];
    assert_eq!((b.pin_a.as_str(), b.pin_b.as_str(), b.pin_enable.as_str()), ("PD7", "PB0", "OC1A"));
    assert_eq!(g.program.sensors.len(), 1);
    let mut child = Command::new(board_harness(&dir))
        .arg(dir.join("firmware.elf"))
        .args(["B1", "D7", "B0", "0", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut board = UnoBoard { child, out, started: false, outputs: Vec::new() };
    let plant = model.plant.as_ref().unwrap();
    let trace = rip_model::sim::simulate(plant, &scenario, model.period, &mut board).unwrap();
    drop(board.child.stdin.take());
    assert!(board.child.wait().unwrap().success());
    let _ = std::fs::remove_dir_all(&dir);
    (g, board.outputs, trace)
}

/// The board layer in the loop: the Uno firmware a user flashes (`main.c`: Timer2's control
/// interrupt, the ADC conversion, the direction pins, Timer1's PWM), whole, on simavr against
/// the plant, closed loop, gives the trajectory of the PIL run (the core alone through the PIL
/// port) exactly: the same outputs every step, the same tilt to the last bit. A mutant board
/// layer (OCR1A one count high) is caught.
#[test]
fn the_uno_board_layer_in_the_loop_gives_the_pil_trajectory() {
    if !tools_present(Chip::Atmega328p) {
        return;
    }
    let example = "paper-rip-avr";
    let pil_run = run(example, Chip::Atmega328p, "board-ref");
    let (g, outputs, trace) = board_run(example, &|m| m);
    let b = &g.program.bridges[0];
    assert_eq!(outputs.len(), pil_run.records.len());
    let top = match g.program.params[b.period].value {
        rip_codegen::program::Value::U16(n) => u32::from(n),
        ref v => panic!("{v:?}"),
    };
    let want: Vec<(bool, bool, u32, u32)> = pil_run
        .records
        .iter()
        .map(|r| (r.outputs[b.a] != 0, r.outputs[b.b] != 0, r.outputs[b.duty] as u32, top))
        .collect();
    for (k, (got, want)) in outputs.iter().zip(&want).enumerate() {
        assert_eq!(got, want, "step {k}: the board's pins and Timer1 against the PIL outputs");
    }
    let tilt = |t: &rip_model::sim::Trace| t.rows.iter().map(|r| r.tilt).collect::<Vec<f64>>();
    assert_eq!(tilt(&trace), tilt(&pil_run.trace), "the same trajectory");
    assert!(outputs.iter().any(|o| o.2 != 0 && o.2 != top), "the run drives partial duties");
    assert!(outputs.iter().any(|o| o.0) && outputs.iter().any(|o| o.1), "both directions");

    let (_, bad, _) = board_run(example, &|m| {
        let e = m.replacen("(outputs.motor_duty - 1u)", "(outputs.motor_duty)", 1);
        assert_ne!(e, m, "the mutant applies");
        e
    });
    assert_ne!(bad, want, "the mutant's duty differs");
}
