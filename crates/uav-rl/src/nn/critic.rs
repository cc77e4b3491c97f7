//! What DDPG, TD3 and SAC share around a critic `Q(s, a)`: the layer widths of their
//! networks, the critic's input rows `[s | a]`, the regression of a critic toward a target,
//! and the gradient of `Q` with respect to the action, through which an actor learns.
//!
//! These are the steps every actor-critic update of the thesis repeats (Algorithms 3, 4
//! and 6); written once, each algorithm's file keeps only what makes it that algorithm.
//! Every floating-point operation happens in the order the algorithms had inline, so a run
//! gets the same bits.

use super::{Adam, Mlp, Tape};

/// The layer widths `[input, hidden.., output]` of a network.
pub fn sizes(input: usize, hidden: &[usize], output: usize) -> Vec<usize> {
    let mut s = vec![input];
    s.extend_from_slice(hidden);
    s.push(output);
    s
}

/// Writes `[a_row | b_row]` for each of `n` rows into `out` (a critic's input from states
/// and actions).
pub fn concat_rows(a: &[f32], da: usize, b: &[f32], db: usize, n: usize, out: &mut Vec<f32>) {
    out.clear();
    for r in 0..n {
        out.extend_from_slice(&a[r * da..(r + 1) * da]);
        out.extend_from_slice(&b[r * db..(r + 1) * db]);
    }
}

/// The buffers of one critic's forward and backward pass. They hold nothing from one
/// update to the next (checkpoints leave them out), so an update allocates nothing once
/// warm. A learner that needs two critics' passes alive at once (SAC's minimum over twin
/// critics) keeps one each.
#[derive(Debug, Clone, Default)]
pub struct CriticPass {
    /// The forward pass; its output is `Q` of every row after [`CriticPass::forward`].
    pub tape: Tape,
    /// The loss's gradient with respect to each row's `Q`.
    pub d_q: Vec<f32>,
    /// `|Q - y|` of every row of the last [`CriticPass::regress`], before its step.
    pub td_abs: Vec<f32>,
    d_in: Vec<f32>,
    grad: Vec<f32>,
}

impl CriticPass {
    /// `Q` of every row of `input` (`[n, obs + act]`).
    pub fn forward(&mut self, critic: &Mlp, input: &[f32]) -> &[f32] {
        critic.forward(input, input.len() / critic.inputs(), &mut self.tape);
        self.tape.output()
    }

    /// One regression step of `critic` toward `targets` on the rows `input`: the
    /// importance-weighted mean squared error `sum_i w_i (Q_i - y_i)² / n` is added to
    /// `loss` (a running sum, so twin critics' losses add up in one chain), its gradient
    /// is backpropagated and `opt` takes one step; [`CriticPass::td_abs`] receives each
    /// row's `|Q_i - y_i|` before the step (what prioritized replay ranks by).
    pub fn regress(
        &mut self,
        critic: &mut Mlp,
        opt: &mut Adam,
        input: &[f32],
        targets: &[f32],
        weights: &[f32],
        loss: &mut f32,
    ) {
        let n = targets.len();
        critic.forward(input, n, &mut self.tape);
        self.d_q.clear();
        self.td_abs.clear();
        for (i, (&q, &y)) in self.tape.output().iter().zip(targets).enumerate() {
            let err = q - y;
            self.td_abs.push(err.abs());
            *loss += weights[i] * err * err / n as f32;
            self.d_q.push(2.0 * weights[i] * err / n as f32);
        }
        self.grad.clear();
        self.grad.resize(critic.params().len(), 0.0);
        critic.backward(input, &mut self.tape, &self.d_q, Some(&mut self.grad), None);
        opt.step(critic.params_mut(), &self.grad);
    }

    /// The deterministic actor's objective through `critic`: on rows `input = [s | mu(s)]`,
    /// returns `-mean_i Q(s_i, mu(s_i))` and writes its gradient with respect to each row's
    /// action (`[n, act_dim]`) into `d_action`, ready for the actor's backward pass. `Q` of
    /// every row stays in [`CriticPass::tape`].
    pub fn ascend(&mut self, critic: &Mlp, input: &[f32], act_dim: usize, d_action: &mut Vec<f32>) -> f32 {
        let n = input.len() / critic.inputs();
        critic.forward(input, n, &mut self.tape);
        let loss = -self.tape.output().iter().sum::<f32>() / n as f32;
        self.d_q.clear();
        self.d_q.resize(n, -1.0 / n as f32);
        self.action_gradient(critic, input, act_dim, d_action);
        loss
    }

    /// After [`CriticPass::forward`] on `input`, the gradient of `sum_i d_q[i] Q(s_i, a_i)`
    /// with respect to each row's action, written into `d_action` (`[n, act_dim]`).
    pub fn action_gradient(&mut self, critic: &Mlp, input: &[f32], act_dim: usize, d_action: &mut Vec<f32>) {
        let width = self.input_gradient(critic, input);
        d_action.clear();
        for row in self.d_in.chunks_exact(width) {
            d_action.extend_from_slice(&row[width - act_dim..]);
        }
    }

    /// As [`CriticPass::action_gradient`], added into `d_action` (`[n, act_dim]`, sized
    /// by the caller): the gradient through a sum of critics' terms.
    pub fn add_action_gradient(&mut self, critic: &Mlp, input: &[f32], act_dim: usize, d_action: &mut [f32]) {
        let width = self.input_gradient(critic, input);
        for (row, d) in self.d_in.chunks_exact(width).zip(d_action.chunks_exact_mut(act_dim)) {
            for (d, &g) in d.iter_mut().zip(&row[width - act_dim..]) {
                *d += g;
            }
        }
    }

    /// Backpropagates `d_q` to the critic's input rows (into `d_in`); returns their width.
    fn input_gradient(&mut self, critic: &Mlp, input: &[f32]) -> usize {
        self.d_in.resize(input.len(), 0.0);
        critic.backward(input, &mut self.tape, &self.d_q, None, Some(&mut self.d_in));
        critic.inputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{Activation, AdamConfig};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn critic(rng: &mut ChaCha8Rng) -> Mlp {
        Mlp::new(&sizes(5, &[8, 8], 1), Activation::Relu, Activation::Identity, rng)
    }

    #[test]
    fn action_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let q = critic(&mut rng);
        let (n, od, ad) = (4, 3, 2);
        let obs: Vec<f32> = (0..n * od).map(|_| rng.random_range(-1.0..1.0)).collect();
        let act: Vec<f32> = (0..n * ad).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut input = Vec::new();
        concat_rows(&obs, od, &act, ad, n, &mut input);
        let mut pass = CriticPass::default();
        let mut d_action = Vec::new();
        let loss = pass.ascend(&q, &input, ad, &mut d_action);
        let objective = |act: &[f32]| {
            let mut input = Vec::new();
            concat_rows(&obs, od, act, ad, n, &mut input);
            let mut t = Tape::default();
            q.forward(&input, n, &mut t);
            -t.output().iter().map(|&v| f64::from(v)).sum::<f64>() / n as f64
        };
        assert!((objective(&act) - f64::from(loss)).abs() < 1e-5);
        let h = 1e-3;
        for k in 0..act.len() {
            let (mut up, mut down) = (act.clone(), act.clone());
            up[k] += h;
            down[k] -= h;
            let numeric = (objective(&up) - objective(&down)) / (2.0 * f64::from(h));
            assert!((numeric - f64::from(d_action[k])).abs() < 1e-3, "action {k}: {numeric} vs {}", d_action[k]);
        }
        // Adding the same gradient onto itself doubles it.
        let mut twice = d_action.clone();
        pass.add_action_gradient(&q, &input, ad, &mut twice);
        assert!(twice.iter().zip(&d_action).all(|(t, d)| *t == 2.0 * d));
    }

    #[test]
    fn regression_lowers_the_weighted_error_and_reports_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut q = critic(&mut rng);
        let mut opt = Adam::new(AdamConfig { lr: 1e-2, ..AdamConfig::default() }, q.params().len());
        let n = 16;
        let input: Vec<f32> = (0..n * 5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let targets: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let weights: Vec<f32> = (0..n).map(|i| 0.5 + i as f32 / n as f32).collect();
        let mut pass = CriticPass::default();
        let mut first = 0.0;
        pass.regress(&mut q, &mut opt, &input, &targets, &weights, &mut first);
        let by_hand: f32 = pass.td_abs.iter().zip(&weights).map(|(e, w)| w * e * e).sum::<f32>() / n as f32;
        assert!((by_hand - first).abs() < 1e-5 * (1.0 + first), "{by_hand} vs {first}");
        let mut last = 0.0;
        for _ in 0..50 {
            last = 0.0;
            pass.regress(&mut q, &mut opt, &input, &targets, &weights, &mut last);
        }
        assert!(last < 0.5 * first, "{first} -> {last}");
    }
}
