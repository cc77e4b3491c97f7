//! `uav reproduce table-3.3`: both chapter-3 planners trained, then flown on the three
//! built-in scenarios, their path lengths beside the thesis's.

use std::fmt::Write as _;

use serde::Serialize;
use uav_planner::{FlightResult, RewardKind, Table33Row, table_3_3, train};

use super::{Figure, Options};
use crate::error::{Result, RunError};

/// `uav reproduce table-3.3`.
pub const FIGURE: Figure = Figure {
    name: "table-3.3",
    summary: "path lengths of both planners on the built-in scenarios (Table 3.3)",
    options: &["seed", "episodes"],
    run: |o| Ok(Box::new(reproduce(o)?)),
};

/// The table.
#[derive(Debug, Clone, Serialize)]
#[serde(transparent)]
pub struct Report {
    /// One row per built-in scenario.
    pub rows: Vec<Table33Row>,
}

/// Trains both planners (`--episodes` per phase, default the thesis's 30,000; `--seed`,
/// default 1) and flies the built-in scenarios.
pub fn reproduce(o: &Options) -> Result<Report> {
    if o.episodes == Some(0) {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    let seed = o.seed.unwrap_or(1);
    let basic = train(RewardKind::Basic, o.episodes, seed, &mut |_| {});
    let pedestrian = train(RewardKind::Pedestrian, o.episodes, seed, &mut |_| {});
    let rows = table_3_3(&basic, &pedestrian).map_err(|e| RunError::from(e).as_usage())?;
    Ok(Report { rows })
}

impl super::Report for Report {
    fn text(&self) -> String {
        let show = |f: &FlightResult| {
            if f.success {
                format!("{:.1}", f.path_length_m)
            } else if f.collided {
                "collided".to_string()
            } else {
                "timed out".to_string()
            }
        };
        let mut s = String::from("Table 3.3: path length (m) on the built-in scenarios\n");
        let _ = writeln!(
            s,
            "{:>8} {:>10} {:>10} {:>12} {:>12} {:>10}",
            "scenario", "thesis Q", "ours Q", "thesis ped", "ours ped", "finding"
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{:>8} {:>10.1} {:>10} {:>12.1} {:>12} {:>10}",
                r.scenario,
                r.thesis_qlearning_m,
                show(&r.qlearning),
                r.thesis_pedestrian_m,
                show(&r.pedestrian),
                if r.reproduces_finding() { "holds" } else { "differs" }
            );
        }
        s
    }

    fn json(&self) -> serde_json::Value {
        serde_json::to_value(&self.rows).unwrap_or_default()
    }
}
