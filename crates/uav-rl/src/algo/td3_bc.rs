//! TD3+BC's actor term (Fujimoto and Gu, 2021), which TD3 adds to its actor step when
//! `td3.bc_weight > 0`: the actor minimises
//!
//! `-(alpha / mean|Q1|) Q1(s, mu(s)) + |mu(s) - a|²`,
//!
//! `a` the replayed action, so the policy stays near the behaviour it learns from (the
//! landing task's polishing of a cloned actor, Algorithm 5). Dividing by `mean|Q1|`
//! (floored at 1e-6) makes `alpha` independent of the scale of the returns. Kept apart
//! from TD3 so that TD3's file reads as Algorithm 4 alone.

/// Turns TD3's actor objective into TD3+BC's.
///
/// On entry `d_action` (`[n, act]`) holds the gradient of `actor_loss = -mean Q1(s, mu(s))`
/// with respect to each action and `q` holds `Q1(s, mu(s))` of every row; `pi` are the
/// actor's actions `mu(s)` and `replayed` the batch's. On return `d_action` holds the
/// gradient of the combined loss, which is returned.
pub fn add_bc_term(
    bc_weight: f32,
    q: &[f32],
    pi: &[f32],
    replayed: &[f32],
    d_action: &mut [f32],
    actor_loss: f32,
) -> f32 {
    let n = q.len();
    let mean_abs_q = (q.iter().map(|q| q.abs()).sum::<f32>() / n as f32).max(1e-6);
    let lambda = bc_weight / mean_abs_q;
    let mut sq = 0.0;
    for (i, d) in d_action.iter_mut().enumerate() {
        let diff = pi[i] - replayed[i];
        sq += diff * diff;
        *d = lambda * *d + 2.0 * diff / n as f32;
    }
    lambda * actor_loss + sq / n as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cloning_term_pulls_toward_the_replayed_action() {
        // Q = [2, -2] gives mean|Q| = 2, so lambda = alpha / 2.
        let (q, pi, replayed) = ([2.0f32, -2.0], [0.5f32, -0.5], [0.0f32, 0.0]);
        let mut d = [-0.5f32, -0.5];
        let loss = add_bc_term(1.0, &q, &pi, &replayed, &mut d, 0.0);
        assert_eq!(d, [0.5 * -0.5 + 2.0 * 0.5 / 2.0, 0.5 * -0.5 + 2.0 * -0.5 / 2.0]);
        assert_eq!(loss, (0.25 + 0.25) / 2.0);
    }
}
