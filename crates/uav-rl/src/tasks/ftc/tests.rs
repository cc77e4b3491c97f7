use super::reference::{Change, Channel};
use super::*;
use uav_dynamics::control::ftc_pid::FtcPidConfig;

fn env(axis: Axis, mode: FaultMode) -> FtcEnv {
    let mut c = FtcConfig::default();
    c.faults.mode = mode;
    c.reference.profile = ProfileKind::Evaluation;
    FtcEnv::new(axis, c, 0).unwrap()
}

fn obs_for(e: &FtcEnv) -> Vec<f32> {
    vec![0.0; e.observation_space().dim()]
}

/// Flies one episode under the PID baseline; returns the errors (m or rad) per step.
fn fly_pid(e: &mut FtcEnv) -> Vec<[f64; 2]> {
    let mut pid = FtcPid::new(FtcPidConfig::default()).unwrap();
    let mut obs = obs_for(e);
    let mut errors = Vec::new();
    loop {
        let cmd = e.pid_command(&mut pid);
        let out = e.step_command(cmd, &mut obs);
        assert!(e.observation_space().contains(&obs), "{obs:?}");
        assert!(out.reward.is_finite());
        errors.push(e.errors());
        if out.done() {
            assert!(out.truncated && !out.terminated);
            return errors;
        }
    }
}

#[test]
fn faults_start_at_ten_seconds() {
    let mut e = env(Axis::Lon, FaultMode::Loe);
    let mut obs = obs_for(&e);
    e.reset(Some(0), &ResetOptions::default(), &mut obs).unwrap();
    let cmd = 0.01;
    let mut applied = Vec::new();
    for _ in 0..260 {
        e.step_command([cmd, 0.0], &mut obs);
        let get = |n: &str| e.info().iter().find(|(k, _)| *k == n).unwrap().1;
        applied.push((get("time_s"), get("elevator_rad"), get("fault_active")));
    }
    // Step k covers [k dt, (k+1) dt] and is reported at its end, (k+1) dt.
    for (t, a, active) in applied {
        if t <= 10.0 + 1e-9 {
            assert_eq!(a, cmd, "t {t}");
        } else {
            assert!((a - 0.2 * cmd).abs() < 1e-15, "t {t}: {a}");
        }
        assert_eq!(active, if t < 10.0 - 1e-9 { 0.0 } else { 1.0 }, "t {t}");
    }
    // The stuck rudder jumps to 5 deg at 10 s whatever the command.
    let mut e = env(Axis::Lat, FaultMode::RudderStuck);
    e.reset(Some(0), &ResetOptions::default(), &mut obs_for(&e)).unwrap();
    let mut o = obs_for(&e);
    for k in 0..201 {
        e.step_command([0.0, -0.01], &mut o);
        let rudder = e.info().iter().find(|(n, _)| *n == "rudder_rad").unwrap().1;
        assert_eq!(rudder, if k < 200 { -0.01 } else { 5f64.to_radians() }, "step {k}");
    }
}

fn settle_time(errors: &[f64], band: f64, dt: f64) -> f64 {
    errors.iter().rposition(|e| e.abs() > band).map(|k| (k + 1) as f64 * dt).unwrap_or(0.0)
}

#[test]
fn the_pid_baseline_meets_its_documented_step_figures_in_the_environment() {
    // ftc_pid: a 20 m altitude step settles within 2 % in about 5.7 s with under 1 %
    // overshoot; a 10 deg heading step settles within 2 % in about 13.5 s without overshoot.
    let mut e = env(Axis::Lon, FaultMode::None);
    e.reset(Some(0), &ResetOptions::default(), &mut obs_for(&e)).unwrap();
    e.set_profile(Profile {
        altitude: Channel { changes: vec![Change { start_s: 0.0, duration_s: 0.0, to: 20.0 }] },
        ..Default::default()
    });
    let err: Vec<f64> = fly_pid(&mut e).iter().map(|v| v[0]).collect();
    let settle = settle_time(&err, 0.4, 0.05);
    let overshoot = -err.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((settle - 5.7).abs() < 0.3, "altitude settles in {settle} s");
    assert!(overshoot < 0.2, "altitude overshoot {overshoot} m");

    let mut e = env(Axis::Lat, FaultMode::None);
    e.reset(Some(0), &ResetOptions::default(), &mut obs_for(&e)).unwrap();
    e.set_profile(Profile {
        heading: Channel { changes: vec![Change { start_s: 0.0, duration_s: 0.0, to: 10f64.to_radians() }] },
        ..Default::default()
    });
    let err: Vec<f64> = fly_pid(&mut e).iter().map(|v| v[0]).collect();
    let settle = settle_time(&err, 0.2f64.to_radians(), 0.05);
    let overshoot = -err.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((settle - 13.5).abs() < 0.7, "heading settles in {settle} s");
    assert!(overshoot < 0.02f64.to_radians(), "heading overshoot {overshoot} rad");
}

#[test]
fn the_pid_baseline_on_the_evaluation_profile() {
    // Healthy: both channels back within their 2 m / 2 deg bands after the steps; the loss of
    // effectiveness slows but does not lose them; the stuck rudder loses the heading (the
    // 25 deg aileron cannot balance 5 deg of rudder, see ftc_pid).
    let figs = |axis, mode| {
        let mut e = env(axis, mode);
        e.reset(Some(0), &ResetOptions::default(), &mut obs_for(&e)).unwrap();
        fly_pid(&mut e);
        (e.figures(), e.episode_info())
    };
    let (lon, info) = figs(Axis::Lon, FaultMode::None);
    assert!(lon[0].recovered && lon[0].recovery_s == 0.0 && lon[0].rmse_late < 1.0, "{lon:?}");
    assert_eq!(info.success, Some(true));
    let (lat, _) = figs(Axis::Lat, FaultMode::None);
    // The heading follows the smooth turn within 0.5 deg RMS; the bank runs about 2-3 deg
    // steeper than the coordinated bank while the heading loop catches up.
    assert!(lat[0].recovered && lat[0].rmse_late < 0.5, "{lat:?}");
    assert!(lat[1].recovered && lat[1].rmse_late < 3.0 && lat[1].max_error > 15.0, "{lat:?}");
    let (lon_loe, _) = figs(Axis::Lon, FaultMode::Loe);
    assert!(lon_loe[0].recovered && lon_loe[0].rmse > lon[0].rmse, "{lon_loe:?}");
    let (stuck, info) = figs(Axis::Lat, FaultMode::RudderStuck);
    assert!(!stuck[0].recovered && stuck[0].max_error > 20.0, "{stuck:?}");
    assert_eq!(info.success, Some(false));
}

#[test]
fn observations_stay_in_their_space_under_every_fault_and_random_actions() {
    for axis in [Axis::Lon, Axis::Lat] {
        for (mode, robust) in [(FaultMode::Training, true), (FaultMode::RudderStuck, true), (FaultMode::Loe, false)] {
            let mut c = FtcConfig::default();
            c.faults.mode = mode;
            c.faults.healthy_episodes = 1;
            c.robust_terms = robust;
            let mut e = FtcEnv::new(axis, c, 5).unwrap();
            let mut obs = obs_for(&e);
            let space = e.observation_space();
            assert_eq!(
                space.dim(),
                if axis == Axis::Lon { 7 + usize::from(robust) } else { 9 + 2 * usize::from(robust) }
            );
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let rc = &e.config().robust;
            let (lon_b, lat_b) = e.config().reward.bounds(eta_bound(rc.omega_limit), rc.eta_a_bound());
            let b = if axis == Axis::Lon { lon_b } else { lat_b };
            for ep in 0..3 {
                e.reset(Some(ep), &ResetOptions::default(), &mut obs).unwrap();
                assert!(space.contains(&obs));
                let mut n = 0;
                loop {
                    let a: Vec<f32> = (0..e.action_space().dim()).map(|_| rng.random_range(-1.0..=1.0)).collect();
                    let out = e.step(&a, &mut obs);
                    assert!(space.contains(&obs), "{obs:?}");
                    assert!(out.reward >= b[0] && out.reward <= b[1], "{} {b:?}", out.reward);
                    n += 1;
                    if out.done() {
                        break;
                    }
                }
                // 1,000 steps of the model, an action every `action_repeat` of them.
                assert_eq!(n, 1000 / e.config().action_repeat);
                assert_eq!(e.episode_info().metrics.len(), e.episode_metric_names().len());
            }
        }
    }
}

#[test]
fn commands_beyond_the_limit_cost_the_penalty() {
    let mut e = env(Axis::Lat, FaultMode::None);
    let mut obs = obs_for(&e);
    e.reset(Some(0), &ResetOptions::default(), &mut obs).unwrap();
    assert_eq!(e.command_of(&[1.0, -1.0]), [1.25 * 25f64.to_radians(), -1.25 * 30f64.to_radians()]);
    let inside = e.step(&[0.79, 0.0], &mut obs);
    let get = |e: &FtcEnv, n: &str| e.info().iter().find(|(k, _)| *k == n).unwrap().1;
    assert_eq!(get(&e, "reward_penalty"), 0.0);
    let beyond = e.step(&[0.0, -0.81], &mut obs);
    assert_eq!(get(&e, "reward_penalty"), -100.0);
    assert!(beyond.reward < inside.reward - 90.0);
}

#[test]
fn the_body_flies_the_trim_track_with_the_model_attitude() {
    // Lateral, heading 90 deg (east), no other perturbation: the body moves east at U0 and
    // points east; the bank shows as a roll about the nose.
    let mut e = env(Axis::Lat, FaultMode::None);
    let mut obs = obs_for(&e);
    let st = vec![0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
    e.reset(Some(0), &ResetOptions { state: Some(st.clone()) }, &mut obs).unwrap();
    assert_eq!(e.state(), st);
    for _ in 0..20 {
        e.step_command([0.0, 0.0], &mut obs);
    }
    let mut f = Frame::default();
    e.telemetry(&mut f);
    let x = *e.model_state();
    let b = &f.bodies[0];
    // Heading stays 90 deg with zero commands and zero perturbations of v, p, r, phi.
    assert_eq!(x[4], std::f64::consts::FRAC_PI_2);
    assert!((b.position[0] - LAT_TRIM_SPEED_M_S * 1.0).abs() < 1e-9, "{:?}", b.position);
    assert!(b.position[1].abs() < 1e-9 && b.position[2] == 0.0);
    let expected = Body::new("x", BodyKind::Uav, [0.0; 3], 1.0).with_ned_attitude(x[3], 0.0, x[4]).orientation;
    assert_eq!(b.orientation, expected);
    assert_eq!(f.sim_time, Some(1.0));
    assert!(f.scalars.iter().any(|(n, _)| n == "reward_bonus"));

    // Longitudinal: a pitched-up state climbs; the body's height is h and its pitch Δθ.
    let mut e = env(Axis::Lon, FaultMode::None);
    let st = vec![0.0, 0.0, 0.0, 2f64.to_radians(), 0.0];
    e.reset(Some(0), &ResetOptions { state: Some(st) }, &mut obs_for(&e)).unwrap();
    let mut o = obs_for(&e);
    e.step_command([0.0, 0.0], &mut o);
    let mut f = Frame::default();
    e.telemetry(&mut f);
    let x = *e.model_state();
    let b = &f.bodies[0];
    assert_eq!(b.position[2], -x[4]);
    assert!(b.position[2] > 0.0);
    assert!((b.position[1] - (LON_TRIM_SPEED_M_S + x[0]) * 0.05).abs() < 1e-12);
    let expected = Body::new("x", BodyKind::Uav, [0.0; 3], 1.0).with_ned_attitude(0.0, x[3], 0.0).orientation;
    assert_eq!(b.orientation, expected);
    // The reference path starts at the origin and follows h^d.
    let g = e.geometry();
    let Shape::Path { points, .. } = &g.items[0].shape else { panic!("a path") };
    assert_eq!(points[0], [0.0, 0.0, 0.0]);
    assert_eq!(points[5][2], 10.0);
}

#[test]
fn same_seed_same_bits_and_checkpoints_replay_the_plant() {
    for axis in [Axis::Lon, Axis::Lat] {
        let mut c = FtcConfig::default();
        c.faults.healthy_episodes = 0;
        let mut a = FtcEnv::new(axis, c, 3).unwrap();
        let mut oa = obs_for(&a);
        a.reset(Some(9), &ResetOptions::default(), &mut oa).unwrap();
        for k in 0..300 {
            a.step(&[((k as f32) * 0.37).sin(), 0.2], &mut oa);
        }
        let bytes = postcard::to_allocvec(&a).unwrap();
        let mut b: FtcEnv = postcard::from_bytes(&bytes).unwrap();
        let mut ob = oa.clone();
        for k in 0..400 {
            let act = [((k as f32) * 0.11).cos(), -0.3];
            let ra = a.step(&act, &mut oa);
            let rb = b.step(&act, &mut ob);
            assert_eq!(ra.reward.to_bits(), rb.reward.to_bits());
            assert_eq!(oa, ob);
        }
        assert_eq!(a.state(), b.state());
    }
}

#[test]
fn a_repeated_action_is_the_same_flight_as_the_action_given_at_every_step() {
    for axis in [Axis::Lon, Axis::Lat] {
        let mut held = FtcConfig { action_repeat: 4, ..FtcConfig::default() };
        held.reference.profile = ProfileKind::Evaluation;
        held.faults.mode = FaultMode::Loe;
        let every = FtcConfig { action_repeat: 1, ..held.clone() };
        let (mut a, mut b) = (FtcEnv::new(axis, held, 3).unwrap(), FtcEnv::new(axis, every, 3).unwrap());
        let (mut oa, mut ob) = (obs_for(&a), obs_for(&b));
        a.reset(Some(3), &ResetOptions::default(), &mut oa).unwrap();
        b.reset(Some(3), &ResetOptions::default(), &mut ob).unwrap();
        let mut agent_steps = 0;
        loop {
            let action = [0.3 * (agent_steps as f32 * 0.1).sin(), -0.2];
            let out = a.step(&action, &mut oa);
            let mut sum = 0.0;
            let mut last = None;
            for _ in 0..4 {
                let o = b.step(&action, &mut ob);
                sum += o.reward;
                last = Some(o);
                if o.done() {
                    break;
                }
            }
            agent_steps += 1;
            assert_eq!(a.model_state(), b.model_state(), "{axis:?}");
            assert_eq!(oa, ob);
            assert!((out.reward - sum / 4.0).abs() < 1e-9, "{} vs {}", out.reward, sum / 4.0);
            assert_eq!(out.truncated, last.unwrap().truncated);
            if out.done() {
                break;
            }
        }
        // 1,000 model steps of 0.05 s in 250 agent steps; the episode figures are the same.
        assert_eq!(agent_steps, 250);
        assert_eq!(a.episode_info().metrics, b.episode_info().metrics);
    }
}

#[test]
fn the_reward_scale_multiplies_what_the_learner_sees_and_nothing_else() {
    let mut c = FtcConfig::default();
    c.reference.profile = ProfileKind::Evaluation;
    let mut scaled = c.clone();
    scaled.reward.scale = 0.1;
    let (mut a, mut b) = (FtcEnv::new(Axis::Lat, c, 0).unwrap(), FtcEnv::new(Axis::Lat, scaled, 0).unwrap());
    let (mut oa, mut ob) = (obs_for(&a), obs_for(&b));
    a.reset(Some(0), &ResetOptions::default(), &mut oa).unwrap();
    b.reset(Some(0), &ResetOptions::default(), &mut ob).unwrap();
    for _ in 0..50 {
        let (ra, rb) = (a.step(&[0.1, 0.0], &mut oa).reward, b.step(&[0.1, 0.0], &mut ob).reward);
        assert!((rb - 0.1 * ra).abs() < 1e-9 * ra.abs().max(1.0), "{ra} {rb}");
        assert_eq!(a.info(), b.info());
    }
    let mut bad = FtcConfig::default();
    bad.reward.scale = 0.0;
    assert!(bad.validate().unwrap_err().to_string().contains("ftc.reward.scale"));
    bad = FtcConfig { action_repeat: 0, ..FtcConfig::default() };
    assert!(bad.validate().unwrap_err().to_string().contains("ftc.action_repeat"));
}

#[test]
fn the_thesis_setting_differs_from_the_tuned_one_in_the_documented_choices_only() {
    let (t, d) = (FtcConfig::thesis(), FtcConfig::default());
    assert_eq!((t.action_repeat, d.action_repeat), (1, 4));
    assert_eq!((t.observation.angle_error_deg, d.observation.angle_error_deg), (20.0, 5.0));
    assert_eq!((t.observation.altitude_error_m, d.observation.altitude_error_m), (20.0, 5.0));
    assert_eq!((t.reward.mu[3], d.reward.mu[3]), (1.0, 0.1));
    assert_eq!((t.faults.healthy_episodes, d.faults.healthy_episodes), (100, 500));
    let mut same = t.clone();
    same.action_repeat = d.action_repeat;
    same.observation = d.observation;
    same.reward.mu = d.reward.mu;
    same.faults.healthy_episodes = d.faults.healthy_episodes;
    assert_eq!(same, d);
}
