//! Adam (Kingma & Ba, 2015) with bias correction, as `torch.optim.Adam` computes it.

use serde::{Deserialize, Serialize};

/// Adam's hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdamConfig {
    /// Learning rate. Default 1e-3 (the thesis's value for every network).
    pub lr: f32,
    /// Decay of the first-moment estimate. Default 0.9.
    pub beta1: f32,
    /// Decay of the second-moment estimate. Default 0.999.
    pub beta2: f32,
    /// Added to the root of the second moment. Default 1e-8.
    pub eps: f32,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self { lr: 1e-3, beta1: 0.9, beta2: 0.999, eps: 1e-8 }
    }
}

/// The optimiser state for one parameter vector: both moments and the step count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// The hyperparameters.
    pub config: AdamConfig,
    m: Vec<f32>,
    v: Vec<f32>,
    t: u64,
}

impl Adam {
    /// Fresh state for `n` parameters.
    pub fn new(config: AdamConfig, n: usize) -> Self {
        Self { config, m: vec![0.0; n], v: vec![0.0; n], t: 0 }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// One update of `params` with gradient `grad`. The bias-corrected step is computed
    /// as PyTorch does: `p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)`.
    pub fn step(&mut self, params: &mut [f32], grad: &[f32]) {
        debug_assert_eq!(params.len(), self.m.len());
        debug_assert_eq!(grad.len(), self.m.len());
        self.t += 1;
        let c = self.config;
        let bc1 = 1.0 - c.beta1.powi(self.t.min(i32::MAX as u64) as i32);
        let bc2_sqrt = (1.0 - c.beta2.powi(self.t.min(i32::MAX as u64) as i32)).sqrt();
        let step_size = c.lr / bc1;
        let coef = Coef { beta1: c.beta1, beta2: c.beta2, eps: c.eps, step_size, bc2_sqrt };
        match super::kernels::Isa::detected() {
            #[cfg(target_arch = "x86_64")]
            super::kernels::Isa::Avx512 | super::kernels::Isa::Avx2Fma => {
                x86::moments(coef, params, grad, &mut self.m, &mut self.v)
            }
            _ => moments(coef, params, grad, &mut self.m, &mut self.v),
        }
    }
}

/// The per-step constants of [`Adam::step`].
#[derive(Clone, Copy)]
struct Coef {
    beta1: f32,
    beta2: f32,
    eps: f32,
    step_size: f32,
    bc2_sqrt: f32,
}

/// Both moments and the parameters, element by element. Every operation is a separately
/// rounded IEEE multiply, add, divide or square root (Rust never fuses them), so the wider
/// vectors of [`x86::moments`] give the same bits as this baseline loop; the square root and
/// the division, a few cycles per vector, are why the width pays.
#[inline(always)]
fn moments(c: Coef, params: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32]) {
    for (((p, &g), m), v) in params.iter_mut().zip(grad).zip(m).zip(v) {
        *m = flush_subnormal(c.beta1 * *m + (1.0 - c.beta1) * g);
        *v = flush_subnormal(c.beta2 * *v + (1.0 - c.beta2) * g * g);
        *p -= c.step_size * *m / (v.sqrt() / c.bc2_sqrt + c.eps);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Coef;

    /// [`super::moments`] compiled for AVX2 (the kernels' detection has found it, and
    /// AVX-512 implies it): 8 lanes instead of SSE's 4.
    #[allow(unsafe_code)]
    pub(super) fn moments(c: Coef, params: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32]) {
        assert!(is_x86_feature_detected!("avx2"), "this CPU lacks AVX2");
        // SAFETY: `wide` needs the target feature avx2, which the assertion above has just
        // found on this CPU.
        unsafe { wide(c, params, grad, m, v) }
    }

    #[target_feature(enable = "avx2")]
    fn wide(c: Coef, params: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32]) {
        super::moments(c, params, grad, m, v);
    }
}

/// Zero for subnormal values, the value otherwise.
///
/// The moments of parameters whose gradient is zero for a while (dead ReLUs) decay into
/// the subnormal range, where every arithmetic operation takes a slow microcode path;
/// flushing them keeps an update several times faster. The step a subnormal moment would
/// contribute is below `lr * 1e-38 / eps`, i.e. nothing, so learning is unchanged. Written
/// as a select so the loop stays vectorised.
#[inline]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE { 0.0 } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_by_lr_times_sign() {
        // With bias correction the first step is lr * g / (|g| + eps') for every entry.
        let mut adam = Adam::new(AdamConfig::default(), 3);
        let mut p = [1.0f32, -2.0, 0.5];
        adam.step(&mut p, &[0.3, -4.0, 1e-3]);
        assert!((p[0] - (1.0 - 1e-3)).abs() < 1e-6);
        assert!((p[1] - (-2.0 + 1e-3)).abs() < 1e-6);
        assert!((p[2] - (0.5 - 1e-3 * 1e-3 / (1e-3 + 1e-8))).abs() < 1e-6);
    }

    #[test]
    fn subnormal_moments_are_flushed() {
        let mut adam = Adam::new(AdamConfig::default(), 1);
        let mut p = [0.0f32];
        adam.step(&mut p, &[1e-3]);
        // A thousand zero gradients decay m by 0.9^1000: far below the normal range.
        for _ in 0..1000 {
            adam.step(&mut p, &[0.0]);
        }
        assert_eq!(adam.m[0], 0.0);
        assert!(adam.v[0] > 0.0, "v decays by 0.999 per step and is still normal");
        assert!(p[0].is_finite());
    }

    #[test]
    fn wide_vectors_give_the_baseline_bits() {
        // Odd length: the vector loop's remainder runs too; gradients spanning many
        // magnitudes, some zero, so the subnormal flush is exercised.
        let n = 1001;
        let grad =
            |t: usize| -> Vec<f32> {
                (0..n)
                    .map(|i| {
                        if i % 13 == 0 {
                            0.0
                        } else {
                            ((i * 7 + t) as f32 * 0.37).sin() * 10f32.powi((i % 9) as i32 - 6)
                        }
                    })
                    .collect()
            };
        let c = AdamConfig::default();
        let mut a = Adam::new(c, n);
        let mut b = Adam::new(c, n);
        let mut pa: Vec<f32> = (0..n).map(|i| (i as f32 * 0.1).cos()).collect();
        let mut pb = pa.clone();
        for t in 0..50 {
            let g = grad(t);
            a.step(&mut pa, &g);
            // The baseline loop, whatever this CPU has.
            b.t += 1;
            let bc1 = 1.0 - c.beta1.powi(b.t as i32);
            let bc2_sqrt = (1.0 - c.beta2.powi(b.t as i32)).sqrt();
            let coef = Coef { beta1: c.beta1, beta2: c.beta2, eps: c.eps, step_size: c.lr / bc1, bc2_sqrt };
            moments(coef, &mut pb, &g, &mut b.m, &mut b.v);
        }
        assert!(pa.iter().zip(&pb).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(a.m.iter().zip(&b.m).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(a.v.iter().zip(&b.v).all(|(x, y)| x.to_bits() == y.to_bits()));
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut adam = Adam::new(AdamConfig { lr: 0.05, ..Default::default() }, 2);
        let mut p = [3.0f32, -1.5];
        for _ in 0..2000 {
            let g = [2.0 * (p[0] - 1.0), 20.0 * (p[1] + 0.5)];
            adam.step(&mut p, &g);
        }
        assert!((p[0] - 1.0).abs() < 1e-3 && (p[1] + 0.5).abs() < 1e-3, "{p:?}");
    }
}
