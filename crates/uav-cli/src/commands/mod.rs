//! One module per subcommand: its arguments and how its result is printed.

pub mod bench;
pub mod eval;
pub mod export;
pub mod plan;
pub mod reproduce;
pub mod sim;
pub mod sweep;
pub mod train;
pub mod view;

use uav_run::RunError;
use uav_run::train::Control;

/// How this process's work reports and stops: bars or plain lines on standard error
/// (nothing when `quiet`), stopped by Ctrl-C, SIGTERM or SIGHUP.
pub fn control(quiet: bool) -> Control {
    Control { progress: crate::progress::for_stderr(quiet), label: String::new(), stop: crate::signals::stop_token() }
}

/// The most seeds a `--seeds` range may list: each is at least one training run.
pub const MAX_SEEDS: u64 = 10_000;

/// `A..B` (B excluded) or `a,b,c`, for the flag `flag`.
pub fn parse_seeds(text: &str, flag: &str) -> Result<Vec<u64>, RunError> {
    let bad = || {
        RunError::usage(format!(
            "invalid value '{text}' for '{flag}' (accepted: a range A..B with A < B and at most {MAX_SEEDS} seeds, or a list like 0,3,7)"
        ))
    };
    if let Some((a, b)) = text.split_once("..") {
        let (a, b): (u64, u64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if a >= b || b - a > MAX_SEEDS {
            return Err(bad());
        }
        return Ok((a..b).collect());
    }
    let seeds: Vec<u64> = text.split(',').map(|s| s.trim().parse().map_err(|_| bad())).collect::<Result<_, _>>()?;
    if seeds.len() as u64 > MAX_SEEDS {
        return Err(bad());
    }
    Ok(seeds)
}

/// `--jobs`: at least one; one per core by default.
pub fn jobs(jobs: Option<usize>) -> Result<usize, RunError> {
    match jobs {
        Some(0) => Err(RunError::usage("invalid value '0' for '--jobs' (accepted: an integer >= 1)")),
        Some(n) => Ok(n),
        None => Ok(uav_run::parallel::default_jobs()),
    }
}

/// The registry's tasks and groups, for the `--help` of the commands that take one.
pub fn task_names() -> String {
    let tasks: Vec<&str> = uav_rl::tasks::registry::TASKS.iter().map(|t| t.name).collect();
    let groups: Vec<String> = uav_rl::tasks::registry::GROUPS
        .iter()
        .map(|g| format!("{} ({})", g.name, g.members.iter().map(|(_, t)| *t).collect::<Vec<_>>().join(" + ")))
        .collect();
    format!("{}; the group {}", tasks.join(", "), groups.join(", the group "))
}

/// Each task's algorithms, the default first, for `--help`.
pub fn algo_names() -> String {
    let per_task: Vec<String> =
        uav_rl::tasks::registry::TASKS.iter().map(|t| format!("{} {}", t.name, t.algos.join(" or "))).collect();
    format!("The algorithm (default: the task's first): {}", per_task.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_ranges_or_lists_within_bounds() {
        assert_eq!(parse_seeds("2..5", "--seeds").unwrap(), vec![2, 3, 4]);
        assert_eq!(parse_seeds("0, 3,7", "--seeds").unwrap(), vec![0, 3, 7]);
        for bad in ["5..2", "0..18446744073709551615", "a..b", "1,x", ""] {
            let e = parse_seeds(bad, "--seeds").unwrap_err().to_string();
            assert!(e.contains("--seeds") && e.contains("A..B"), "{bad}: {e}");
        }
    }
}
