//! A spinner on stderr for long work (`rip build`, `rip verify`, `rip pil`): the stage and the
//! time so far; a counting bar for many runs (`rip sweep`). Hidden when stderr is not a terminal, with `--json`, and with `--quiet`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// The spinner, or nothing.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A spinner that shows itself only on a terminal, and not when `quiet`.
    pub fn new(quiet: bool) -> Self {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new_spinner();
            bar.set_style(ProgressStyle::with_template("{spinner} {elapsed:>3} {msg}").expect("a valid template"));
            // Only runs over about a second need it: the first tick comes late.
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        };
        Progress { bar }
    }

    /// A bar counting `total` runs, shown only on a terminal, and not when `quiet`.
    pub fn counter(quiet: bool, total: u64, what: &str) -> Self {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new(total);
            let template = format!("{{bar:32}} {{pos}}/{{len}} {what} {{elapsed}} (eta {{eta}})");
            bar.set_style(ProgressStyle::with_template(&template).expect("a valid template"));
            bar
        };
        Progress { bar }
    }

    /// Counts `n` more done; callable from any thread.
    pub fn inc(&self, n: usize) {
        self.bar.inc(n as u64);
    }

    /// Names the stage now running.
    pub fn stage(&self, what: impl Into<String>) {
        self.bar.set_message(what.into());
    }

    /// Prints a line on stdout without tearing the spinner.
    pub fn say(&self, line: &str) {
        self.bar.suspend(|| println!("{line}"));
    }

    /// Prints a line on stderr without tearing the spinner.
    pub fn note(&self, line: &str) {
        self.bar.suspend(|| eprintln!("{line}"));
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
