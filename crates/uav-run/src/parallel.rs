//! Independent jobs on several threads, results in job order.
//!
//! Each job is a whole training run with its own seeded generators, so the threads share
//! nothing and a run's bytes do not depend on how many run beside it.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads to use by default: one per core.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Runs `work(i, &jobs[i])` for every job on `threads` threads; returns the results in job
/// order. `done(i, &result)` is called as each finishes (from the worker's thread, one at a
/// time).
pub fn run<J: Sync, R: Send>(
    jobs: &[J],
    threads: usize,
    work: impl Fn(usize, &J) -> R + Sync,
    done: impl Fn(usize, &R) + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    let report = Mutex::new(());
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, jobs.len().max(1)) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= jobs.len() {
                        break;
                    }
                    let r = work(i, &jobs[i]);
                    {
                        let _guard = report.lock().unwrap_or_else(|p| p.into_inner());
                        done(i, &r);
                    }
                    results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
                }
            });
        }
    });
    results.into_inner().unwrap_or_else(|p| p.into_inner()).into_iter().map(|r| r.expect("every job ran")).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_keep_job_order_whatever_the_threads() {
        let jobs: Vec<u64> = (0..20).collect();
        for threads in [1, 2, 7] {
            let out = super::run(&jobs, threads, |_, &j| j * j, |_, _| {});
            assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
        }
    }
}
