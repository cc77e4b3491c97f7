//! Every task's recording carries a blueprint whose views show entity paths the recording
//! has: the `.rrd` file is decoded message by message, the recording's entity paths
//! collected from its chunks and each view's content queries from the blueprint's
//! `ViewContents` rows.

use std::collections::BTreeSet;
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_log_types::{LogMsg, StoreKind};
use rerun::external::re_sdk_types::blueprint::archetypes::ViewContents;
use rerun::log::Chunk;
use uav_rl::ResetOptions;
use uav_rl::tasks::registry::{TASKS, make};
use uav_run::sinks::{LogConfig, Recorder, RunMeta};

/// The recording's entity paths and the blueprint's view queries.
fn read(path: &Path) -> (BTreeSet<String>, Vec<Vec<String>>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut entities = BTreeSet::new();
    let mut views = Vec::new();
    let query = ViewContents::descriptor_query().component;
    for msg in DecoderApp::decode_lazy(file) {
        let LogMsg::ArrowMsg(store, arrow) = msg.unwrap() else { continue };
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        match store.kind() {
            StoreKind::Recording => {
                entities.insert(chunk.entity_path().to_string());
            }
            StoreKind::Blueprint => {
                for row in chunk.iter_slices::<String>(query) {
                    views.push(row.iter().map(|q| q.to_string()).collect());
                }
            }
        }
    }
    (entities, views)
}

fn record(task: &str, dir: &Path, kind: &str) {
    let mut env = make(task, &serde_json::Value::Null, 0).unwrap();
    let meta = RunMeta { task: task.into(), algo: "test".into(), kind: kind.into(), ..Default::default() };
    let mut rec = Recorder::open(dir, "log", &LogConfig::default(), &meta, 1, false).unwrap();
    let mut obs = vec![0.0; env.observation_space().dim()];
    let action = vec![0.2; env.action_space().dim()];
    env.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    rec.begin(&*env, 0, 0).unwrap();
    for step in 1..=50 {
        let done = env.step(&action, &mut obs).done();
        rec.step(&*env, step).unwrap();
        if done {
            break;
        }
    }
    // The episode is cut, as a training's last one is: its steps are still written.
    rec.end(0, 50, &[("return".into(), 1.0), ("success".into(), 0.0), ("length".into(), 50.0)]).unwrap();
    rec.finish().unwrap();
}

#[test]
fn every_view_of_every_tasks_blueprint_shows_what_the_recording_holds() {
    let root = std::env::temp_dir().join(format!("uav-recording-layouts-{}", std::process::id()));
    for task in TASKS {
        for kind in ["train", "eval"] {
            let dir = root.join(task.name).join(kind);
            std::fs::create_dir_all(&dir).unwrap();
            record(task.name, &dir, kind);
            let (entities, views) = read(&dir.join("log.rrd"));
            assert!(entities.iter().any(|e| e.starts_with("/world/bodies/")), "{}: no bodies", task.name);
            assert!(views.contains(&vec!["+ $origin/**".to_string()]), "{}: no 3-D scene: {views:?}", task.name);
            let plots: Vec<&Vec<String>> = views.iter().filter(|v| v[0] != "+ $origin/**").collect();
            assert!(plots.len() >= 3, "{}: {} plots", task.name, plots.len());
            for q in plots.iter().flat_map(|v| v.iter()) {
                let path = q.strip_prefix("+ ").unwrap_or_else(|| panic!("{}: query {q:?}", task.name));
                assert!(
                    entities.contains(path),
                    "{} ({kind}): a view shows {path}, which the recording does not have",
                    task.name
                );
            }
            // The learning curves are there, apart from the task's plots.
            assert!(plots.iter().any(|v| v == &&vec!["+ /metrics/episodes/return".to_string()]), "{}", task.name);
        }
    }
    std::fs::remove_dir_all(&root).ok();
}
