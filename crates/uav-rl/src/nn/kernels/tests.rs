use super::*;

#[test]
fn dot_matches_f64_reference() {
    let a: Vec<f32> = (0..37).map(|i| (i as f32 * 0.7).sin()).collect();
    let b: Vec<f32> = (0..37).map(|i| (i as f32 * 0.3).cos()).collect();
    let want: f64 = a.iter().zip(&b).map(|(&x, &y)| x as f64 * y as f64).sum();
    assert!((dot(&a, &b) as f64 - want).abs() < 1e-5);
}

#[test]
fn forward_and_backward_agree_with_naive_loops() {
    let (batch, n_in, n_out) = (3, 11, 5);
    let x: Vec<f32> = (0..batch * n_in).map(|i| (i as f32 * 0.41).sin()).collect();
    let w: Vec<f32> = (0..n_out * n_in).map(|i| (i as f32 * 0.17).cos()).collect();
    let bias: Vec<f32> = (0..n_out).map(|i| i as f32 * 0.1).collect();
    let mut out = vec![0.0; batch * n_out];
    dense_forward(&x, &w, &bias, &mut out, batch, n_in, n_out);
    let delta: Vec<f32> = (0..batch * n_out).map(|i| (i as f32 * 0.9).sin()).collect();
    let mut gw = vec![0.0; n_out * n_in];
    let mut gb = vec![0.0; n_out];
    dense_backward_params(&x, &delta, &mut gw, &mut gb, batch, n_in, n_out);
    let mut dx = vec![0.0; batch * n_in];
    dense_backward_input(&delta, &w, &mut dx, batch, n_in, n_out);
    for b in 0..batch {
        for o in 0..n_out {
            let want: f64 =
                (0..n_in).map(|i| x[b * n_in + i] as f64 * w[o * n_in + i] as f64).sum::<f64>() + bias[o] as f64;
            assert!((out[b * n_out + o] as f64 - want).abs() < 1e-5);
        }
        for i in 0..n_in {
            let want: f64 = (0..n_out).map(|o| delta[b * n_out + o] as f64 * w[o * n_in + i] as f64).sum();
            assert!((dx[b * n_in + i] as f64 - want).abs() < 1e-5);
        }
    }
    for o in 0..n_out {
        for i in 0..n_in {
            let want: f64 = (0..batch).map(|b| delta[b * n_out + o] as f64 * x[b * n_in + i] as f64).sum();
            assert!((gw[o * n_in + i] as f64 - want).abs() < 1e-5);
        }
        let want: f64 = (0..batch).map(|b| delta[b * n_out + o] as f64).sum();
        assert!((gb[o] as f64 - want).abs() < 1e-5);
    }
}

/// Deterministic values in `[-1, 1)` with about a third exact zeros (like ReLU gradients).
fn values(n: usize, seed: u64) -> Vec<f32> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 40) as f32 / (1u64 << 24) as f32;
            if u < 0.3 { 0.0 } else { 2.0 * u - 1.0 }
        })
        .collect()
}

/// `|got - want| <= 1e-4 * sum |terms|` (relative to the scale of the sum, which stays
/// meaningful where terms cancel), with `want` and the scale in f64.
fn assert_close(got: f32, want: f64, scale: f64, what: &str) {
    assert!((got as f64 - want).abs() <= 1e-4 * scale.max(1e-30), "{what}: {got} vs {want} (scale {scale})");
}

/// Shapes that hit full tiles, every edge tile, both forward packings and `k > KC`.
// (9, 8, 16), (9, 16, 8) and (20, 32, 32): layers exactly one panel wide on each instruction
// set (8, 16, 32), whose `B` is read in place.
const SHAPES: [(usize, usize, usize); 14] = [
    (9, 8, 16),
    (9, 16, 8),
    (1, 3, 1),
    (5, 37, 2),
    (1, 64, 64),
    (3, 11, 5),
    (13, 1, 7),
    (20, 32, 32),
    (29, 17, 33),
    (100, 4, 64),
    (37, 300, 45),
    (300, 9, 70),
    (8, 200, 150),
    (4, 300, 100),
];

#[test]
fn every_isa_matches_an_f64_reference() {
    for isa in Isa::ALL.into_iter().filter(|isa| isa.is_available()) {
        for &(batch, n_in, n_out) in &SHAPES {
            let what = format!("{} {batch}x{n_in}x{n_out}", isa.name());
            let x = values(batch * n_in, 1);
            let w = values(n_out * n_in, 2);
            let bias = values(n_out, 3);
            let delta = values(batch * n_out, 4);
            let mut out = vec![f32::NAN; batch * n_out];
            dense_forward_on(isa, &x, &w, &bias, &mut out, batch, n_in, n_out);
            let mut gw = values(n_out * n_in, 5);
            let gw0 = gw.clone();
            let mut gb = values(n_out, 6);
            let gb0 = gb.clone();
            dense_backward_params_on(isa, &x, &delta, &mut gw, &mut gb, batch, n_in, n_out);
            let mut dx = vec![f32::NAN; batch * n_in];
            dense_backward_input_on(isa, &delta, &w, &mut dx, batch, n_in, n_out);
            for b in 0..batch {
                for o in 0..n_out {
                    let t = (0..n_in).map(|i| x[b * n_in + i] as f64 * w[o * n_in + i] as f64);
                    let (want, scale) = (t.clone().sum::<f64>() + bias[o] as f64, t.map(f64::abs).sum::<f64>());
                    assert_close(out[b * n_out + o], want, scale + bias[o].abs() as f64, &what);
                }
                for i in 0..n_in {
                    let t = (0..n_out).map(|o| delta[b * n_out + o] as f64 * w[o * n_in + i] as f64);
                    assert_close(dx[b * n_in + i], t.clone().sum(), t.map(f64::abs).sum(), &what);
                }
            }
            for o in 0..n_out {
                for i in 0..n_in {
                    let t = (0..batch).map(|b| delta[b * n_out + o] as f64 * x[b * n_in + i] as f64);
                    let g0 = gw0[o * n_in + i] as f64;
                    assert_close(
                        gw[o * n_in + i],
                        g0 + t.clone().sum::<f64>(),
                        g0.abs() + t.map(f64::abs).sum::<f64>(),
                        &what,
                    );
                }
                let t = (0..batch).map(|b| delta[b * n_out + o] as f64);
                let g0 = gb0[o] as f64;
                assert_close(gb[o], g0 + t.clone().sum::<f64>(), g0.abs() + t.map(f64::abs).sum::<f64>(), &what);
            }
        }
    }
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn repeated_calls_give_identical_bits() {
    for isa in Isa::ALL.into_iter().filter(|isa| isa.is_available()) {
        for &(batch, n_in, n_out) in &SHAPES {
            let x = values(batch * n_in, 7);
            let w = values(n_out * n_in, 8);
            let bias = values(n_out, 9);
            let delta = values(batch * n_out, 10);
            let run = || {
                let mut out = vec![0.0; batch * n_out];
                dense_forward_on(isa, &x, &w, &bias, &mut out, batch, n_in, n_out);
                let mut gw = vec![0.5; n_out * n_in];
                let mut gb = vec![0.5; n_out];
                dense_backward_params_on(isa, &x, &delta, &mut gw, &mut gb, batch, n_in, n_out);
                let mut dx = vec![0.0; batch * n_in];
                dense_backward_input_on(isa, &delta, &w, &mut dx, batch, n_in, n_out);
                [bits(&out), bits(&gw), bits(&gb), bits(&dx)]
            };
            assert_eq!(run(), run(), "{} {batch}x{n_in}x{n_out}", isa.name());
        }
    }
}

#[test]
fn a_row_gets_the_same_bits_alone_as_in_any_batch() {
    for isa in Isa::ALL.into_iter().filter(|isa| isa.is_available()) {
        for (n_in, n_out) in [(3, 64), (64, 64), (300, 400), (17, 1)] {
            let batch = 45;
            let x = values(batch * n_in, 11);
            let w = values(n_out * n_in, 12);
            let bias = values(n_out, 13);
            let delta = values(batch * n_out, 14);
            let mut out = vec![0.0; batch * n_out];
            dense_forward_on(isa, &x, &w, &bias, &mut out, batch, n_in, n_out);
            let mut dx = vec![0.0; batch * n_in];
            dense_backward_input_on(isa, &delta, &w, &mut dx, batch, n_in, n_out);
            for b in [0, 13, batch - 1] {
                let mut one = vec![0.0; n_out];
                dense_forward_on(isa, &x[b * n_in..][..n_in], &w, &bias, &mut one, 1, n_in, n_out);
                assert_eq!(bits(&one), bits(&out[b * n_out..][..n_out]), "{} forward {n_in}x{n_out}", isa.name());
                let mut one = vec![0.0; n_in];
                dense_backward_input_on(isa, &delta[b * n_out..][..n_out], &w, &mut one, 1, n_in, n_out);
                assert_eq!(bits(&one), bits(&dx[b * n_in..][..n_in]), "{} input {n_in}x{n_out}", isa.name());
            }
        }
    }
}

#[test]
fn empty_sums_give_the_start_values() {
    for isa in Isa::ALL.into_iter().filter(|isa| isa.is_available()) {
        for n_out in [1, 3, 40] {
            let bias: Vec<f32> = (0..n_out).map(|o| o as f32).collect();
            let mut out = vec![f32::NAN; 2 * n_out];
            dense_forward_on(isa, &[], &[], &bias, &mut out, 2, 0, n_out);
            assert_eq!(out, [bias.clone(), bias.clone()].concat());
            let mut dx: Vec<f32> = Vec::new();
            dense_backward_input_on(isa, &[], &[], &mut dx, 0, 0, n_out);
            let (mut gw, mut gb) = (vec![1.0; 3 * n_out], vec![2.0; n_out]);
            dense_backward_params_on(isa, &[], &[], &mut gw, &mut gb, 0, 3, n_out);
            assert!(gw.iter().all(|&g| g == 1.0) && gb.iter().all(|&g| g == 2.0));
            let mut dx = vec![f32::NAN; 6];
            dense_backward_input_on(isa, &[], &[], &mut dx, 2, 3, 0);
            assert_eq!(dx, [0.0; 6]);
        }
    }
}

#[test]
fn detection_is_cached_and_available() {
    assert_eq!(Isa::detected(), Isa::detected());
    assert!(Isa::detected().is_available());
    assert!(Isa::Portable.is_available());
}
