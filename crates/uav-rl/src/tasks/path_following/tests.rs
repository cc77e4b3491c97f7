use super::*;

/// A proportional guidance law on the observation: the kind of policy the agent should
/// find.
fn guidance(obs: &[f32]) -> f32 {
    (2.5 * obs[0] - 1.5 * obs[1]).clamp(-1.0, 1.0)
}

fn fly(env: &mut PathFollowing, seed: u64, mut policy: impl FnMut(&[f32]) -> f32) -> (f64, EpisodeInfo, u64) {
    let mut obs = [0.0f32; 4];
    env.reset(Some(seed), &ResetOptions::default(), &mut obs).unwrap();
    let (mut ret, mut n) = (0.0, 0);
    loop {
        let out = env.step(&[policy(&obs)], &mut obs);
        ret += out.reward;
        n += 1;
        assert!(obs.iter().all(|v| (-1.0..=1.0).contains(v)), "{obs:?}");
        if out.done() {
            return (ret, env.episode_info(), n);
        }
    }
}

#[test]
fn a_guidance_law_completes_every_mission_and_beats_flying_straight() {
    let mut env = PathFollowing::new(PathFollowingConfig::default(), 0).unwrap();
    let mut straight_successes = 0;
    for seed in 0..8 {
        let (ret, info, n) = fly(&mut env, seed, guidance);
        assert_eq!(info.success, Some(true), "seed {seed}: {info:?} after {n} decisions");
        assert!(info.metrics[0] < 5.0, "seed {seed}: mean |ct| {}", info.metrics[0]);
        // Holding the segment's direction keeps the initial offset and drifts with the
        // wind: it sometimes stays inside the bound, but far from the path.
        let (ret0, info0, _) = fly(&mut env, seed, |_| 0.0);
        straight_successes += usize::from(info0.success == Some(true));
        assert!(info0.metrics[0] > 2.0 * info.metrics[0], "seed {seed}: {info0:?} vs {info:?}");
        assert!(ret > ret0, "seed {seed}: {ret} vs {ret0}");
    }
    assert!(straight_successes < 8, "flying straight should fail some episodes");
}

#[test]
fn evaluation_paths_are_flyable() {
    for scenario in [Scenario::Curve, Scenario::Complex] {
        let mut env = PathFollowing::new(PathFollowingConfig { scenario, ..Default::default() }, 0).unwrap();
        let (_, info, _) = fly(&mut env, 3, guidance);
        assert_eq!(info.success, Some(true), "{scenario:?}: {info:?}");
        assert_eq!(info.metrics[2], 1.0);
    }
}

#[test]
fn same_seed_same_bits_and_exact_reset() {
    let mut a = PathFollowing::new(PathFollowingConfig::default(), 0).unwrap();
    let mut b = a.clone();
    let (ra, ia, _) = fly(&mut a, 7, guidance);
    let (rb, ib, _) = fly(&mut b, 7, guidance);
    assert_eq!(ra.to_bits(), rb.to_bits());
    assert_eq!(ia, ib);
    let mut obs = [0.0f32; 4];
    let st = vec![0.01, 0.0, 0.0, 0.3, 5.0, -2.0];
    a.reset(Some(1), &ResetOptions { state: Some(st.clone()) }, &mut obs).unwrap();
    assert_eq!(a.state(), st);
    let bad = a.reset(None, &ResetOptions { state: Some(vec![0.0; 3]) }, &mut obs).unwrap_err().to_string();
    assert!(bad.contains("6 finite values"), "{bad}");
}

#[test]
fn leaving_the_bound_fails_with_the_penalty() {
    let mut env = PathFollowing::new(PathFollowingConfig::default(), 0).unwrap();
    let mut obs = [0.0f32; 4];
    env.reset(Some(2), &ResetOptions::default(), &mut obs).unwrap();
    // Steer away from the path at full command until the bound is crossed.
    let away = if obs[0] >= 0.0 { 1.0 } else { -1.0 };
    let mut last = None;
    for _ in 0..2000 {
        let out = env.step(&[away], &mut obs);
        if out.done() {
            last = Some(out);
            break;
        }
    }
    let out = last.expect("the bound is crossed");
    assert!(out.terminated && out.reward < -10.0, "{out:?}");
    assert_eq!(env.episode_info().success, Some(false));
}

#[test]
fn discrete_commands_span_the_limit() {
    let env = PathFollowing::new(PathFollowingConfig { dqn_actions: 7, ..Default::default() }, 0).unwrap();
    assert_eq!(env.action_space(), Space::Discrete { n: 7 });
    let m = 30f64.to_radians();
    assert!((env.yaw_command_rad(&[0.0]) + m).abs() < 1e-12);
    assert!(env.yaw_command_rad(&[3.0]).abs() < 1e-12);
    assert!((env.yaw_command_rad(&[6.0]) - m).abs() < 1e-12);
}

#[test]
fn checkpoints_carry_the_aircraft() {
    let mut env = PathFollowing::new(PathFollowingConfig::default(), 0).unwrap();
    let mut obs = [0.0f32; 4];
    env.reset(Some(4), &ResetOptions::default(), &mut obs).unwrap();
    for _ in 0..37 {
        env.step(&[0.2], &mut obs);
    }
    let bytes = postcard::to_allocvec(&env).unwrap();
    let mut back: PathFollowing = postcard::from_bytes(&bytes).unwrap();
    let (mut o1, mut o2) = ([0.0f32; 4], [0.0f32; 4]);
    for _ in 0..50 {
        let a = env.step(&[-0.3], &mut o1);
        let b = back.step(&[-0.3], &mut o2);
        assert_eq!(a.reward.to_bits(), b.reward.to_bits());
    }
    assert_eq!(o1, o2);
}
