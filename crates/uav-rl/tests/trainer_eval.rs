//! The trainer's periodic evaluations: by steps and by episodes, on fresh or fixed seeds,
//! with the task's success flags, and without touching what training learns.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uav_rl::agent::{Agent, Learner};
use uav_rl::algo::{Ddpg, DdpgConfig};
use uav_rl::tasks::{PathFollowing, PathFollowingConfig};
use uav_rl::trainer::{self, EvalRecord, TrainConfig, TrainObserver, TrainState};

#[derive(Default)]
struct Evals(Vec<EvalRecord>);

impl<E> TrainObserver<E> for Evals {
    fn on_eval(&mut self, r: &EvalRecord) -> uav_rl::Result<()> {
        self.0.push(r.clone());
        Ok(())
    }
}

fn config(every_episodes: u64, fixed: bool, learning_starts: u64) -> TrainConfig {
    TrainConfig {
        total_steps: 1_000_000,
        max_episodes: 6,
        learning_starts,
        batch_size: 16,
        buffer_size: 20_000,
        eval_every: 0,
        eval_episodes: 2,
        eval_every_episodes: every_episodes,
        eval_fixed_seeds: fixed,
        checkpoint_every: 0,
        ..TrainConfig::default()
    }
}

fn state() -> TrainState<PathFollowing> {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let env = PathFollowing::new(PathFollowingConfig::default(), 4).unwrap();
    let ddpg = DdpgConfig { actor_hidden: vec![16, 16], critic_hidden: vec![16, 16], ..DdpgConfig::default() };
    let agent = Agent::Ddpg(Box::new(Ddpg::new(ddpg, 4, 1, &mut rng)));
    TrainState::new(agent, env, &config(0, false, 0), 4, rng).unwrap()
}

fn run(config: &TrainConfig) -> (TrainState<PathFollowing>, Vec<EvalRecord>) {
    let mut s = state();
    let mut evals = Evals::default();
    trainer::train(&mut s, config, &mut evals).unwrap();
    (s, evals.0)
}

#[test]
fn episode_periods_evaluate_after_every_kth_episode_with_success_flags() {
    let (_, evals) = run(&config(2, false, 100));
    // After episodes 2, 4 and 6 (the last is also the end of the run: one evaluation).
    assert_eq!(evals.iter().map(|e| e.episode).collect::<Vec<_>>(), [2, 4, 6]);
    for e in &evals {
        assert_eq!(e.returns.len(), 2);
        assert_eq!(e.successes.len(), 2, "path following reports a success per episode");
        assert!(e.success_rate().is_some_and(|r| (0.0..=1.0).contains(&r)));
    }
}

#[test]
fn fixed_seeds_fly_the_same_episodes_each_time() {
    // No learning: the policy stays as initialised, so only the episodes' draws can differ.
    let (_, fixed) = run(&config(2, true, u64::MAX));
    assert!(fixed.windows(2).all(|w| w[0].returns == w[1].returns), "{fixed:?}");
    let (_, fresh) = run(&config(2, false, u64::MAX));
    assert_ne!(fresh[0].returns, fresh[1].returns, "fresh seeds draw other paths");
    assert_eq!(fresh[0].returns, fixed[0].returns, "the first evaluation uses the same seeds either way");
}

#[test]
fn evaluating_does_not_change_what_is_learned() {
    let (with, evals) = run(&config(1, true, 100));
    assert_eq!(evals.len(), 6);
    let (without, none) = run(&config(0, false, 100));
    assert_eq!(none.len(), 1, "the end of the run is evaluated");
    let bits = |s: &TrainState<PathFollowing>| s.agent.actor().params().iter().map(|p| p.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&with), bits(&without));
}
