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

/// The live example for the Cortex-M4 board layer: the same model on UART0 and PWM1..PWM3.
fn cortex_m4_model(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join(LIVE)).unwrap();
    let text = text.replace("name = \"atmega328p\"", "name = \"cortex-m4\"").replace(
        "pin_a = \"PD7\", pin_b = \"PB0\", pin_enable = \"OC1A\"",
        "pin_a = \"PWM1\", pin_b = \"PWM2\", pin_enable = \"PWM3\"",
    );
    assert!(text.contains("\"cortex-m4\"") && text.contains("\"PWM3\""), "the example changed: update this test");
    let path = dir.join("live-m4.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Kills QEMU when the test ends, however it ends.
struct Emulator(std::process::Child);

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `rip monitor --port` against the firmware a user flashes: `rip gen`'s main.c, board layer and
/// rip_link.c, built with the Makefile's flags, on QEMU's mps2-an386 with its UART0 on a
/// pseudo-terminal. The board is already running when the monitor attaches, so the hello comes
/// from the monitor's identify request; a write in bounds is acknowledged, one outside them is not
/// sent, a read answers with the value in use.
#[test]
fn the_port_monitor_talks_to_the_real_firmware() {
    if [tools::ARM_GCC, tools::QEMU_ARM].iter().any(|&t| tools::require_or_skip(t).is_none()) {
        return;
    }
    use rip_codegen::target::cortex_m4::{ARCH_FLAGS, CFLAGS, LDFLAGS};
    let dir = tmp("port");
    let model = cortex_m4_model(&dir);
    let fw = dir.join("fw");
    let out = rip().args(["gen"]).arg(&model).arg("--out").arg(&fw).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cc = tools::ARM_GCC.find().unwrap();
    let built = Command::new(cc)
        .current_dir(&fw)
        .args(ARCH_FLAGS)
        .args(CFLAGS)
        .args(["main.c", "board_mps2.c", "startup.c", "paper_rip_avr_live.c", "rip_link.c"])
        .args(LDFLAGS)
        .args(["-o", "firmware.elf"])
        .output()
        .unwrap();
    assert!(built.status.success(), "{}", String::from_utf8_lossy(&built.stderr));
    let qemu = tools::QEMU_ARM.find().unwrap();
    let mut child = Command::new(qemu)
        .current_dir(&fw)
        .args(["-M", "mps2-an386", "-display", "none", "-monitor", "none", "-serial", "pty", "-kernel", "firmware.elf"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // QEMU names the pty on stdout; read it on a thread so that a silent QEMU fails the test.
    let stdout = child.stdout.take().unwrap();
    let emulator = Emulator(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::BufRead;
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut said = String::new();
    let pts = loop {
        let line =
            rx.recv_timeout(std::time::Duration::from_secs(20)).unwrap_or_else(|_| panic!("QEMU named no pty: {said}"));
        said += &line;
        if let Some(at) = line.find("/dev/pts/") {
            break line[at..].chars().take_while(|c| !c.is_whitespace()).collect::<String>();
        }
    };
    let csv = dir.join("port.csv");
    let mut monitor = rip()
        .args(["monitor"])
        .arg(&model)
        .args(["--port", &pts, "--duration", "3 s", "--write", "pid.kp=8@1s", "--quiet", "--csv"])
        .arg(&csv)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write as _;
        let mut stdin = monitor.stdin.take().unwrap();
        writeln!(stdin, "set pid.kp 30").unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        writeln!(stdin, "read pid.ki").unwrap();
        // stdin stays open until --duration ends the session.
        std::thread::sleep(std::time::Duration::from_millis(2500));
        drop(stdin);
    }
    let out = monitor.wait_with_output().unwrap();
    drop(emulator);
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "{said}\n{stdout}\n{stderr}");
    assert!(stdout.contains("hello: the firmware of `paper_rip_avr_live`"), "{stdout}");
    assert!(stdout.contains("pid.kp = 8 %/count: acknowledged"), "{stdout}");
    assert!(stdout.contains("pid.ki is 40 %/count/s"), "{stdout}");
    assert!(stderr.contains("not sent: 30 %/count is outside `pid.kp`'s bounds [0, 20]"), "{stderr}");
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert!(csv.lines().count() > 20, "telemetry at 50 Hz for about 3 s: {csv}");
}
