//! The trainer with every replay buffer kind, on one-agent and shared-policy tasks: a run
//! interrupted at a checkpoint and resumed from its bytes ends bit for bit where the
//! uninterrupted run ends, and the adaptive buffers adapt.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde::de::DeserializeOwned;
use uav_rl::agent::{Agent, Learner};
use uav_rl::algo::{Ddpg, DdpgConfig, Dqn, DqnConfig, Td3, Td3Config};
use uav_rl::env::Env;
use uav_rl::noise::NoiseConfig;
use uav_rl::replay::{Memory, MemoryConfig};
use uav_rl::tasks::{FormationEnv, FormationTaskConfig, PathFollowing, PathFollowingConfig, Pendulum};
use uav_rl::trainer::{self, EpisodeRecord, Silent, TrainConfig, TrainObserver, TrainState};

fn config(memory: &str, steps: u64) -> TrainConfig {
    TrainConfig {
        total_steps: steps,
        learning_starts: 100,
        batch_size: 16,
        buffer_size: 5_000,
        memory: MemoryConfig::by_name(memory).unwrap(),
        noise: NoiseConfig::OrnsteinUhlenbeck { sigma: 0.2, theta: 0.15, dt: 0.1 },
        eval_every: 0,
        eval_episodes: 1,
        checkpoint_every: 0,
        ..TrainConfig::default()
    }
}

fn small_td3() -> Td3Config {
    Td3Config { actor_hidden: vec![16, 16], critic_hidden: vec![16, 16], ..Td3Config::default() }
}

fn params_bits(state: &TrainState<impl Env>) -> Vec<u32> {
    state.agent.actor().params().iter().map(|p| p.to_bits()).collect()
}

/// Trains `state` to `half` steps, round-trips it through the checkpoint encoding, and
/// continues both copies to `full`: they must agree bit for bit.
fn resume_is_exact<E: Env + Clone + Serialize + DeserializeOwned>(
    mut state: TrainState<E>,
    half: u64,
    full: u64,
    memory: &str,
) {
    trainer::train(&mut state, &config(memory, half), &mut Silent).unwrap();
    let bytes = postcard::to_allocvec(&state).unwrap();
    let mut resumed: TrainState<E> = postcard::from_bytes(&bytes).unwrap();
    trainer::train(&mut state, &config(memory, full), &mut Silent).unwrap();
    trainer::train(&mut resumed, &config(memory, full), &mut Silent).unwrap();
    assert_eq!(params_bits(&state), params_bits(&resumed), "{memory}: resumed run differs");
    assert_eq!(state.step, full);
    assert_eq!(state.buffer, resumed.buffer);
}

#[test]
fn every_buffer_kind_resumes_exactly_on_pendulum() {
    for memory in ["uniform", "per", "per-dcrb"] {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let agent = Agent::Td3(Box::new(Td3::new(small_td3(), 3, 1, &mut rng)));
        let state = TrainState::new(agent, Pendulum::new(1), &config(memory, 600), 1, rng).unwrap();
        resume_is_exact(state, 300, 600, memory);
    }
}

#[test]
fn derb_ddpg_and_dqn_resume_exactly_on_path_following() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let env = PathFollowing::new(PathFollowingConfig::default(), 2).unwrap();
    let ddpg = DdpgConfig { actor_hidden: vec![16, 16], critic_hidden: vec![16, 16], ..DdpgConfig::default() };
    let agent = Agent::Ddpg(Box::new(Ddpg::new(ddpg, 4, 1, &mut rng)));
    let state = TrainState::new(agent, env, &config("derb", 3_000), 2, rng).unwrap();
    resume_is_exact(state, 1_500, 3_000, "derb");

    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let env = PathFollowing::new(PathFollowingConfig { dqn_actions: 7, ..Default::default() }, 3).unwrap();
    let agent = Agent::Dqn(Box::new(Dqn::new(DqnConfig { hidden: vec![16], ..DqnConfig::default() }, 4, 7, &mut rng)));
    let state = TrainState::new(agent, env, &config("uniform", 2_000), 3, rng).unwrap();
    resume_is_exact(state, 1_000, 2_000, "uniform");
}

/// Counts episodes and keeps the DERB share each one reports.
#[derive(Default)]
struct Episodes {
    records: Vec<EpisodeRecord>,
}

impl<E> TrainObserver<E> for Episodes {
    fn on_episode(&mut self, r: &EpisodeRecord) -> uav_rl::Result<()> {
        self.records.push(r.clone());
        Ok(())
    }
}

#[test]
fn derb_share_follows_each_episode_cross_track_error() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let env = PathFollowing::new(PathFollowingConfig::default(), 4).unwrap();
    let agent = Agent::Ddpg(Box::new(Ddpg::new(DdpgConfig::default(), 4, 1, &mut rng)));
    let cfg = TrainConfig { max_episodes: 3, ..config("derb", 100_000) };
    let mut state = TrainState::new(agent, env, &cfg, 4, rng).unwrap();
    let mut obs = Episodes::default();
    trainer::train(&mut state, &cfg, &mut obs).unwrap();
    assert_eq!(obs.records.len(), 3);
    let eps_con = match &cfg.memory {
        MemoryConfig::Derb { derb, .. } => derb.eps_con_m,
        _ => unreachable!(),
    };
    for r in &obs.records {
        let expected = (r.info.metrics[0] / eps_con).clamp(0.0, 1.0);
        assert_eq!(r.buffer_figure, Some(expected), "{r:?}");
    }
    assert!(matches!(state.buffer, Memory::Derb(..)));
}

#[test]
fn shared_policy_stores_one_transition_per_follower() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let env = FormationEnv::new(FormationTaskConfig { episode_s: 3.0, ..Default::default() }, 5).unwrap();
    let agent = Agent::Td3(Box::new(Td3::new(small_td3(), 12, 3, &mut rng)));
    let cfg = config("per-dcrb", 250);
    let mut state = TrainState::new(agent, env.clone(), &cfg, 5, rng).unwrap();
    trainer::train(&mut state, &cfg, &mut Silent).unwrap();
    assert_eq!(state.buffer.len(), 4 * 250);
    // The DCRB's capacity moved once per finished episode.
    assert!(state.episode >= 8, "{} episodes of at most 30 steps", state.episode);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let agent = Agent::Td3(Box::new(Td3::new(small_td3(), 12, 3, &mut rng)));
    let state = TrainState::new(agent, env, &cfg, 5, rng).unwrap();
    resume_is_exact(state, 120, 250, "per-dcrb");
}

#[test]
fn mismatched_learner_and_buffer_are_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let sac = uav_rl::algo::Sac::new(uav_rl::algo::SacConfig::default(), 3, 1, &mut rng);
    let e = TrainState::new(Agent::Sac(Box::new(sac)), Pendulum::new(0), &config("per", 10), 0, rng.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("reports no TD errors"), "{e}");
    let dqn = Dqn::new(DqnConfig::default(), 3, 5, &mut rng);
    let e = TrainState::new(Agent::Dqn(Box::new(dqn)), Pendulum::new(0), &config("uniform", 10), 0, rng.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("discrete action space"), "{e}");
    let td3 = Td3::new(small_td3(), 3, 1, &mut rng);
    let e = TrainState::new(Agent::Td3(Box::new(td3)), Pendulum::new(0), &config("derb", 10), 0, rng)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("reports no episode metric"), "{e}");
}
