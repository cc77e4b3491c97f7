//! The landing environment's unit tests: observation bounds, the start, classification,
//! termination, determinism and checkpoint replay, telemetry against the simulator.

use super::*;
use crate::telemetry::quaternion_from_euler;

fn env(motion: MotionChoice, model: ModelKind) -> Landing {
    Landing::new(LandingConfig { motion, model, ..LandingConfig::default() }, 0).unwrap()
}

#[test]
fn observations_stay_in_the_box_even_under_wild_actions() {
    for model in [ModelKind::Sim, ModelKind::Real] {
        let mut e = env(MotionChoice::Both, model);
        let space = e.observation_space();
        let mut obs = [0.0f32; 9];
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for ep in 0..20 {
            e.reset(Some(ep), &ResetOptions::default(), &mut obs).unwrap();
            assert!(space.contains(&obs), "{obs:?}");
            for _ in 0..2000 {
                let a = [0, 1, 2].map(|_| rng.random_range(-1.0f32..=1.0));
                let out = e.step(&a, &mut obs);
                assert!(space.contains(&obs), "{obs:?}");
                assert!(out.reward.is_finite());
                if out.done() {
                    break;
                }
            }
        }
    }
}

#[test]
fn start_is_the_thesis_start() {
    let mut e = env(MotionChoice::Both, ModelKind::Sim);
    let mut obs = [0.0f32; 9];
    for seed in 0..200 {
        e.reset(Some(seed), &ResetOptions::default(), &mut obs).unwrap();
        let deck = e.platform.position(e.phase_s);
        let q = e.quadrotor();
        assert!((q.position - deck).xy().norm() <= 2.0 + 1e-12);
        assert_eq!(q.altitude_m(), 1.5);
        assert_eq!(q.velocity_body, Vector3::zeros());
    }
}

#[test]
fn classification_follows_fig_4_27() {
    let c = LandingConfig::default();
    assert_eq!(classify(&c, true, 0.05, 0.4), LandingClass::Centre);
    assert_eq!(classify(&c, true, 0.0999, 0.4), LandingClass::Centre);
    assert_eq!(classify(&c, true, 0.1, 0.4), LandingClass::Platform);
    assert_eq!(classify(&c, true, 0.25, 0.4), LandingClass::Platform);
    assert_eq!(classify(&c, false, 0.35, 0.4), LandingClass::Failure);
    // Too fast is a crash even at the centre.
    assert_eq!(classify(&c, true, 0.01, 1.5), LandingClass::Failure);
    for k in [LandingClass::Centre, LandingClass::Platform, LandingClass::Failure] {
        assert_eq!(LandingClass::from_code(k.code()), k);
    }
}

#[test]
fn doing_nothing_sinks_beside_or_onto_the_deck_and_ends_the_episode() {
    // The real vehicle cannot hold altitude on the nominal hover thrust: with zero
    // commands it comes down and the episode terminates with a classification.
    let mut e = env(MotionChoice::Shuttle, ModelKind::Real);
    let mut obs = [0.0f32; 9];
    e.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    let mut n = 0;
    loop {
        n += 1;
        let out = e.step(&[0.0; 3], &mut obs);
        if out.done() {
            assert!(out.terminated, "it should come down within the time limit");
            break;
        }
    }
    let info = e.episode_info();
    assert_eq!(info.metrics.len(), e.episode_metric_names().len());
    // 1.3 m at about 1.3 m/s² takes about 1.4 s (14 decisions), plus the motor lag.
    assert!((10..30).contains(&n), "{n} decisions");
    // On the sim model zero commands hover: the time limit truncates.
    let mut e = env(MotionChoice::Circle, ModelKind::Sim);
    e.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    let mut last = None;
    for _ in 0..1000 {
        let out = e.step(&[0.0; 3], &mut obs);
        if out.done() {
            last = Some(out);
            break;
        }
    }
    let out = last.unwrap();
    assert!(out.truncated && !out.terminated, "{out:?}");
    assert!((e.quadrotor().altitude_m() - 1.5).abs() < 0.01);
    assert_eq!(e.episode_info().success, Some(false));
}

#[test]
fn same_seed_same_bits_and_checkpoints_replay_the_episode() {
    for model in [ModelKind::Sim, ModelKind::Real] {
        let mut a = env(MotionChoice::Both, model);
        let mut obs = [0.0f32; 9];
        a.reset(Some(11), &ResetOptions::default(), &mut obs).unwrap();
        for k in 0..40 {
            a.step(&[0.3 * (k as f32 * 0.1).sin(), -0.2, -0.1], &mut obs);
        }
        assert_checkpoint_replays(&mut a, 30, [0.1, 0.2, -0.3]);
    }
}

/// A checkpoint of `a` mid-episode continues it bit for bit for `steps` steps of `action`,
/// and draws the same next episode.
fn assert_checkpoint_replays(a: &mut Landing, steps: usize, action: [f32; 3]) {
    let mut b: Landing = postcard::from_bytes(&postcard::to_allocvec(&*a).unwrap()).unwrap();
    assert_eq!(a.state(), b.state());
    let (mut o1, mut o2) = ([0.0f32; 9], [0.0f32; 9]);
    for _ in 0..steps {
        let (r1, r2) = (a.step(&action, &mut o1), b.step(&action, &mut o2));
        assert_eq!(r1.reward.to_bits(), r2.reward.to_bits());
        assert_eq!(o1, o2);
    }
    a.reset(None, &ResetOptions::default(), &mut o1).unwrap();
    b.reset(None, &ResetOptions::default(), &mut o2).unwrap();
    assert_eq!(o1, o2);
}

#[test]
fn exact_reset_and_bad_state() {
    let mut e = env(MotionChoice::Both, ModelKind::Sim);
    let mut obs = [0.0f32; 9];
    e.reset(Some(2), &ResetOptions::default(), &mut obs).unwrap();
    e.step(&[0.5, 0.5, 0.5], &mut obs);
    let st = e.state();
    let mut f = env(MotionChoice::Both, ModelKind::Sim);
    f.reset(Some(9), &ResetOptions { state: Some(st.clone()) }, &mut obs).unwrap();
    assert_eq!(f.state(), st);
    let bad = f.reset(None, &ResetOptions { state: Some(vec![0.0; 3]) }, &mut obs).unwrap_err().to_string();
    assert!(bad.contains("19 finite values"), "{bad}");
}

#[test]
fn telemetry_matches_the_simulator_state() {
    let mut e = env(MotionChoice::Circle, ModelKind::Sim);
    let mut obs = [0.0f32; 9];
    e.reset(Some(4), &ResetOptions::default(), &mut obs).unwrap();
    for _ in 0..10 {
        e.step(&[0.8, -0.5, 0.2], &mut obs);
    }
    let mut f = Frame::default();
    e.telemetry(&mut f);
    let s = *e.quadrotor();
    let uav = &f.bodies[0];
    assert_eq!(uav.name, "uav");
    assert_eq!(uav.position, [s.position.y, s.position.x, -s.position.z]);
    let q = quaternion_from_euler(s.attitude.x, -s.attitude.y, std::f64::consts::FRAC_PI_2 - s.attitude.z);
    for (o, q) in uav.orientation.iter().zip(q) {
        assert!((o - q).abs() < 1e-12);
    }
    // The vehicle tilted to follow the command: roll and pitch are not zero.
    assert!(s.attitude.x.abs() > 1e-3 && s.attitude.y.abs() > 1e-3);
    let deck = e.platform.position(e.phase_s + e.t);
    assert_eq!(f.bodies[1].position, [deck.y, deck.x, -deck.z]);
    assert_eq!(f.bodies[1].position[2], 0.2);
    assert_eq!(f.sim_time, Some(e.time_s()));
    assert!(f.scalars.iter().any(|(n, _)| n == "r_distance"));
    let g = e.geometry();
    match &g.items[0].shape {
        Shape::Path { points, closed } => {
            assert!(*closed);
            for p in points {
                assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).abs() < 1e-9);
                assert_eq!(p[2], 0.2);
            }
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn actions_map_to_their_bounds() {
    let e = env(MotionChoice::Both, ModelKind::Sim);
    assert_eq!(e.accel_of(&[1.0, -1.0, 0.5]), [3.0, -3.0, 1.0]);
    assert_eq!(e.accel_of(&[7.0, -7.0, -2.0]), [3.0, -3.0, -2.0]);
    assert_eq!(e.physical_action_bounds(), (vec![-3.0, -3.0, -2.0], vec![3.0, 3.0, 2.0]));
}

#[test]
fn bad_configs_name_the_key() {
    let c = LandingConfig { decision_dt_s: 0.101, ..LandingConfig::default() };
    assert!(c.validate().unwrap_err().to_string().contains("decision_dt_s"));
    let c = LandingConfig { centre_threshold_m: 0.5, ..LandingConfig::default() };
    assert!(c.validate().unwrap_err().to_string().contains("centre_threshold_m"));
    assert!(MotionChoice::by_name("zigzag").unwrap_err().to_string().contains("shuttle, circle, both"));
}

fn randomized(seed: u64) -> Landing {
    let randomize = RandomizeConfig { enabled: true, ..RandomizeConfig::default() };
    Landing::new(LandingConfig { motion: MotionChoice::Shuttle, randomize, ..LandingConfig::default() }, seed).unwrap()
}

#[test]
fn randomised_vehicles_start_where_nominal_ones_do_and_differ_between_episodes() {
    let mut nominal = env(MotionChoice::Shuttle, ModelKind::Sim);
    let mut drawn = randomized(0);
    let (mut o1, mut o2) = ([0.0f32; 9], [0.0f32; 9]);
    let mut climbs = Vec::new();
    for seed in 0..40 {
        nominal.reset(Some(seed), &ResetOptions::default(), &mut o1).unwrap();
        drawn.reset(Some(seed), &ResetOptions::default(), &mut o2).unwrap();
        // The vehicle is drawn after the start: the same start, the same deck.
        assert_eq!(nominal.quadrotor().position, drawn.quadrotor().position);
        assert_eq!(nominal.phase_s, drawn.phase_s);
        for _ in 0..10 {
            nominal.step(&[0.0; 3], &mut o1);
            drawn.step(&[0.0; 3], &mut o2);
        }
        // On zero commands for 1 s the nominal vehicle hovers; a drawn one sinks when it is
        // heavier or weaker than the cascade believes, and climbs when it is lighter.
        assert!((nominal.quadrotor().altitude_m() - 1.5).abs() < 0.01);
        climbs.push(drawn.quadrotor().altitude_m() - 1.5);
    }
    let lo = climbs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = climbs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(lo < -0.2 && hi > 0.1, "altitude changes {lo} .. {hi}");
    // The same seed draws the same vehicles; a checkpoint replays a drawn episode.
    let mut a = randomized(7);
    let mut b = randomized(7);
    a.reset(Some(7), &ResetOptions::default(), &mut o1).unwrap();
    b.reset(Some(7), &ResetOptions::default(), &mut o2).unwrap();
    for _ in 0..12 {
        a.step(&[0.1, -0.2, 0.3], &mut o1);
        b.step(&[0.1, -0.2, 0.3], &mut o2);
    }
    assert_eq!(o1, o2);
    assert_checkpoint_replays(&mut a, 12, [0.2, 0.1, -0.4]);
}

#[test]
fn the_preset_trains_on_drawn_vehicles_and_every_scenario_flies_the_named_one() {
    use crate::task::Task;
    use crate::tasks::landing::task::LandingTask;
    let preset = LandingTask::preset("td3", "thesis").task;
    assert!(preset.randomize.enabled);
    for name in LandingTask::SCENARIOS {
        let c = LandingTask::scenario(&preset, name).unwrap();
        assert!(!c.randomize.enabled, "{name}");
    }
    let real = LandingTask::transfer(&preset).unwrap();
    assert!(!real.randomize.enabled && real.model == ModelKind::Real);
    // The gym environment's defaults are the nominal vehicle.
    assert!(!LandingConfig::default().randomize.enabled);
}

#[test]
fn the_bonus_needs_a_touchdown_slower_than_its_limit() {
    // The expert's centre landings sink at about 0.3 m/s: paid under the default limit
    // (the crash speed), not under a limit of 0.2 m/s.
    for (limit, paid) in [(1.0, 100.0), (0.2, 0.0)] {
        let mut c = LandingConfig { motion: MotionChoice::Circle, ..LandingConfig::default() };
        c.reward.bonus_sink_m_s = limit;
        let mut e = Landing::new(c.clone(), 0).unwrap();
        let mut expert = PidExpert::new(ExpertConfig::default(), &c);
        let (mut obs, mut a) = ([0.0f32; 9], [0.0f32; 3]);
        e.reset(Some(1), &ResetOptions::default(), &mut obs).unwrap();
        expert.reset();
        loop {
            expert.act(&obs, &mut a);
            if e.step(&a, &mut obs).done() {
                break;
            }
        }
        let info = e.episode_info();
        assert_eq!(info.metrics[0], LandingClass::Centre.code(), "{info:?}");
        let bonus = e.info().iter().find(|(n, _)| *n == "r_bonus").unwrap().1;
        assert_eq!(bonus, paid, "limit {limit}");
    }
}
