//! The learners a checkpoint can hold, behind one type so checkpoints and policy files
//! treat them alike.
//!
//! [`Agent`] is a closed set on purpose: a checkpoint stores which algorithm it holds as
//! the variant's index, so the order of the variants is part of the file format (append
//! new ones at the end). Everything else about an algorithm is behind [`Learner`], which
//! `Agent` implements by handing each call to the algorithm it holds.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::algo::{Ddpg, Dqn, Sac, Td3};
pub use crate::learner::{Exploration, Learner, UpdateStats};
use crate::nn::Mlp;
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// An off-policy learner. Boxed: the learners are large and differ in size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Agent {
    /// DDPG (Algorithm 3).
    Ddpg(Box<Ddpg>),
    /// TD3 (Algorithm 4).
    Td3(Box<Td3>),
    /// SAC (Algorithm 6).
    Sac(Box<Sac>),
    /// DQN on a discrete action set (the thesis's point of comparison in section 4.1).
    Dqn(Box<Dqn>),
}

/// The one place that knows which variant holds which algorithm.
macro_rules! held {
    ($agent:expr, $a:ident => $body:expr) => {
        match $agent {
            Agent::Ddpg($a) => $body,
            Agent::Td3($a) => $body,
            Agent::Sac($a) => $body,
            Agent::Dqn($a) => $body,
        }
    };
}

impl Agent {
    /// The algorithm held, as a learner.
    pub fn learner(&self) -> &dyn Learner {
        held!(self, a => &**a)
    }

    /// The algorithm held, as a learner that can act and learn.
    pub fn learner_mut(&mut self) -> &mut dyn Learner {
        held!(self, a => &mut **a)
    }
}

impl Learner for Agent {
    fn name(&self) -> &'static str {
        self.learner().name()
    }

    fn discrete_actions(&self) -> bool {
        self.learner().discrete_actions()
    }

    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        self.learner_mut().act(obs, action);
    }

    fn exploration(&self) -> Exploration {
        self.learner().exploration()
    }

    fn explore(&mut self, obs: &[f32], action: &mut [f32], rng: &mut ChaCha8Rng) {
        self.learner_mut().explore(obs, action, rng);
    }

    fn update(&mut self, batch: &Batch, rng: &mut ChaCha8Rng, td_abs: &mut Vec<f32>) -> UpdateStats {
        self.learner_mut().update(batch, rng, td_abs)
    }

    fn reports_td(&self) -> bool {
        self.learner().reports_td()
    }

    fn actor(&self) -> &Mlp {
        self.learner().actor()
    }

    fn head(&self) -> PolicyHead {
        self.learner().head()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::AlgoConfig;
    use crate::env::Space;
    use rand::SeedableRng;

    #[test]
    fn checkpoints_tag_each_algorithm_by_its_variant_index() {
        // A checkpoint written before an algorithm was added must still load: the tags of
        // the existing variants never move.
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let (obs, boxed, discrete) =
            (Space::uniform_box(2, -1.0, 1.0), Space::uniform_box(1, -1.0, 1.0), Space::Discrete { n: 3 });
        for (tag, name) in [(0u8, "ddpg"), (1, "td3"), (2, "sac"), (3, "dqn")] {
            let space = if name == "dqn" { &discrete } else { &boxed };
            let agent = AlgoConfig::default_for(name).unwrap().build(&obs, space, &mut rng).unwrap();
            assert_eq!(agent.name(), name);
            let bytes = postcard::to_allocvec(&agent).unwrap();
            assert_eq!(bytes[0], tag, "{name}");
            let back: Agent = postcard::from_bytes(&bytes).unwrap();
            assert_eq!(back.actor().params(), agent.actor().params());
        }
    }
}
