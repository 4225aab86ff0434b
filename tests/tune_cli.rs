//! `rip tune` end to end: `--pid` turns a mistuned model into one that passes, writing only its
//! gains back (comments and layout kept); `--lqr` reproduces the example's documented design;
//! `--dry-run` writes nothing; a search that finds nothing leaves the file alone and exits 1;
//! bad arguments exit 2.

#[path = "common/cli.rs"]
mod cli;

use cli::{edited_example, rip, stderr};

use serde_json::Value;

/// The lines of `a` and `b` that differ.
fn changed(a: &str, b: &str) -> Vec<usize> {
    assert_eq!(a.lines().count(), b.lines().count(), "no line added or removed");
    a.lines().zip(b.lines()).enumerate().filter(|(_, (x, y))| x != y).map(|(i, _)| i + 1).collect()
}

#[test]
fn pid_tuning_makes_a_mistuned_model_pass_and_writes_only_its_gains() {
    let file = edited_example("paper-rip-tuned.toml", "kp = 1, ki = 10, kd = 0.05,", "kp = 0.2, ki = 0.5, kd = 0.005,");
    let f = file.to_str().unwrap();
    let sim = |f: &str| rip(&["sim", f, "--scenario", "tap", "--seed", "2", "--json"]);
    assert_eq!(sim(f).status.code(), Some(1), "the mistuned copy fails `tap`");
    let before = std::fs::read_to_string(&file).unwrap();
    let out = rip(&["tune", f, "--pid", "--scenario", "tap", "--seeds", "1..3", "--quiet", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["written"].as_bool(), v["passed"].as_bool()), (Some(true), Some(true)), "{v}");
    assert_eq!(v["after"]["passed"], 3);
    let after = std::fs::read_to_string(&file).unwrap();
    assert_eq!(changed(&before, &after), [39], "only the pid line changes");
    let line = after.lines().nth(38).unwrap();
    assert!(
        line.ends_with(
            "# log: recorded in simulation (CSV log_pid, a plot in the report); generated code is unchanged"
        )
    );
    for g in v["gains"].as_array().unwrap() {
        let (param, value) = (g["param"].as_str().unwrap(), g["after"][0].as_f64().unwrap());
        assert!(line.contains(&format!("{param} = {value},")), "{param} = {value} in {line}");
    }
    for seed in ["1", "2", "3"] {
        let out = rip(&["sim", f, "--scenario", "tap", "--seed", seed]);
        assert_eq!(out.status.code(), Some(0), "seed {seed}: the tuned file passes");
    }
    let _ = std::fs::remove_dir_all(file.parent().unwrap());
}

#[test]
fn lqr_gives_the_examples_documented_design_and_dry_run_writes_nothing() {
    // The example's comment: Q = diag(1000, 10, 1e4, 10), R = 1 per V², K = [7.9, 1.0, −1.12, −0.55].
    let file =
        edited_example("state-feedback.toml", "gains = [7.9, 1.0, -1.12, -0.55]", "gains = [1.0, 0.1, -0.1, -0.1]");
    let f = file.to_str().unwrap();
    let before = std::fs::read_to_string(&file).unwrap();
    let dry = rip(&["tune", f, "--lqr", "1000,10,1e4,10", "1", "--seeds", "1", "--dry-run"]);
    assert_eq!(dry.status.code(), Some(0), "{}", stderr(&dry));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), before, "--dry-run writes nothing");
    let text = String::from_utf8_lossy(&dry.stdout);
    assert!(text.contains("gains = [7.914, 1.005, -1.117, -0.5474]"), "{text}");
    let out = rip(&["tune", f, "--lqr", "1000,10,1e4,10", "1", "--seeds", "1", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let after = std::fs::read_to_string(&file).unwrap();
    assert_eq!(changed(&before, &after), [31]);
    assert!(after.contains("gains = [7.914, 1.005, -1.117, -0.5474], description"), "{after}");
    let _ = std::fs::remove_dir_all(file.parent().unwrap());
}

#[test]
fn a_search_that_finds_nothing_leaves_the_file_alone() {
    // A motor a hundred times too weak: no PID gains can hold the rod.
    let file =
        edited_example("paper-rip-tuned.toml", "torque_constant = \"0.5 N m/A\"", "torque_constant = \"0.005 N m/A\"");
    let f = file.to_str().unwrap();
    let before = std::fs::read_to_string(&file).unwrap();
    let out = rip(&["tune", f, "--pid", "--scenario", "tap", "--seeds", "1", "--max-evals", "8", "--quiet"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("is left as it was"));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), before);
    let _ = std::fs::remove_dir_all(file.parent().unwrap());
}

#[test]
fn bad_arguments_exit_2_with_the_reason() {
    let cases: &[(&[&str], &str)] = &[
        (&["examples/state-feedback.toml"], "the following required arguments were not provided"),
        (&["examples/state-feedback.toml", "--pid", "--lqr", "1,1,1,1", "1"], "cannot be used with"),
        (&["examples/state-feedback.toml", "--lqr", "1,2", "1"], "Q needs four finite weights"),
        (&["examples/state-feedback.toml", "--lqr", "1,1,1,x", "1"], "--lqr Q: `x` is not a number"),
        (&["examples/state-feedback.toml", "--place", "0.9,0.8+xi"], "is not a pole"),
        (&["examples/paper-rip.toml", "--lqr", "1,1,1,1", "1"], "has an integral term"),
        (&["examples/state-feedback.toml", "--pid"], "has no pid block to tune"),
        (&["examples/paper-rip-tuned.toml", "--pid", "--seeds", "3..1"], "the range is empty"),
        (&["examples/paper-rip-tuned.toml", "--pid", "--scenario", "tapp"], "has no scenario `tapp`"),
        (&["examples/paper-rip-tuned.toml", "--pid", "--set", "pdi.kp=1"], "did you mean `pid`?"),
    ];
    for (args, want) in cases {
        let out = rip(&[&["tune"][..], args].concat());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(want), "{args:?}: {}", stderr(&out));
    }
    let out = rip(&["tune", "examples/paper-rip.toml", "--lqr", "1,1,1,1", "1", "--json"]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["ok"], false);
}
