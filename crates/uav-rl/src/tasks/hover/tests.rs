use super::*;
use crate::task::Task;
use crate::tasks::hover::task::HoverTask;

fn env(seed: u64) -> (Hover, [f32; OBS_LEN]) {
    let mut env = Hover::new(HoverConfig::default(), seed).unwrap();
    let mut obs = [0.0f32; OBS_LEN];
    env.reset(None, &ResetOptions::default(), &mut obs).unwrap();
    (env, obs)
}

fn info(env: &Hover, name: &str) -> f64 {
    env.info().iter().find(|(n, _)| *n == name).unwrap().1
}

#[test]
fn zero_action_holds_the_start() {
    let (mut env, mut obs) = env(3);
    for _ in 0..40 {
        let out = env.step(&[0.0; 3], &mut obs);
        assert!(!out.done());
    }
    let p = env.quadrotor().position;
    assert!(p.xy().norm() < 1e-6, "{p}");
    assert!((p.z + env.config().start_altitude_m).abs() < 1e-3, "{p}");
}

#[test]
fn observation_is_the_scaled_error_velocity_and_last_action() {
    let (mut env, mut obs) = env(5);
    let e = env.waypoint() - env.quadrotor().position;
    let s = env.config().error_scale_m;
    // x east, y north, z up.
    assert!((f64::from(obs[0]) - (e.y / s).clamp(-1.0, 1.0)).abs() < 1e-6);
    assert!((f64::from(obs[1]) - (e.x / s).clamp(-1.0, 1.0)).abs() < 1e-6);
    assert!((f64::from(obs[2]) - (-e.z / s).clamp(-1.0, 1.0)).abs() < 1e-6);
    assert_eq!(&obs[3..OBS_LEN], &[0.0; 8]);
    env.step(&[0.5, -0.25, 2.0], &mut obs);
    assert_eq!(&obs[8..OBS_LEN], &[0.5, -0.25, 1.0], "the action is clipped to [-1, 1]");
    assert!(obs.iter().all(|v| (-1.0..=1.0).contains(v)));
}

#[test]
fn a_climb_command_climbs_and_the_reward_adds_up() {
    let (mut env, mut obs) = env(1);
    let z0 = env.quadrotor().altitude_m();
    let mut out = env.step(&[0.0, 0.0, 0.5], &mut obs);
    for _ in 0..9 {
        out = env.step(&[0.0, 0.0, 0.5], &mut obs);
    }
    assert!(env.quadrotor().altitude_m() > z0 + 0.2);
    let terms: f64 = ["r_progress", "r_time", "r_speed", "r_action", "r_event"].iter().map(|n| info(&env, n)).sum();
    assert!((terms - out.reward).abs() < 1e-12);
    assert!((info(&env, "r_action") + env.config().reward.action * 0.25 / 3.0).abs() < 1e-12);
    assert!((info(&env, "accel_cmd_z") - 0.5 * env.config().max_accel_z_m_s2).abs() < 1e-12);
}

#[test]
fn falling_to_the_ground_is_a_crash() {
    let (mut env, mut obs) = env(2);
    let mut last = None;
    for _ in 0..400 {
        let out = env.step(&[0.0, 0.0, -1.0], &mut obs);
        if out.done() {
            last = Some(out);
            break;
        }
    }
    let out = last.expect("the episode ends");
    assert!(out.terminated && !out.truncated);
    assert_eq!(info(&env, "r_event"), -env.config().reward.crash_penalty);
    let ep = env.episode_info();
    assert_eq!(ep.success, Some(false));
    assert_eq!(ep.metrics[3], 1.0, "crashed");
}

fn fly_pid(config: &HoverConfig, seed: u64) -> (EpisodeInfo, usize) {
    let mut env = Hover::new(config.clone(), seed).unwrap();
    let mut pid = HoverTask::baseline("pid", config).unwrap();
    let mut obs = [0.0f32; OBS_LEN];
    env.reset(None, &ResetOptions::default(), &mut obs).unwrap();
    pid.reset(&env);
    for n in 1.. {
        if pid.step(&mut env, &mut obs).done() {
            return (env.episode_info(), n);
        }
    }
    unreachable!()
}

#[test]
fn the_pid_baseline_reaches_every_waypoint() {
    // The task is feasible with the controller beside it: three waypoints within the time
    // limit on every seed, nominal and held-out scenarios alike.
    for scenario in HoverTask::SCENARIOS {
        let config = HoverTask::scenario(&HoverConfig::default(), scenario).unwrap();
        for seed in 0..4 {
            let (ep, steps) = fly_pid(&config, seed);
            assert_eq!(ep.success, Some(true), "{scenario} seed {seed}: {ep:?} after {steps} steps");
            assert_eq!(ep.metrics[0], 3.0);
            assert!(steps < 600);
        }
    }
}

#[test]
fn a_checkpoint_replays_to_the_same_bits() {
    let (mut env, mut obs) = env(9);
    for k in 0..57 {
        env.step(&[0.3 * (k as f32 * 0.1).sin(), 0.2, -0.1], &mut obs);
    }
    let bytes = serde_json::to_vec(&env).unwrap();
    let mut copy: Hover = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(copy.state(), env.state());
    let (mut a, mut b) = ([0.0f32; OBS_LEN], [0.0f32; OBS_LEN]);
    for _ in 0..30 {
        let ra = env.step(&[0.1, -0.4, 0.2], &mut a);
        let rb = copy.step(&[0.1, -0.4, 0.2], &mut b);
        assert_eq!(ra.reward.to_bits(), rb.reward.to_bits());
        assert_eq!(a, b);
    }
    // The next episode draws the same waypoints too.
    env.reset(None, &ResetOptions::default(), &mut a).unwrap();
    copy.reset(None, &ResetOptions::default(), &mut b).unwrap();
    assert_eq!(env.waypoint(), copy.waypoint());
}

#[test]
fn reset_from_a_state_restores_it() {
    let (mut env, mut obs) = env(4);
    for _ in 0..20 {
        env.step(&[0.2, 0.1, 0.0], &mut obs);
    }
    let s = env.state();
    let mut other = Hover::new(HoverConfig::default(), 77).unwrap();
    let mut o2 = [0.0f32; OBS_LEN];
    other.reset(None, &ResetOptions { state: Some(s.clone()) }, &mut o2).unwrap();
    assert_eq!(other.state(), s);
    assert_eq!(&o2[..8], &obs[..8]);
    let bad = other.reset(None, &ResetOptions { state: Some(vec![0.0; 3]) }, &mut o2);
    assert!(bad.unwrap_err().to_string().contains("21 finite values"));
}

#[test]
fn bad_settings_name_their_key() {
    for (edit, key) in [
        (Box::new(|c: &mut HoverConfig| c.waypoints = 0) as Box<dyn Fn(&mut HoverConfig)>, "waypoints"),
        (Box::new(|c: &mut HoverConfig| c.decision_dt_s = 0.051), "decision_dt_s"),
        (Box::new(|c: &mut HoverConfig| c.ceiling_m = 4.0), "ceiling_m"),
        (Box::new(|c: &mut HoverConfig| c.mass_scale = f64::NAN), "mass_scale"),
        (Box::new(|c: &mut HoverConfig| c.reward.reach_bonus = -1.0), "reward.reach_bonus"),
    ] {
        let mut c = HoverConfig::default();
        edit(&mut c);
        let e = Hover::new(c, 0).unwrap_err().to_string();
        assert!(e.contains(key), "{key}: {e}");
    }
    let e = HoverTask::scenario(&HoverConfig::default(), "windy").unwrap_err().to_string();
    assert!(e.contains("gusty"), "{e}");
}
