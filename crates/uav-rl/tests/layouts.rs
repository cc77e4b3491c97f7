//! Every task's declared plots name scalars its telemetry logs, share a unit, and leave no
//! plot empty: a viewer's layout built from them shows every trace it promises.

use uav_rl::ResetOptions;
use uav_rl::layout::unit_of;
use uav_rl::tasks::registry::{TASKS, make};
use uav_rl::telemetry::Frame;

#[test]
fn every_declared_series_is_logged_and_shares_its_plots_unit() {
    for task in TASKS {
        let mut env = make(task.name, &serde_json::Value::Null, 0).unwrap();
        let mut obs = vec![0.0; env.observation_space().dim()];
        env.reset(Some(1), &ResetOptions::default(), &mut obs).unwrap();
        let action = vec![0.1; env.action_space().dim()];
        let mut logged = std::collections::BTreeSet::new();
        let mut frame = Frame::default();
        for _ in 0..3 {
            frame.clear();
            env.telemetry(&mut frame);
            logged.extend(frame.scalars.iter().map(|(n, _)| n.to_string()));
            if env.step(&action, &mut obs).done() {
                break;
            }
        }
        let layout = env.layout();
        assert!(!layout.plots.is_empty(), "{} declares no plots", task.name);
        for plot in &layout.plots {
            assert!(!plot.series.is_empty(), "{}: plot {:?} is empty", task.name, plot.title);
            for s in &plot.series {
                assert!(
                    logged.contains(s.as_ref()),
                    "{}: plot {:?} names {s:?}, which is not logged",
                    task.name,
                    plot.title
                );
                // A name that carries a unit carries the plot's.
                let u = unit_of(s);
                assert!(
                    u.is_empty() || u == plot.unit,
                    "{}: {s:?} is in {u}, its plot {:?} in {}",
                    task.name,
                    plot.title,
                    plot.unit
                );
            }
        }
        let names: Vec<&str> = logged.iter().map(String::as_str).collect();
        assert_eq!(layout.resolve(&names), layout.plots, "{}: every declared plot is shown whole", task.name);
    }
}
