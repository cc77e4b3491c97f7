//! Progress of a command that works through a known number of items (evaluation episodes,
//! the runs of a reproduction or a sweep): a bar with rate, ETA and the last item's figure
//! on a terminal; elsewhere one plain line per tenth of the work, without control
//! characters, so logs and CI output stay readable.

use std::io::IsTerminal;
use std::time::Instant;

/// One progress display.
#[derive(Debug)]
pub struct Bar {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    unit: &'static str,
    total: u64,
    done: u64,
    next_line: u64,
    t0: Instant,
}

impl Bar {
    /// A display of `total` items called `unit` (plural), shown when `enabled` and
    /// `total` is more than one item.
    pub fn new(total: u64, unit: &'static str, enabled: bool) -> Self {
        let enabled = enabled && total > 1;
        let tty = std::io::stderr().is_terminal();
        let bar = (enabled && tty).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            let template = format!("{{bar:30}} {{pos}}/{{len}} {unit}  {{per_sec}}  ETA {{eta}}  {{msg}}");
            bar.set_style(indicatif::ProgressStyle::with_template(&template).expect("valid template"));
            bar
        });
        Self {
            bar,
            plain: enabled && !tty,
            unit,
            total,
            done: 0,
            next_line: total.div_ceil(10).max(1),
            t0: Instant::now(),
        }
    }

    /// One more item is done; `msg` is its figure (e.g. `return -150.2`).
    pub fn inc(&mut self, msg: impl AsRef<str>) {
        self.done += 1;
        if let Some(bar) = &self.bar {
            bar.set_message(msg.as_ref().to_string());
            bar.inc(1);
        } else if self.plain && (self.done >= self.next_line || self.done == self.total) {
            let elapsed = self.t0.elapsed().as_secs_f64();
            let eta = elapsed / self.done as f64 * (self.total - self.done.min(self.total)) as f64;
            eprintln!(
                "{}/{} {} ({:.0}%), {:.1} s elapsed, ETA {:.0} s, last: {}",
                self.done,
                self.total,
                self.unit,
                100.0 * self.done as f64 / self.total.max(1) as f64,
                elapsed,
                eta,
                msg.as_ref()
            );
            self.next_line += self.total.div_ceil(10).max(1);
        }
    }

    /// Prints a line above the bar (or as a plain line).
    pub fn println(&self, line: impl AsRef<str>) {
        match &self.bar {
            Some(bar) => bar.println(line.as_ref()),
            None => eprintln!("{}", line.as_ref()),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The display of a command that trains several runs at once (a reproduction, a sweep):
/// on a terminal, one live bar per run in progress (episodes or steps, steps/s, recent
/// return and success, ETA) above an overall bar of finished runs; elsewhere, one line per
/// finished run.
#[derive(Debug)]
pub struct RunBars {
    enabled: bool,
    multi: Option<indicatif::MultiProgress>,
    overall: Option<indicatif::ProgressBar>,
    live: std::sync::Mutex<std::collections::BTreeMap<usize, indicatif::ProgressBar>>,
}

impl RunBars {
    /// A display for `runs` runs; nothing at all unless `enabled`.
    pub fn new(runs: usize, enabled: bool) -> Self {
        let live = Default::default();
        if !(enabled && std::io::stderr().is_terminal()) {
            return Self { enabled, multi: None, overall: None, live };
        }
        let multi = indicatif::MultiProgress::new();
        let overall = multi.add(indicatif::ProgressBar::new(runs as u64));
        overall.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} runs  elapsed {elapsed}  ETA {eta}")
                .expect("valid template"),
        );
        Self { enabled, multi: Some(multi), overall: Some(overall), live }
    }

    /// A bar for job `job`, labelled `label`, that its training drives (see
    /// `run::TrainOptions::bar`); `None` when there is no live display.
    pub fn run_bar(&self, job: usize, label: &str) -> Option<indicatif::ProgressBar> {
        let multi = self.multi.as_ref()?;
        let bar = multi.insert_before(self.overall.as_ref()?, indicatif::ProgressBar::new(0));
        bar.set_prefix(label.to_string());
        self.live.lock().unwrap_or_else(|p| p.into_inner()).insert(job, bar.clone());
        Some(bar)
    }

    /// Job `job` finished: its bar goes, the overall bar moves, and `line` is printed.
    pub fn done(&self, job: usize, line: &str) {
        if !self.enabled {
            return;
        }
        if let Some(b) = self.live.lock().unwrap_or_else(|p| p.into_inner()).remove(&job) {
            b.finish_and_clear();
            if let Some(m) = &self.multi {
                m.remove(&b);
            }
        }
        match (&self.multi, &self.overall) {
            (Some(m), Some(o)) => {
                let _ = m.println(line);
                o.inc(1);
            }
            _ => eprintln!("{line}"),
        }
    }

    /// Removes the display.
    pub fn finish(&self) {
        if let Some(o) = &self.overall {
            o.finish_and_clear();
        }
    }
}
