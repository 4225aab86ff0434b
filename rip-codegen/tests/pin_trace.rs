//! The H-bridge direction pins of the generated ATmega328P firmware (its `main.c`, the firmware a
//! user flashes, not the PIL build), traced cycle by cycle on simavr: the ADC is fed readings that
//! reverse the drive again and again, simavr reports every change of the two pins with its CPU
//! cycle (`tests/c/simavr_pin_trace.c`), and at no cycle may both be high. The pins are checked on
//! two ports (the example's PD7 / PB0) and on one (PD7 / PD6), and a mutant with the sets before
//! the releases must be caught. Missing tools fail under RIP_REQUIRE_TOOLS=1 and are otherwise
//! skipped with one line.

mod common;

use rip_codegen::pil::{self, Chip};
use rip_codegen::tools;
use rip_model::ir::{BlockKind, Model};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// ADC0 readings, mV at AVcc = 5000 mV (512 counts, the example's setpoint, is 2500 mV): below
/// the setpoint drives forward, above it reverse, and 3500 mV is outside the ±28-count gate (off).
/// Runs of different lengths, so that every transition happens from a settled state and
/// straight after another one.
const PATTERN: &[u32] = &[2400, 2600, 2400, 2600, 2600, 2400, 2400, 2400, 2600, 3500, 2400, 3500, 2600, 2400];
/// Conversions (control steps) per run.
const STEPS: usize = 140;

fn tools_present() -> bool {
    Chip::Atmega328p.tools().iter().all(|&t| tools::require_or_skip(t).is_some())
}

fn scratch(tag: &str) -> PathBuf {
    rip_codegen::private::temp_dir_in(Path::new(env!("CARGO_TARGET_TMPDIR")), &format!("rip-pin-trace-{tag}-"))
        .expect("a private folder")
        .keep()
}

/// The trace harness, built once.
fn harness() -> &'static Path {
    static EXE: OnceLock<PathBuf> = OnceLock::new();
    EXE.get_or_init(|| {
        let dir = scratch("harness");
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c/simavr_pin_trace.c");
        let exe = dir.join("simavr_pin_trace");
        common::run(Command::new("gcc").args(["-O2", "-Wall", "-Wextra", "-Werror"]).arg(&src).arg("-o").arg(&exe).arg("-lsimavr"));
        exe
    })
}

/// The example with its reverse pin moved to `pin_b`. The target description lists PD7 and PB0 as
/// the only direction pins today, so `rip check` would refuse another; the pin is set in the
/// checked model instead, as a longer pin list would let a model do, to exercise the generator's
/// one-port output.
fn with_reverse_pin(pin_b: &str) -> (Model, String) {
    let (mut model, text) = common::load("paper-rip-avr");
    let bridge = model.blocks.iter_mut().find_map(|b| match &mut b.kind {
        BlockKind::HBridge { params, .. } => Some(params),
        _ => None,
    });
    bridge.expect("the example has an hbridge").pin_b = pin_b.to_string();
    (model, text)
}

/// The mutant: every direction set moved before the first direction release, so the pin
/// turning on rises while the other is still high.
fn sets_first(main_c: &str) -> String {
    let lines: Vec<&str> = main_c.lines().collect();
    let is_set = |l: &str| l.trim_start().starts_with("if (outputs.") && l.contains("PORT") && l.contains("|=");
    let is_release = |l: &str| l.trim_start().starts_with("if (!outputs.") && l.contains("PORT");
    let first = lines.iter().position(|l| is_release(l)).expect("main.c releases a direction pin");
    let sets: Vec<&str> = lines.iter().copied().filter(|l| is_set(l)).collect();
    assert_eq!(sets.len(), 2, "two direction sets in main.c");
    let mut out: Vec<&str> = lines[..first].to_vec();
    out.extend(&sets);
    out.extend(lines[first..].iter().copied().filter(|l| !is_set(l)));
    out.join("\n") + "\n"
}

/// Generates the ATmega328P firmware of `text`, optionally mutated, and links `main.c` with the
/// core under the Makefile's flags.
fn firmware((model, text): &(Model, String), mutant: bool, tag: &str) -> PathBuf {
    let g = rip_codegen::generate(model, text.as_bytes(), rip_model::target::find("atmega328p").unwrap())
        .unwrap_or_else(|e| panic!("{tag}: {e}"));
    let dir = common::write_temp(&g, &format!("pins-{tag}"));
    if mutant {
        let main = std::fs::read_to_string(dir.join("main.c")).unwrap();
        std::fs::write(dir.join("main.c"), sets_first(&main)).unwrap();
    }
    let core = format!("{}.c", g.program.name);
    pil::compile(Chip::Atmega328p, &dir, &["main.c", &core], "firmware.elf", true)
        .unwrap_or_else(|e| panic!("{tag}: {e}"));
    dir.join("firmware.elf")
}

/// What the trace shows.
#[derive(Debug, Default)]
struct Trace {
    /// Conversions (control steps) run.
    steps: usize,
    /// Drive reversals seen on the pins: forward to reverse, reverse to forward.
    reversals: [usize; 2],
    /// Cycles at which both pins were high, with how many cycles each overlap lasted.
    both_high: Vec<(u64, u64)>,
}

impl Trace {
    fn summary(&self) -> String {
        format!(
            "{} steps, {} forward->reverse and {} reverse->forward reversals, both high {} times (longest {} cycles)",
            self.steps,
            self.reversals[0],
            self.reversals[1],
            self.both_high.len(),
            self.both_high.iter().map(|&(_, n)| n).max().unwrap_or(0)
        )
    }
}

/// Runs `elf` on simavr with direction pins `a`, `b` (e.g. "D7") and the ADC fed `STEPS` readings.
fn trace(elf: &Path, a: &str, b: &str) -> Trace {
    let mut child = Command::new(harness())
        .arg(elf)
        .args([a, b, "0"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the harness starts");
    let input: String = PATTERN.iter().cycle().take(STEPS).map(|mv| format!("{mv}\n")).collect();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "the harness failed: {}\n{text}", String::from_utf8_lossy(&out.stderr));
    assert!(text.lines().any(|l| l.starts_with("E ")), "the run did not end: {text}");

    // Changes in one cycle are applied together: the state between two cycles is what counts.
    let mut changes: BTreeMap<u64, Vec<(usize, bool)>> = BTreeMap::new();
    let mut t = Trace::default();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f[..] {
            ["C", _, _] => t.steps += 1,
            ["P", cycle, pin, level] => {
                changes.entry(cycle.parse().unwrap()).or_default().push((pin.parse().unwrap(), level == "1"));
            }
            _ => {}
        }
    }
    let mut level = [false; 2];
    let mut driving: Option<usize> = None;
    let mut high_since: Option<u64> = None;
    for (&cycle, c) in &changes {
        for &(pin, l) in c {
            level[pin] = l;
        }
        match (level, high_since) {
            ([true, true], None) => high_since = Some(cycle),
            ([true, true], Some(_)) => {}
            (_, Some(since)) => {
                t.both_high.push((since, cycle - since));
                high_since = None;
            }
            _ => {}
        }
        let now = match level {
            [true, false] => Some(0),
            [false, true] => Some(1),
            _ => None,
        };
        if let (Some(was), Some(now)) = (driving, now) {
            if was != now {
                t.reversals[was] += 1;
            }
        }
        driving = now.or(driving);
    }
    if let Some(since) = high_since {
        t.both_high.push((since, u64::MAX));
    }
    t
}

#[test]
fn direction_pins_are_never_high_together_on_simavr() {
    if !tools_present() {
        return;
    }
    for (a, b) in [("PD7", "PB0"), ("PD7", "PD6")] {
        let model = with_reverse_pin(b);
        let (ta, tb) = (&a[1..], &b[1..]);
        let good = trace(&firmware(&model, false, &format!("{a}-{b}")), ta, tb);
        eprintln!("{a}/{b}: {}", good.summary());
        assert_eq!(good.steps, STEPS, "{a}/{b}: one conversion per step");
        assert!(
            good.reversals.iter().all(|&n| n >= 20),
            "{a}/{b}: the readings must reverse the drive often both ways: {good:?}"
        );
        assert!(good.both_high.is_empty(), "{a}/{b}: both direction pins high at (cycle, cycles) {:?}", good.both_high);

        let bad = trace(&firmware(&model, true, &format!("{a}-{b}-mutant")), ta, tb);
        eprintln!("{a}/{b} mutant: {}", bad.summary());
        assert!(!bad.both_high.is_empty(), "{a}/{b}: the trace misses the sets-first mutant: {bad:?}");
        assert!(bad.both_high.iter().all(|&(_, n)| n < 100), "{a}/{b}: the mutant overlaps only briefly: {bad:?}");
    }
}
