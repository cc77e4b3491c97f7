//! How long work tells its caller how far it is, without choosing how that is shown.
//!
//! The machinery reports through a [`Reporter`]: it opens a [`Counter`] for each piece of
//! work with a known size (a training's steps or episodes, an evaluation's episodes, the
//! runs of a reproduction) and moves it with a short message (rate, recent return, ETA are
//! the counter's to show). Front ends choose the display: the command line draws bars on a
//! terminal; [`Lines`] prints one plain line per tenth of the work, without control
//! characters, for logs, CI and Python; [`Silent`] shows nothing.
//!
//! A reporter is shared by the threads of a grid of runs, each of which opens its own
//! counter (with a label naming the run), so implementations are `Send + Sync`.

use std::sync::{Arc, Mutex};
use std::time::Instant;

/// What a counter counts.
#[derive(Debug, Clone, PartialEq)]
pub struct CounterSpec {
    /// Names the work among others (`td3 seed 3`); empty for the only work in progress.
    pub label: String,
    /// Items in all.
    pub total: u64,
    /// What an item is, plural (`steps`, `episodes`, `runs`).
    pub unit: &'static str,
    /// Items already done (a resumed run starts past zero).
    pub position: u64,
}

/// One piece of work in progress.
pub trait Counter: Send {
    /// `position` items are done; `message` says how it goes (`1200 steps/s, recent return -150.2`).
    fn update(&mut self, position: u64, message: &str);
    /// A line to show once, above or among the counters (an evaluation's result).
    fn note(&mut self, line: &str);
    /// The work is over; the display of this counter goes.
    fn finish(&mut self);
}

/// Where work reports its progress.
pub trait Reporter: Send + Sync + std::fmt::Debug {
    /// Opens a counter.
    fn counter(&self, spec: CounterSpec) -> Box<dyn Counter>;
    /// A line for the user, outside any counter (a stage that starts, a run that was reused).
    fn note(&self, line: &str);
}

/// Shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

struct SilentCounter;

impl Counter for SilentCounter {
    fn update(&mut self, _: u64, _: &str) {}
    fn note(&mut self, _: &str) {}
    fn finish(&mut self) {}
}

impl Reporter for Silent {
    fn counter(&self, _: CounterSpec) -> Box<dyn Counter> {
        Box::new(SilentCounter)
    }
    fn note(&self, _: &str) {}
}

/// Plain lines on standard error: one per tenth of each counter's work and one per note,
/// no control characters.
#[derive(Debug, Clone, Default)]
pub struct Lines {
    // One line at a time when several runs report from their threads.
    out: Arc<Mutex<()>>,
}

impl Lines {
    /// A reporter of plain lines.
    pub fn new() -> Self {
        Self::default()
    }

    fn print(&self, line: &str) {
        let _guard = self.out.lock().unwrap_or_else(|p| p.into_inner());
        eprintln!("{line}");
    }
}

struct LineCounter {
    lines: Lines,
    spec: CounterSpec,
    next: u64,
    start: u64,
    t0: Instant,
}

impl Counter for LineCounter {
    fn update(&mut self, position: u64, message: &str) {
        if position < self.next && position < self.spec.total {
            return;
        }
        let tenth = self.spec.total.div_ceil(10).max(1);
        self.next = (position / tenth + 1) * tenth;
        let elapsed = self.t0.elapsed().as_secs_f64();
        let done = position.saturating_sub(self.start).max(1) as f64;
        let eta = elapsed / done * self.spec.total.saturating_sub(position) as f64;
        let label = if self.spec.label.is_empty() { String::new() } else { format!("{}: ", self.spec.label) };
        self.lines.print(&format!(
            "{label}{position}/{} {} ({:.0}%), {elapsed:.1} s elapsed, ETA {eta:.0} s{}{message}",
            self.spec.total,
            self.spec.unit,
            100.0 * position as f64 / self.spec.total.max(1) as f64,
            if message.is_empty() { "" } else { ", " },
        ));
    }

    fn note(&mut self, line: &str) {
        self.lines.print(line);
    }

    fn finish(&mut self) {}
}

impl Reporter for Lines {
    fn counter(&self, spec: CounterSpec) -> Box<dyn Counter> {
        let tenth = spec.total.div_ceil(10).max(1);
        Box::new(LineCounter {
            lines: self.clone(),
            next: (spec.position / tenth + 1) * tenth,
            start: spec.position,
            spec,
            t0: Instant::now(),
        })
    }

    fn note(&self, line: &str) {
        self.print(line);
    }
}

/// The reporter a caller passes down: shared, cheap to clone.
pub type Progress = Arc<dyn Reporter>;

/// A reporter that shows nothing, as a [`Progress`].
pub fn silent() -> Progress {
    Arc::new(Silent)
}

/// A reporter of plain lines, as a [`Progress`].
pub fn lines() -> Progress {
    Arc::new(Lines::new())
}

/// A counter moved one item at a time (episodes of an evaluation, trials of a landing
/// test); nothing is shown for a single item.
pub struct Items {
    counter: Box<dyn Counter>,
    done: u64,
}

impl std::fmt::Debug for Items {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Items").field("done", &self.done).finish()
    }
}

impl Items {
    /// A counter of `total` items called `unit` (plural).
    pub fn new(progress: &Progress, total: u64, unit: &'static str) -> Self {
        let spec = CounterSpec { label: String::new(), total, unit, position: 0 };
        let counter = if total > 1 { progress.counter(spec) } else { Silent.counter(spec) };
        Self { counter, done: 0 }
    }

    /// One more item is done; `message` is its figure (`return -150.2`).
    pub fn inc(&mut self, message: &str) {
        self.done += 1;
        self.counter.update(self.done, message);
    }

    /// The work is over.
    pub fn finish(&mut self) {
        self.counter.finish();
    }
}

/// The display of a grid of runs (a reproduction, a sweep): a counter of finished runs,
/// below the labelled counters each run opens for itself, and one line per finished run.
pub struct Runs {
    progress: Progress,
    overall: Mutex<(Box<dyn Counter>, u64)>,
}

impl std::fmt::Debug for Runs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runs").finish_non_exhaustive()
    }
}

impl Runs {
    /// A display of `runs` runs.
    pub fn new(progress: &Progress, runs: usize) -> Self {
        let overall =
            progress.counter(CounterSpec { label: String::new(), total: runs as u64, unit: "runs", position: 0 });
        Self { progress: progress.clone(), overall: Mutex::new((overall, 0)) }
    }

    /// Where each run reports.
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// A run finished; `line` says how.
    pub fn done(&self, line: &str) {
        let mut o = self.overall.lock().unwrap_or_else(|p| p.into_inner());
        o.1 += 1;
        let n = o.1;
        o.0.note(line);
        o.0.update(n, "");
    }

    /// The display goes.
    pub fn finish(&self) {
        self.overall.lock().unwrap_or_else(|p| p.into_inner()).0.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Default)]
    struct Record(Mutex<Vec<String>>);

    struct RecordCounter(Arc<Record>);

    impl Counter for RecordCounter {
        fn update(&mut self, position: u64, message: &str) {
            self.0.0.lock().unwrap().push(format!("{position} {message}"));
        }
        fn note(&mut self, line: &str) {
            self.0.0.lock().unwrap().push(line.to_string());
        }
        fn finish(&mut self) {}
    }

    #[derive(Debug, Default)]
    struct Recorder(Arc<Record>);

    impl Reporter for Recorder {
        fn counter(&self, _: CounterSpec) -> Box<dyn Counter> {
            Box::new(RecordCounter(self.0.clone()))
        }
        fn note(&self, line: &str) {
            self.0.0.lock().unwrap().push(line.to_string());
        }
    }

    #[test]
    fn a_reporter_is_an_object_shared_across_threads() {
        let r = Arc::new(Recorder::default());
        let p: Progress = r.clone();
        std::thread::scope(|s| {
            for i in 0..3 {
                let p = p.clone();
                s.spawn(move || {
                    let mut c =
                        p.counter(CounterSpec { label: format!("run {i}"), total: 2, unit: "steps", position: 0 });
                    c.update(1, "half");
                    c.finish();
                });
            }
        });
        p.note("done");
        let lines = r.0.0.lock().unwrap().clone();
        assert_eq!(lines.iter().filter(|l| *l == "1 half").count(), 3);
        assert_eq!(lines.last().map(String::as_str), Some("done"));
    }
}
