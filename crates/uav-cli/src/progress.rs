//! Progress on a terminal: live bars drawn with indicatif. Off a terminal the command
//! prints the plain lines of [`uav_run::progress::Lines`] instead, so logs and CI output
//! carry no control characters.
//!
//! Counters with a label (the runs of a reproduction or a sweep) are live bars above the
//! bar of the runs themselves; an unlabelled counter is a bar of its own.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use uav_run::progress::{Counter, CounterSpec, Lines, Progress, Reporter, silent};

/// The reporter for this process's standard error: bars on a terminal, plain lines
/// elsewhere, nothing when `quiet`.
pub fn for_stderr(quiet: bool) -> Progress {
    if quiet {
        silent()
    } else if std::io::stderr().is_terminal() {
        Arc::new(Bars::default())
    } else {
        Arc::new(Lines::new())
    }
}

/// Bars on a terminal.
#[derive(Debug, Default)]
struct Bars {
    multi: MultiProgress,
    /// The bar counting the runs of a grid, which the runs' own bars stay above.
    runs: Mutex<Option<ProgressBar>>,
}

struct Bar {
    bar: ProgressBar,
}

impl Counter for Bar {
    fn update(&mut self, position: u64, message: &str) {
        self.bar.set_position(position);
        self.bar.set_message(message.to_string());
    }

    fn note(&mut self, line: &str) {
        self.bar.println(line);
    }

    fn finish(&mut self) {
        self.bar.finish_and_clear();
    }
}

impl Reporter for Bars {
    fn counter(&self, spec: CounterSpec) -> Box<dyn Counter> {
        let bar = ProgressBar::new(spec.total);
        let head = if spec.label.is_empty() { "{bar:30}" } else { "{prefix:24} {bar:24}" };
        let template = format!("{head} {{pos}}/{{len}} {}  {{msg}}  ETA {{eta}}", spec.unit);
        bar.set_style(ProgressStyle::with_template(&template).expect("a valid template"));
        bar.set_prefix(spec.label.clone());
        bar.set_position(spec.position);
        let mut runs = self.runs.lock().unwrap_or_else(|p| p.into_inner());
        let bar = match runs.as_ref().filter(|r| !r.is_finished()) {
            Some(overall) => self.multi.insert_before(overall, bar),
            None => self.multi.add(bar),
        };
        if spec.unit == "runs" {
            *runs = Some(bar.clone());
        }
        Box::new(Bar { bar })
    }

    fn note(&self, line: &str) {
        let _ = self.multi.println(line);
    }
}
