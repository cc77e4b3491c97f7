use super::*;

/// The PD baseline, through the observation's units.
fn pd(env: &FormationEnv, action: &mut [f32]) {
    super::baseline::PdLaw::default().actions(env, action);
}

fn fly(env: &mut FormationEnv, seed: u64, controlled: bool) -> (f64, EpisodeInfo) {
    let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
    let mut action = vec![0.0f32; ACT_DIM * FOLLOWERS];
    env.reset(Some(seed), &ResetOptions::default(), &mut obs).unwrap();
    let mut ret = 0.0;
    loop {
        if controlled {
            pd(env, &mut action);
        }
        let out = env.step(&action, &mut obs);
        let per: f64 = env.agent_outcomes().iter().map(|o| o.reward).sum();
        assert!((per - out.reward).abs() < 1e-9);
        assert!(obs.iter().all(|v| (-1.0..=1.0).contains(v)));
        ret += out.reward;
        if out.done() {
            return (ret, env.episode_info());
        }
    }
}

#[test]
fn a_pd_law_holds_the_formation_in_every_case_and_scenario() {
    for scenario in [
        FormationScenario::Case1,
        FormationScenario::Case2,
        FormationScenario::Case3,
        FormationScenario::Scenario1,
        FormationScenario::Scenario2,
    ] {
        let mut env = FormationEnv::new(FormationTaskConfig { scenario, ..Default::default() }, 0).unwrap();
        for seed in 0..3 {
            let (ret, info) = fly(&mut env, seed, true);
            assert_eq!(info.success, Some(true), "{scenario:?} seed {seed}: {info:?}");
            assert!(info.metrics[5] < 30.0, "{scenario:?}: formed at {}", info.metrics[5]);
            let (ret0, info0) = fly(&mut env, seed, false);
            assert!(ret > ret0, "{scenario:?}: {ret} vs uncontrolled {ret0} ({info0:?})");
        }
    }
}

#[test]
fn the_curriculum_moves_through_the_cases() {
    let cfg = FormationTaskConfig { episodes_per_case: 2, episode_s: 0.5, ..Default::default() };
    let mut env = FormationEnv::new(cfg, 0).unwrap();
    let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
    let mut seen = Vec::new();
    for _ in 0..7 {
        env.reset(None, &ResetOptions::default(), &mut obs).unwrap();
        seen.push(env.case());
    }
    use FormationScenario::*;
    assert_eq!(seen, vec![Case1, Case1, Case2, Case2, Case3, Case3, Case3]);
}

#[test]
fn straying_cuts_the_episode_for_the_straying_follower() {
    let mut env = FormationEnv::new(FormationTaskConfig::default(), 0).unwrap();
    let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
    env.reset(Some(1), &ResetOptions::default(), &mut obs).unwrap();
    let mut action = vec![0.0f32; ACT_DIM * FOLLOWERS];
    action[0] = -1.0; // follower 1 brakes hard and falls behind
    for _ in 0..1000 {
        let out = env.step(&action, &mut obs);
        if out.done() {
            assert!(out.terminated, "{out:?}");
            assert!(env.agent_outcomes()[0].terminated);
            assert!(env.agent_outcomes()[0].reward <= -100.0);
            assert_eq!(env.episode_info().success, Some(false));
            return;
        }
    }
    panic!("the braking follower never strayed");
}

#[test]
fn exact_reset_and_checkpoint_round_trip() {
    let mut env =
        FormationEnv::new(FormationTaskConfig { scenario: FormationScenario::Case2, ..Default::default() }, 0).unwrap();
    let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
    let st: Vec<f64> = (0..24).map(|k| if k % 6 == 3 { 15.0 } else { k as f64 * 0.1 }).collect();
    env.reset(Some(3), &ResetOptions { state: Some(st.clone()) }, &mut obs).unwrap();
    assert_eq!(env.state(), st);
    let action = vec![0.3f32; ACT_DIM * FOLLOWERS];
    for _ in 0..10 {
        env.step(&action, &mut obs);
    }
    let mut back: FormationEnv = postcard::from_bytes(&postcard::to_allocvec(&env).unwrap()).unwrap();
    let (mut o1, mut o2) = (obs.clone(), obs.clone());
    for _ in 0..20 {
        let a = env.step(&action, &mut o1);
        let b = back.step(&action, &mut o2);
        assert_eq!(a.reward.to_bits(), b.reward.to_bits());
    }
    assert_eq!(o1, o2);
    let e = env.reset(None, &ResetOptions { state: Some(vec![0.0; 5]) }, &mut obs).unwrap_err().to_string();
    assert!(e.contains("24 finite values"), "{e}");
}

#[test]
fn the_effort_term_prices_each_command_and_the_rate_is_measured() {
    let cfg = FormationTaskConfig { scenario: FormationScenario::Scenario1, episode_s: 2.0, ..Default::default() };
    let priced = FormationTaskConfig { mu_effort: 0.5, ..cfg.clone() };
    let (mut a, mut b) = (FormationEnv::new(cfg, 0).unwrap(), FormationEnv::new(priced, 0).unwrap());
    let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
    a.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    b.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    let names = a.episode_metric_names();
    let rate_at = names.iter().position(|n| *n == "mean_accel_rate_mps3").unwrap();
    // Alternating commands of 0.5 and -0.5 of the bound on x only: |a|² / a_max² = 0.25.
    let mut k = 0;
    loop {
        let s = if k % 2 == 0 { 0.5f32 } else { -0.5 };
        let action: Vec<f32> = (0..FOLLOWERS).flat_map(|_| [s, 0.0, 0.0]).collect();
        let (oa, ob) = (a.step(&action, &mut obs), b.step(&action, &mut obs));
        for (ra, rb) in a.agent_outcomes().iter().zip(b.agent_outcomes()) {
            assert!((ra.reward - 0.5 * 0.25 - rb.reward).abs() < 1e-9, "{} vs {}", ra.reward, rb.reward);
        }
        k += 1;
        if oa.done() {
            assert!(ob.done());
            break;
        }
    }
    // Each step after the first changes the command by a full bound (8 m/s² over 0.1 s).
    let rate = a.episode_info().metrics[rate_at];
    let want = 2.0 * 0.5 * a.config.follower.max_accel_mps2 / a.config.decision_dt_s;
    assert!((rate - want).abs() < 1e-9, "{rate} vs {want}");
}

#[test]
fn a_graded_bonus_pays_by_the_distance_inside_the_match_radius() {
    let cfg = FormationTaskConfig { scenario: FormationScenario::Scenario1, episode_s: 40.0, ..Default::default() };
    let graded = FormationTaskConfig { graded_bonus: true, ..cfg.clone() };
    let (mut a, mut b) = (FormationEnv::new(cfg, 0).unwrap(), FormationEnv::new(graded, 0).unwrap());
    let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
    let mut action = vec![0.0f32; ACT_DIM * FOLLOWERS];
    a.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    b.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
    let names = info_names();
    let err_at: Vec<usize> =
        (1..=FOLLOWERS).map(|f| names.iter().position(|n| *n == format!("f{f}_err_m")).unwrap()).collect();
    let (r, bonus) = (a.config.match_radius_m, a.config.bonus);
    let (mut inside, mut outside) = (0, 0);
    loop {
        pd(&a, &mut action);
        let (oa, _) = (a.step(&action, &mut obs), b.step(&action, &mut obs));
        for (i, (ra, rb)) in a.agent_outcomes().iter().zip(b.agent_outcomes()).enumerate() {
            let d = a.info()[err_at[i]].1;
            // The same flight; only the bonus differs, by bonus * d / r inside the radius.
            let want = if d < r { bonus * d / r } else { 0.0 };
            assert!((ra.reward - rb.reward - want).abs() < 1e-9, "d {d}: {} vs {}", ra.reward, rb.reward);
            if d < r { inside += 1 } else { outside += 1 }
        }
        if oa.done() {
            break;
        }
    }
    assert!(inside > 0 && outside > 0, "{inside} inside, {outside} outside");
}

#[test]
fn the_flag_follows_its_own_radius_and_leaves_the_reward_alone() {
    let cfg = FormationTaskConfig { scenario: FormationScenario::Scenario1, ..Default::default() };
    let flagless = FormationTaskConfig { flag_radius_m: Some(0.0), ..cfg.clone() };
    let narrow = FormationTaskConfig { flag_radius_m: Some(0.2), ..cfg.clone() };
    let mut envs = [cfg, flagless, narrow].map(|c| FormationEnv::new(c, 0).unwrap());
    let mut obs = [0, 1, 2].map(|_| vec![0.0f32; OBS_DIM * FOLLOWERS]);
    let mut action = vec![0.0f32; ACT_DIM * FOLLOWERS];
    for (e, o) in envs.iter_mut().zip(&mut obs) {
        e.reset(Some(1), &ResetOptions::default(), o).unwrap();
    }
    let names = info_names();
    let err_at: Vec<usize> =
        (1..=FOLLOWERS).map(|f| names.iter().position(|n| *n == format!("f{f}_err_m")).unwrap()).collect();
    let (mut wide_only, mut both) = (0, 0);
    loop {
        pd(&envs[0], &mut action);
        let outs: Vec<StepOutcome> = envs.iter_mut().zip(&mut obs).map(|(e, o)| e.step(&action, o)).collect();
        for i in 0..FOLLOWERS {
            let d = envs[0].info()[err_at[i]].1;
            let flag = |o: &[f32]| o[i * OBS_DIM + 11];
            assert_eq!(flag(&obs[0]), if d < 1.0 { 1.0 } else { 0.0 }, "d {d}");
            assert_eq!(flag(&obs[1]), 0.0);
            assert_eq!(flag(&obs[2]), if d < 0.2 { 1.0 } else { 0.0 }, "d {d}");
            // Everything else in the observation and the reward is the same.
            for k in (0..OBS_DIM * FOLLOWERS).filter(|k| k % OBS_DIM != 11) {
                assert_eq!(obs[0][k], obs[1][k]);
                assert_eq!(obs[0][k], obs[2][k]);
            }
            wide_only += usize::from((0.2..1.0).contains(&d));
            both += usize::from(d < 0.2);
        }
        assert!(outs.iter().all(|o| o.reward == outs[0].reward));
        if outs[0].done() {
            break;
        }
    }
    assert!(wide_only > 0 && both > 0, "{wide_only} between 0.2 and 1 m, {both} within 0.2 m");
    let bad = FormationTaskConfig { flag_radius_m: Some(-1.0), ..Default::default() };
    assert!(format!("{}", FormationEnv::new(bad, 0).unwrap_err()).contains("flag_radius_m"));
}
