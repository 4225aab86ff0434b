//! Argument definitions.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// rip — an open, textual toolchain for embedded feedback controllers.
///
/// Write the controller, its plant and its scenarios in one TOML model file; rip checks it,
/// simulates it, generates firmware and verifies the generated code against the model.
///
/// Exit codes: 0 success, 1 a requirement or verification failed, 2 invalid model or arguments,
/// 3 a needed external tool is missing.
#[derive(Debug, Parser)]
#[command(name = "rip", version, about, long_about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check a model: syntax, names, units, wiring, algebraic loops, plant and scenarios.
    ///
    /// Reports every problem in the file at once, with file:line:column, the offending text and
    /// a suggested fix. Exits 0 when the model is valid (warnings allowed) and 2 when it is not.
    Check(CheckArgs),
    /// Print the JSON Schema of the model format, for editor completion.
    ///
    /// Save it and point your editor's TOML support at it, for example with Even Better TOML:
    /// `#:schema ./rip-model.schema.json` as the model's first line.
    Schema,
    /// Run the whole flow: check, generate every fitting target, simulate, verify, report.html.
    ///
    /// Checks the model, generates the C core, the Rust crate and the F2812 firmware (each target
    /// whose channels fit), simulates every scenario, verifies the generated code back to back
    /// against the model, and writes a self-contained report.html into the output folder. Exits 0
    /// when everything passes, 1 when a requirement or verification fails, 2 for an invalid model,
    /// 3 when a needed tool (a C compiler) is missing.
    Build(BuildArgs),
    /// Simulate the model's controller against its plant, through its scenarios.
    ///
    /// Runs the reference interpreter (or nothing, with --open-loop) in closed loop with the
    /// Furuta pendulum, motor, bridge and sensors of `[plant]`, prints a table of metrics and the
    /// requirement verdicts. Exits 0 when every requirement holds, 1 when one fails, 2 for an
    /// invalid model or arguments, or a run that blows up.
    Sim(SimArgs),
    /// Linearise the model about upright: A and B, open- and closed-loop poles, design warnings.
    Analyze(AnalyzeArgs),
    /// Run the model over a grid of values × noise seeds: a table, CSV, JSON, plots and a page.
    ///
    /// Every list given with --set is one axis of the grid (the cartesian product of all of them);
    /// each point runs the chosen scenarios once per seed, in parallel. Every point is checked
    /// before anything runs. Writes DIR/runs.json (every run), sweep.json and sweep.csv (median
    /// and spread over the seeds per point and scenario), plots/*.svg and sweep.html. With
    /// --shard K/N only that slice runs and DIR/runs.json holds it; `rip sweep merge` joins the
    /// shards into the same files, byte for byte, as the whole sweep. Exits 0 when the sweep ran
    /// (failing points are results, counted in the output), 2 for an invalid model or arguments.
    Sweep(SweepArgs),
    /// Tune the model's controller gains and write them back into the model file.
    ///
    /// --pid tunes kp, ki and kd of every pid block against the nonlinear simulation (friction,
    /// quantisation, noise, the dead zone and the gate), over the model's scenarios × --seeds,
    /// with its requirements as the objective; the start comes from the linear analysis. --lqr
    /// and --place design on the linearised plant (as `rip analyze` sees it) and map the gain
    /// onto the model's blocks. Before and after are compared on poles, margins and the
    /// simulated scenarios × seeds, on the terminal and in a page, DIR/tune.html with
    /// DIR/tune.json (--out; written with --dry-run too). The gains are written into the file in
    /// place, its comments and layout kept (--dry-run prints them instead); --pid writes only
    /// gains that pass. Exits 0
    /// when the new gains pass every requirement on every seed, 1 when they do not, 2 for an
    /// invalid model or arguments.
    Tune(TuneArgs),
    /// Generate code: the C core, and for a chip its firmware, with trace.json.
    ///
    /// Writes into a temporary folder and renames it into place, so the output folder holds a
    /// complete tree or is left as it was. An existing folder is replaced only if `rip gen` made
    /// it. Targets today: f2812 (core + CCS firmware project), cortex-m4 (mps2-an386 demo board layer),
    /// stm32f4 (STM32F407 Discovery, register level), atmega328p (Arduino Uno), c (portable core), rust (no_std crate).
    Gen(GenArgs),
    /// Verify the generated code back to back against the model (MIL vs SIL-C, SIL-Rust, SIL-firmware).
    ///
    /// Compiles the generated C core, Rust core and F2812 host firmware, feeds each the same sensor
    /// counts as the reference interpreter (every scenario's recorded counts, fault scenarios, seeded
    /// random sequences), prints the deviation table with its derived tolerances and the safety
    /// properties. Exits 0 when all pass, 1 when one fails, 2 for an invalid model, 3 when no C
    /// compiler is installed.
    Verify(VerifyArgs),
    /// Processor in the loop: run the generated controller on an emulated chip against the plant.
    ///
    /// Cross-compiles the core with its PIL main, starts QEMU (cortex-m4 on mps2-an386, stm32f4 on netduinoplus2) or simavr
    /// (atmega328p), runs the scenario in lockstep with the plant over the chip's UART, and
    /// compares every step with SIL (the step program in f32) and MIL (the f64 interpreter).
    /// Exits 0 on a pass, 1 on a deviation, 2 for an invalid model or arguments, 3 when the
    /// cross compiler or emulator is missing (naming the Debian package).
    Pil(PilArgs),
    /// Watch a running firmware over the rip link, and set its live parameters.
    ///
    /// Decodes the telemetry the firmware sends (the model's sensor readings and `log` signals,
    /// at the model's `[target] telemetry` rate) into a live view, records it as CSV and plots it
    /// as SVG at the end. `set NAME VALUE` lines on stdin (and `--write`) change a `tunable`
    /// parameter, checked against the model's unit and bounds before it is sent; the firmware
    /// checks again and acknowledges. With --port it talks to a board over a serial port; with
    /// --pil it runs the firmware on an emulator (QEMU or simavr) against the plant model.
    /// docs/link.md has the frames. Exits 0 when the link held, 1 on a refused write or a frame
    /// that did not decode, 2 for an invalid model or arguments, 3 when a tool is missing.
    Monitor(MonitorArgs),
    /// Move a model to another chip: rename its channels and pins, rescale its ADC counts.
    ///
    /// Writes the model translated for --to, its comments and layout kept: channels and pins the
    /// new chip lacks take its names (the same ADC position, the default bridge pins), `bits`
    /// becomes the new chip's resolution, and every value in ADC counts (setpoints, gate limits,
    /// saturation limits, fault counts) is multiplied by 2^(new bits − old bits), every gain per
    /// count divided by it; the plant's potentiometer is powered from the ADC reference, so its
    /// volts scale with the reference. Prints a unified diff, checks the result and writes
    /// nothing if it does not check. Exits 0 when written, 2 for an invalid model, arguments or
    /// result, or an existing --out without --force.
    Port(PortArgs),
}

/// `rip port`.
#[derive(Debug, Args)]
pub struct PortArgs {
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// The chip to port to: f2812, cortex-m4 or atmega328p.
    #[arg(long, value_name = "TARGET")]
    pub to: String,
    /// The translated model [default: MODEL's name with `-<TARGET>` before `.toml`, beside it].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the diff only; write nothing.
    #[arg(long)]
    pub dry_run: bool,
}

/// `rip verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    #[command(flatten)]
    pub variants: VariantArgs,
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Print one JSON object on stdout: {"verdicts": {"behaviour", "equivalence", "safety"} (each
    /// {"status": "pass"|"fail"|"not_checked", "reason", "failed", "not_checked"}), "model", "pairs",
    /// "safety", "closed_loop", "pil", "skipped", …}; every key is in docs/verdicts.md.
    #[arg(long)]
    pub json: bool,
    /// Skip processor-in-the-loop runs (by default they run on every emulated chip whose channels
    /// fit the model and whose tools are installed).
    #[arg(long)]
    pub no_pil: bool,
    /// No progress display (it shows on a terminal's stderr for long runs, never with --json).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `rip check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Print one JSON object on stdout instead of rendered diagnostics:
    /// {"ok", "file", "errors", "warnings", "diagnostics": [{"severity", "code", "message", "line", "column", "help", …}]}.
    #[arg(long)]
    pub json: bool,
}

/// `rip build`.
#[derive(Debug, Args)]
pub struct BuildArgs {
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output folder [default: out/<model name>]. It is replaced whole, at once, when the build
    /// ends; an existing folder rip did not make is refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the output folder even if rip did not make it.
    #[arg(long)]
    pub force: bool,
    /// Skip processor-in-the-loop runs (by default they run on every emulated chip whose channels
    /// fit the model and whose tools are installed).
    #[arg(long)]
    pub no_pil: bool,
    /// Also run every scenario on N plant variants of `[plant.tolerance]`: the behaviour verdict
    /// and the report (a "Plant variants" section, variants.json and variants.svg) include them.
    #[command(flatten)]
    pub variants: VariantArgs,
    /// No progress display (it shows on a terminal's stderr for long runs, never with --json).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `rip sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    #[command(flatten)]
    pub variants: VariantArgs,
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Run only this scenario [default: every scenario of the model, in parallel].
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
    /// Run with the motor unpowered (both direction pins low): the plant alone.
    #[arg(long)]
    pub open_loop: bool,
    /// Start from this tilt instead of the scenario's, with a unit ("1 deg", "0.02 rad").
    #[arg(long, value_name = "ANGLE", allow_hyphen_values = true)]
    pub initial_tilt: Option<String>,
    /// Simulate for this long instead of the scenario's duration, with a unit ("5 s", "2 min").
    #[arg(long, value_name = "T")]
    pub duration: Option<String>,
    /// Seed the sensor noise of every scenario run with N instead of the scenario's `seed`.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Allow a run over 24 h of simulated time or over 1e8 plant steps, and replace an --out
    /// folder rip did not make.
    #[arg(long)]
    pub force: bool,
    /// Write trace.csv (one row per control period) and sim.svg (the plot) into DIR; with several
    /// scenarios, into DIR/<scenario>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout: for one scenario {"scenario", "metrics": {…},
    /// "requirements": […], "behaviour": verdict, …}; for several {"model", "behaviour",
    /// "scenarios": [those objects]} (docs/verdicts.md).
    #[arg(long)]
    pub json: bool,
}

/// `rip analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Print one JSON object on stdout: {"model", "period_s", "state", "A", "B" (row-major),
    /// "jacobian_check", "open_loop_poles", "closed_loop" {"poles", "spectral_radius", "verdict", …},
    /// "sign_check" {"reversed", …}, "gain_advice" [{"block", "gain", "direction", "advice", …}],
    /// "sign_conventions" {…}, "warnings": [{"code", "block", "message"}]} (with --plots, also
    /// "plots": {"dir", "files", "missing"}).
    #[arg(long)]
    pub json: bool,
    /// Also write the Bode, Nyquist and pole plots as SVG files into DIR (bode.svg, nyquist.svg,
    /// poles.svg). DIR is replaced whole; an existing folder rip did not make is refused unless
    /// --force.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Replace the --plots folder even if rip did not make it.
    #[arg(long, requires = "plots")]
    pub force: bool,
}

/// `rip pil`.
#[derive(Debug, Args)]
pub struct PilArgs {
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// The emulated chip: cortex-m4, stm32f4 or atmega328p.
    #[arg(long, value_name = "TARGET")]
    pub target: String,
    /// The core to run: `c` (the generated C) or `rust` (the generated `no_std` crate, built for
    /// the chip and called by the same PIL main; the C core runs too, as the reference that
    /// every step must match bit for bit).
    #[arg(long, value_name = "LANG", value_parser = ["c", "rust"], default_value = "c")]
    pub lang: String,
    /// The scenario to run [default: the model's first].
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
    /// Run only this long instead of the scenario's duration, with a unit ("2 s").
    #[arg(long, value_name = "T")]
    pub duration: Option<String>,
    /// Build folder [default: out/<model name>/pil-<target>], replaced whole.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the --out folder even if rip did not make it.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object on stdout: {"verdicts", "target", "scenario", "steps", "cycles_per_step":
    /// {"min","median","max"}, "cycles_meaning", "clock_hz", "period_share": {"median","max"},
    /// "metrics", "requirements", "text_bytes", "data_bytes", "bss_bytes" (the core), "stack_bytes",
    /// "image", "wall_seconds", "max_dev": {"sil": {…}, "mil": {…}}} (docs/verdicts.md).
    #[arg(long)]
    pub json: bool,
    /// No progress display (it shows on a terminal's stderr for long runs, never with --json).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `rip monitor`.
#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("link").required(true).args(["port", "pil"]))]
pub struct MonitorArgs {
    /// The model file the firmware was generated from.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// The serial port of the board (/dev/ttyUSB0, /dev/ttyACM0).
    #[arg(long, value_name = "DEV")]
    pub port: Option<PathBuf>,
    /// Baud rate [default: the model's `[target] baud`].
    #[arg(long, value_name = "N", requires = "port")]
    pub baud: Option<u32>,
    /// Run the firmware on an emulator instead: cortex-m4 (QEMU mps2-an386), stm32f4 (QEMU
    /// netduinoplus2) or atmega328p (simavr)
    /// [default: the model's target].
    #[arg(long, value_name = "TARGET", num_args = 0..=1, default_missing_value = "")]
    pub pil: Option<String>,
    /// The scenario the plant runs under --pil [default: the model's first].
    #[arg(long, value_name = "NAME", requires = "pil")]
    pub scenario: Option<String>,
    /// Stop after this long, with a unit ("10 s") [--pil: the scenario's duration; --port: until
    /// `quit` or the end of stdin].
    #[arg(long, value_name = "T")]
    pub duration: Option<String>,
    /// Write a live parameter at a time: `pid.kp=2` (at the start) or `pid.kp=2@5s`, before the
    /// session's end; a unit may follow the value (`pid.kp=5 %/deg`, converted to the
    /// parameter's). Under --port it goes out only once the firmware has answered identify as this
    /// model's (docs/link.md). Repeatable. (`--set` changes the model file's values before anything
    /// is built.)
    #[arg(long = "write", value_name = "NAME=VALUE[@T]")]
    pub writes: Vec<String>,
    /// Write the telemetry as CSV here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write a plot of the telemetry (SVG) here.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Build folder under --pil [default: out/<model name>/monitor-<target>].
    #[arg(long, value_name = "DIR", requires = "pil")]
    pub out: Option<PathBuf>,
    /// Replace --csv and --plot files that exist, and an --out folder rip did not make.
    #[arg(long)]
    pub force: bool,
    /// Only the events (hello, acknowledgements, refusals) and the summary; no live view.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `rip gen`.
#[derive(Debug, Args)]
pub struct GenArgs {
    /// The model file.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Target: f2812, cortex-m4, stm32f4, atmega328p, c or rust [default: the model's `[target] name`].
    #[arg(long, value_name = "TARGET")]
    pub target: Option<String>,
    /// Output folder [default: out/<model name>/<target>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also print the fixed-point formats (`numeric = "fixed"`): per signal and state its block,
    /// proven range, Q format, resolution and worst-case quantisation error per step.
    #[arg(long)]
    pub explain_fixed: bool,
}

/// `--set`, shared by every command that reads a model.
#[derive(Debug, Args, Default, Clone)]
pub struct Overrides {
    /// Change one value of the model for this run, without editing the file: BLOCK.PARAM=VALUE
    /// (`pid.ki=10`), scenario.NAME.KEY=VALUE (`scenario.tap.duration=20 s`) or a table's key
    /// (`model.period=5 ms`, `plant.motor.torque_constant=0.45 N m/A`), in the model file's
    /// units and with the same checks. Repeatable.
    #[arg(long = "set", value_name = "TARGET=VALUE")]
    pub set: Vec<String>,
}

/// `rip sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(flatten)]
    pub variants: VariantArgs,
    /// Join shards instead of running.
    #[command(subcommand)]
    pub merge: Option<SweepCommand>,
    /// The model file.
    #[arg(required = true)]
    pub model: Option<PathBuf>,
    /// A value, or a list of values (one axis of the grid): TARGET=V1,V2,… as for `rip sim --set`
    /// (`pid.ki=1,10,100,1000`, `"model.period=5 ms,10 ms"`). Repeatable.
    #[arg(long = "set", value_name = "TARGET=VALUES")]
    pub set: Vec<String>,
    /// Noise seeds of every point: `1..20` (both ends), `1,5,9` or `7` [default: each scenario's
    /// own seed].
    #[arg(long, value_name = "SEEDS")]
    pub seeds: Option<String>,
    /// Run only this scenario [default: every scenario of the model].
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
    /// Run only slice K of N (round robin over the runs), for a job array or a CI matrix.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output folder [default: out/<model name>/sweep, or sweep-K-of-N for a shard].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the output folder even if rip did not make it.
    #[arg(long)]
    pub force: bool,
    /// Continue an interrupted sweep: keep the runs it finished (in `.OUT.rip-partial.jsonl` beside
    /// the output folder) and run the rest.
    #[arg(long)]
    pub resume: bool,
    /// Print one JSON object on stdout: {"ok", "out", "sweep": {"model", "file", "text_sha256",
    /// "axes": [{"target", "values"}], "seeds", "scenarios", "runs"}, "rows": [{"point", "values",
    /// "scenario", "runs", "metrics": {key: {"median", "min", "max", "count"}}, "requirements",
    /// "behaviour": {"pass", "fail", "not_checked"}}]} (a shard: "records" instead of "rows").
    #[arg(long)]
    pub json: bool,
    /// No progress bar (it shows on a terminal's stderr, never with --json).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `rip sweep merge`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Join the shards of one sweep (each DIR written by `rip sweep --shard K/N`) into the outputs
    /// of the whole sweep, byte for byte.
    Merge(MergeArgs),
}

/// `rip sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' output folders, all N of them, in any order.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: PathBuf,
    /// Replace the output folder even if rip did not make it.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object on stdout, as `rip sweep --json`.
    #[arg(long)]
    pub json: bool,
}

/// `rip tune`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("method").required(true).args(["pid", "lqr", "place"])))]
pub struct TuneArgs {
    /// The model file; the tuned gains are written back into it.
    pub model: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Tune the gains of the model's pid blocks against the nonlinear simulation.
    #[arg(long, group = "method")]
    pub pid: bool,
    /// Design a linear-quadratic regulator: Q the diagonal weights of [arm angle, arm rate, tilt,
    /// tilt rate] (SI: rad, rad/s), R the weight of the motor voltage (per V²), for example
    /// `--lqr 1,0.1,100,1 0.1`; mapped onto the model's state_feedback block or PD–PD cascade.
    #[arg(long, group = "method", num_args = 2, value_names = ["Q", "R"], allow_hyphen_values = true)]
    pub lqr: Option<Vec<String>>,
    /// Place the closed-loop poles of the plant's four states: z (or s with --continuous),
    /// complex as a±bi, for example `--place 0.95,0.9,0.85+0.05i,0.85-0.05i`.
    #[arg(long, group = "method", value_name = "POLES", allow_hyphen_values = true)]
    pub place: Option<String>,
    /// Design --lqr or --place on the continuous plant (s) instead of its zero-order-hold
    /// discretisation at the model's period (z).
    #[arg(long)]
    pub continuous: bool,
    /// Noise seeds each candidate runs every scenario with: `1..20`, `1,5,9` [default: 1..20].
    #[arg(long, value_name = "SEEDS", default_value = "1..20")]
    pub seeds: String,
    /// Tune on this scenario only [default: every scenario with requirements].
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
    /// At most this many closed-loop evaluations (each runs every scenario × seed).
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub max_evals: usize,
    /// Tune over N plant variants too: every evaluation runs every scenario on the nominal plant
    /// (once per seed) and on each variant (variant i on seed i mod the number of seeds); the file
    /// is written only if every one of those runs passes.
    #[command(flatten)]
    pub variants: VariantArgs,
    /// Least phase margin of the realised loop, degrees [default: the model's `[design]`, else 30].
    #[arg(long, value_name = "DEG")]
    pub min_phase_margin: Option<f64>,
    /// Least gain margin, dB, upwards and (open loop unstable) downwards [default: `[design]`, else 6].
    #[arg(long, value_name = "DB")]
    pub min_gain_margin: Option<f64>,
    /// Least delay margin, control periods [default: `[design]`, else 1].
    #[arg(long, value_name = "SAMPLES")]
    pub min_delay_margin: Option<f64>,
    /// Write the tuned model to FILE instead of replacing the model file (which is then left as it
    /// is, and no MODEL.toml.bak is made).
    #[arg(long, value_name = "FILE")]
    pub write_to: Option<PathBuf>,
    /// Print the tuned gains as TOML instead of writing them into the model file (the report
    /// page is still written).
    #[arg(long)]
    pub dry_run: bool,
    /// Output folder of the report page, tune.html, and tune.json (the object --json prints)
    /// [default: out/<model name>/tune]. It is replaced whole; an existing folder rip did not
    /// make is refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the output folder even if rip did not make it.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object on stdout (tune.json holds the same): {"ok", "generator", "file",
    /// "model", "method", "inputs", "written", "dry_run", "passed", "evaluations", "seeds", "variants",
    /// "scenarios", "overrides", "gains": [{"block", "param", "before", "after"}], "notes",
    /// "before" and "after": {"cost", "runs", "passed", "failed", "scenarios": [{"name",
    /// "min_upright_time_s", "max_tilt_rad"}], "moving_radius", "phase_margin_deg", "gain_margin",
    /// "closed_loop": {"verdict", "spectral_radius", "moving_radius", "poles": [[re, im]]},
    /// "closed_loop_missing", "margins" (as `rip analyze --json`'s, without "loop"), "rows": per
    /// scenario, as `rip sweep --json`'s rows, with "why"}, "snippet"}.
    #[arg(long)]
    pub json: bool,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `--variants N [--variant-seed S]`: plant variants from `[plant.tolerance]`.
#[derive(Debug, Clone, clap::Args)]
pub struct VariantArgs {
    /// Run every scenario on N plant variants drawn from the model's `[plant.tolerance]` (a Latin
    /// hypercube); the behaviour verdict reports passed/total and the 95 % lower bound on the
    /// pass rate (docs/verdicts.md).
    #[arg(long, value_name = "N")]
    pub variants: Option<usize>,
    /// The seed of the variants' draw: the same seed, the same plants, on every machine.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub variant_seed: u64,
}
