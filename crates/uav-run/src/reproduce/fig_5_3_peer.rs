//! The peer row of `uav reproduce fig-5.3 --peer sb3`: Stable-Baselines3's SAC trained and
//! flown through the Python wheel (`python -m uav.sb3_ftc`) on the same tasks, settings,
//! budget, seeds and fault scenarios as the thesis-literal SAC, so that a difference between
//! the two is the learner's.
//!
//! The Python is `$UAV_PYTHON`, else `python3`; it needs the `uav` wheel and
//! stable-baselines3. Each agent's figures land in `<out>/sb3/sb3_sac_<axis>_<seed>.json` as
//! soon as it is flown and are reused by a later run with the same budget and scenarios (an
//! agent trains for about half an hour on a 2-core machine), so an interrupted comparison
//! resumes at the agent it was training.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use super::fig_5_3::ChannelRow;
use crate::error::{Result, RunError};

/// The controller name of the peer's rows.
pub const CONTROLLER: &str = "sb3-sac";

/// What the peer gave: its rows, or why there are none.
#[derive(Debug, Clone)]
pub enum PeerOutcome {
    /// The peer's figures.
    Rows {
        /// Scenario, seed and figures of each channel.
        rows: Vec<(String, u64, ChannelRow)>,
        /// Each agent's training wall time: seed, axis, seconds.
        wall_s: Vec<(u64, String, f64)>,
    },
    /// Not run, and why (shown in the report).
    NotRun(String),
}

fn python() -> PathBuf {
    std::env::var_os("UAV_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("python3"))
}

/// Runs `cmd` to its end, at most `limit`; stderr is the caller's (progress), stdout is
/// discarded. Ok(false) when it failed or ran out of time (then it is killed).
fn run_bounded(mut cmd: Command, limit: Duration) -> Result<bool> {
    let mut child = match cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::inherit()).spawn() {
        Ok(c) => c,
        Err(_) => return Ok(false),
    };
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(status.success());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(false);
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Whether the Python has the wheel and stable-baselines3; the reason when not.
fn check_python(py: &Path) -> std::result::Result<(), String> {
    let mut cmd = Command::new(py);
    cmd.args(["-c", "import uav.sb3_ftc, stable_baselines3, torch"]);
    match run_bounded(cmd, Duration::from_secs(120)) {
        Ok(true) => Ok(()),
        _ => Err(format!(
            "{} cannot import uav.sb3_ftc, stable_baselines3 and torch (install the wheel with \
             `pip install ./python stable-baselines3`, or point UAV_PYTHON at a Python that has them)",
            py.display()
        )),
    }
}

/// The stored figures of one agent, when they cover `steps` steps and every scenario.
fn stored(path: &Path, steps: u64, scenarios: &[String]) -> Option<Value> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let same = v.get("steps")?.as_u64()? == steps;
    let all = scenarios.iter().all(|s| v.get("figures").and_then(|f| f.get(s)).is_some());
    (same && all).then_some(v)
}

fn rows_of(v: &Value, scenario: &str, bands: &[(&str, f64)]) -> Result<Vec<ChannelRow>> {
    let bad = || RunError::failed(format!("the peer's figures of {scenario} are malformed"));
    let figs = v.get("figures").and_then(|f| f.get(scenario)).and_then(Value::as_object).ok_or_else(bad)?;
    let mut out = Vec::new();
    for (channel, band) in bands {
        let Some(f) = figs.get(*channel) else { continue };
        let num = |k: &str| f.get(k).and_then(Value::as_f64).ok_or_else(bad);
        let recovered = f.get("recovered").and_then(Value::as_bool).ok_or_else(bad)?;
        out.push(ChannelRow {
            channel: (*channel).into(),
            unit: f.get("unit").and_then(Value::as_str).unwrap_or("").into(),
            controller: CONTROLLER.into(),
            episodes: 1,
            rmse: num("rmse")?,
            max_error: num("max_error")?,
            max_after_fault: num("max_after_fault")?,
            rmse_late: num("rmse_late")?,
            recovery_s: num("recovery_s")?,
            recovered,
            recovered_share: f64::from(u8::from(recovered)),
            band: *band,
        });
    }
    Ok(out)
}

/// Trains (or reuses) SB3's SAC for every seed and both axes with `config` (the
/// thesis-literal SAC's `[ftc]` settings as JSON) for `episodes` episodes of `episode_steps`
/// agent steps, flies it on `scenarios` and returns its rows. `bands` are the recovery bands of
/// `psi`, `phi` and `h`.
pub fn sb3_rows(
    out: &Path,
    seeds: &[u64],
    episodes: u64,
    episode_steps: u64,
    config: &Value,
    scenarios: &[String],
    bands: &[(&str, f64)],
) -> Result<PeerOutcome> {
    let py = python();
    if let Err(why) = check_python(&py) {
        return Ok(PeerOutcome::NotRun(why));
    }
    let dir = out.join("sb3");
    std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
    let steps = episodes * episode_steps;
    let mut rows = Vec::new();
    let mut wall_s = Vec::new();
    for &seed in seeds {
        for axis in ["lon", "lat"] {
            let path = dir.join(format!("sb3_sac_{axis}_{seed}.json"));
            let v = match stored(&path, steps, scenarios) {
                Some(v) => v,
                None => {
                    eprintln!("sb3-sac {axis} seed {seed}: training {steps} steps through {}", py.display());
                    let mut cmd = Command::new(&py);
                    cmd.args(["-m", "uav.sb3_ftc", "--seeds", &seed.to_string(), "--axes", axis])
                        .args(["--episodes", &episodes.to_string(), "--scenarios", &scenarios.join(",")])
                        .args(["--config", &config.to_string(), "--out"])
                        .arg(&dir);
                    // SB3 takes about 8 ms a step on this project's 2-core reference machine;
                    // four times that before the comparison is given up.
                    let limit = Duration::from_secs(600 + steps * 32 / 1000);
                    if !run_bounded(cmd, limit)? {
                        return Ok(PeerOutcome::NotRun(format!(
                            "`{} -m uav.sb3_ftc` failed or ran past {} s for {axis} seed {seed} (its output is above)",
                            py.display(),
                            limit.as_secs()
                        )));
                    }
                    stored(&path, steps, scenarios).ok_or_else(|| {
                        RunError::failed(format!("the peer wrote no complete figures to {}", path.display()))
                    })?
                }
            };
            wall_s.push((seed, axis.to_string(), v.get("wall_s").and_then(Value::as_f64).unwrap_or(0.0)));
            for s in scenarios {
                for row in rows_of(&v, s, bands)? {
                    rows.push((s.clone(), seed, row));
                }
            }
        }
    }
    Ok(PeerOutcome::Rows { rows, wall_s })
}
