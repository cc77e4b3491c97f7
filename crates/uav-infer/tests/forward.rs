//! The forward pass against a plain f64 evaluation, its summation orders, heads and the
//! errors it returns instead of panicking.

use uav_infer::{Activation, Arithmetic, Dense, Error, Head, Mlp, Reproducible, Sum};

fn values(n: usize, seed: u32) -> Vec<f32> {
    let mut s = seed.wrapping_mul(2_654_435_761) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s >> 8) as f32 / (1u32 << 23) as f32 - 1.0
        })
        .collect()
}

struct Net {
    w: Vec<Vec<f32>>,
    b: Vec<Vec<f32>>,
    sizes: Vec<usize>,
}

impl Net {
    fn new(sizes: &[usize]) -> Self {
        let w = sizes.windows(2).enumerate().map(|(i, s)| values(s[0] * s[1], i as u32 + 1)).collect();
        let b = sizes.windows(2).enumerate().map(|(i, s)| values(s[1], i as u32 + 100)).collect();
        Self { w, b, sizes: sizes.to_vec() }
    }

    fn layers(&self, hidden: Activation, out: Activation) -> Vec<Dense<'_>> {
        let n = self.sizes.len() - 1;
        (0..n)
            .map(|i| Dense {
                inputs: self.sizes[i],
                outputs: self.sizes[i + 1],
                weight: &self.w[i],
                bias: &self.b[i],
                activation: if i + 1 == n { out } else { hidden },
                sum: Sum::for_outputs(self.sizes[i + 1]),
            })
            .collect()
    }

    fn reference(&self, obs: &[f32], hidden: Activation, out: Activation) -> Vec<f64> {
        let mut x: Vec<f64> = obs.iter().map(|&v| v as f64).collect();
        let n = self.sizes.len() - 1;
        for i in 0..n {
            let (ni, no) = (self.sizes[i], self.sizes[i + 1]);
            let act = if i + 1 == n { out } else { hidden };
            x = (0..no)
                .map(|o| {
                    let v = self.b[i][o] as f64 + (0..ni).map(|k| self.w[i][o * ni + k] as f64 * x[k]).sum::<f64>();
                    match act {
                        Activation::Relu => v.max(0.0),
                        Activation::Tanh => v.tanh(),
                        Activation::Identity => v,
                    }
                })
                .collect();
        }
        x
    }
}

#[test]
fn matches_an_f64_reference_for_both_summation_orders() {
    // Widths that take both orders and a lane tail (37 inputs into a 3-wide layer).
    let net = Net::new(&[9, 40, 37, 3]);
    let layers = net.layers(Activation::Tanh, Activation::Identity);
    let low = [-1.0f32; 3];
    let high = [1.0f32; 3];
    let mlp = Mlp { layers: &layers, head: Head::Deterministic, action_low: &low, action_high: &high };
    let mut scratch = vec![0.0; mlp.scratch_len()];
    let mut action = [0.0f32; 3];
    for s in 0..50 {
        let obs = values(9, 1000 + s);
        mlp.act::<Reproducible>(&obs, &mut scratch, &mut action).unwrap();
        let want = net.reference(&obs, Activation::Tanh, Activation::Identity);
        for (a, w) in action.iter().zip(&want) {
            assert!((*a as f64 - w).abs() < 1e-5 * (1.0 + w.abs()), "{a} vs {w}");
        }
    }
}

/// Sums the lanes the other way round: a pass that ignored `LANES` would not notice.
struct OneLane;
impl Arithmetic for OneLane {
    const LANES: usize = 1;
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        a * b + c
    }
    fn tanh(x: f32) -> f32 {
        uav_infer::tanh::tanh(x)
    }
}

#[test]
fn lanes_follow_the_arithmetic_and_the_order_is_the_documented_one() {
    let w: Vec<f32> = (0..19).map(|i| 1.0 + i as f32 * 1e-3).collect();
    let x: Vec<f32> = (0..19).map(|i| if i % 2 == 0 { 1e7 } else { -1e7 + 0.37 * i as f32 }).collect();
    let bias = [0.25f32];
    let layer =
        |sum| [Dense { inputs: 19, outputs: 1, weight: &w, bias: &bias, activation: Activation::Identity, sum }];
    let lanes = layer(Sum::Lanes);
    let chain = layer(Sum::Chain);
    let run = |layers: &[Dense<'_>], one_lane: bool| {
        let mlp = Mlp { layers, head: Head::Deterministic, action_low: &[0.0], action_high: &[1.0] };
        let mut scratch = [0.0; 2];
        let mut a = [0.0];
        if one_lane {
            mlp.act::<OneLane>(&x, &mut scratch, &mut a).unwrap();
        } else {
            mlp.act::<Reproducible>(&x, &mut scratch, &mut a).unwrap();
        }
        a[0]
    };
    // Eight lanes: lane l sums x[l] w[l] + x[l + 8] w[l + 8]; inputs 16..19 are the tail.
    let mut acc = [0.0f32; 8];
    for c in 0..2 {
        for l in 0..8 {
            acc[l] += x[c * 8 + l] * w[c * 8 + l];
        }
    }
    let tree = ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
    let tail = x[16] * w[16] + 0.0;
    let tail = x[17] * w[17] + tail;
    let tail = x[18] * w[18] + tail;
    assert_eq!(run(&lanes, false).to_bits(), (0.25 + (tree + tail)).to_bits());
    let mut chained = 0.25f32;
    for k in 0..19 {
        chained += x[k] * w[k];
    }
    assert_eq!(run(&chain, false).to_bits(), chained.to_bits());
    // These inputs cancel, so the orders disagree: the test above would catch a mix-up.
    assert_ne!(run(&lanes, false).to_bits(), run(&chain, false).to_bits());
    assert_ne!(run(&lanes, false).to_bits(), run(&lanes, true).to_bits());
}

#[test]
fn heads_and_physical_bounds() {
    let w = [1.0f32, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    let bias = [0.0f32; 4];
    let l =
        [Dense { inputs: 2, outputs: 4, weight: &w, bias: &bias, activation: Activation::Identity, sum: Sum::Lanes }];
    let mut scratch = [0.0; 8];
    // Argmax: outputs [x0, x1, x0, 0]; a tie between 0 and 2 goes to the lower index.
    let argmax = Mlp { layers: &l, head: Head::Argmax, action_low: &[], action_high: &[] };
    let mut a = [0.0];
    argmax.act_physical::<Reproducible>(&[0.5, 0.2], &mut scratch, &mut a).unwrap();
    assert_eq!(a, [0.0]);
    argmax.act::<Reproducible>(&[-0.5, -0.2], &mut scratch, &mut a).unwrap();
    assert_eq!(a, [3.0]);
    argmax.act::<Reproducible>(&[0.1, 0.2], &mut scratch, &mut a).unwrap();
    assert_eq!(a, [1.0]);
    // A squashed Gaussian with its log-deviations (full) or without (means only).
    let sgm = Mlp { layers: &l, head: Head::SquashedGaussianMean, action_low: &[-2.0, 0.0], action_high: &[2.0, 10.0] };
    let mut a = [0.0; 2];
    sgm.act::<Reproducible>(&[0.5, -0.25], &mut scratch, &mut a).unwrap();
    assert_eq!(a, [uav_infer::tanh::tanh(0.5), uav_infer::tanh::tanh(-0.25)]);
    sgm.act_physical::<Reproducible>(&[0.5, -0.25], &mut scratch, &mut a).unwrap();
    let t = [uav_infer::tanh::tanh(0.5), uav_infer::tanh::tanh(-0.25)];
    assert_eq!(a, [-2.0 + (t[0] + 1.0) * 0.5 * 4.0, (t[1] + 1.0) * 0.5 * 10.0]);
}

#[test]
fn bad_calls_are_errors() {
    let net = Net::new(&[3, 8, 2]);
    let layers = net.layers(Activation::Relu, Activation::Tanh);
    let mlp = Mlp { layers: &layers, head: Head::Deterministic, action_low: &[-1.0; 2], action_high: &[1.0; 2] };
    let mut scratch = [0.0; 16];
    let mut a = [0.0; 2];
    assert_eq!(mlp.scratch_len(), 16);
    assert_eq!(
        mlp.act::<Reproducible>(&[0.0; 4], &mut scratch, &mut a),
        Err(Error::Observation { expected: 3, got: 4 })
    );
    assert_eq!(
        mlp.act::<Reproducible>(&[0.0; 3], &mut scratch, &mut [0.0; 3]),
        Err(Error::Action { expected: 2, got: 3 })
    );
    assert_eq!(
        mlp.act::<Reproducible>(&[0.0; 3], &mut scratch[..15], &mut a),
        Err(Error::Scratch { needed: 16, got: 15 })
    );
    let broken = [layers[0], layers[0]];
    let bad = Mlp { layers: &broken, ..mlp };
    assert_eq!(bad.check(), Err(Error::Shape { layer: 1 }));
    let bounds = Mlp { action_low: &[-1.0], ..mlp };
    assert_eq!(bounds.check(), Err(Error::Bounds));
    assert_eq!(Mlp { layers: &[], ..mlp }.check(), Err(Error::Empty));
    assert!(mlp.act::<Reproducible>(&[0.1, 0.2, 0.3], &mut scratch, &mut a).is_ok());
    assert!(a.iter().all(|v| v.abs() <= 1.0));
}
