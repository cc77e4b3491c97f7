//! The libm-free tanh: its error over every `f32` of the range where it computes
//! something, and its exact symmetries.

use uav_infer::tanh::tanh;

/// Distance from `got` to the exact `want`, in units of the last place of `f32` at `want`.
fn ulps(got: f32, want: f64) -> f64 {
    let w = want as f32;
    let ulp = (f32::from_bits(w.abs().to_bits() + 1) - w.abs()) as f64;
    (got as f64 - want).abs() / ulp
}

#[test]
fn within_two_ulp_of_the_exact_value_for_every_float() {
    // Every float from 2^-14 to 10 (release builds); a sample of one in 61 in debug builds.
    let (lo, hi) = ((2.0f32).powi(-14).to_bits(), 10.0f32.to_bits());
    let step = if cfg!(debug_assertions) { 61 } else { 1 };
    let (mut worst, mut at, mut exact, mut n) = (0.0f64, 0.0f32, 0u64, 0u64);
    for bits in (lo..=hi).step_by(step) {
        let x = f32::from_bits(bits);
        let e = ulps(tanh(x), (x as f64).tanh());
        if e > worst {
            (worst, at) = (e, x);
        }
        exact += u64::from(tanh(x) == (x as f64).tanh() as f32);
        n += 1;
    }
    assert!(worst <= 2.0, "{worst} ulp at {at:e}");
    // Most results are correctly rounded: the bound is rarely reached.
    assert!(exact as f64 > 0.9 * n as f64, "{exact} of {n} correctly rounded");
    eprintln!("tanh: worst {worst:.3} ulp at {at:e}; {exact} of {n} correctly rounded");
}

#[test]
fn odd_saturating_and_nan_preserving() {
    for x in [1e-30f32, 1e-5, 0.1, 0.549, 0.55, 0.551, 1.0, 3.7, 9.09, 9.1, 20.0, f32::MAX] {
        assert_eq!(tanh(-x).to_bits(), (-tanh(x)).to_bits(), "{x}");
    }
    assert_eq!(tanh(0.0).to_bits(), 0.0f32.to_bits());
    assert_eq!(tanh(-0.0).to_bits(), (-0.0f32).to_bits());
    assert_eq!(tanh(9.1), 1.0);
    assert_eq!(tanh(f32::INFINITY), 1.0);
    assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
    assert!(tanh(f32::NAN).is_nan());
    // Monotone across the seams between the three ranges.
    for seam in [1.0f32 / 4096.0, 0.55, 9.1] {
        let mut prev = tanh(seam * 0.999);
        let mut x = seam * 0.999;
        while x < seam * 1.001 {
            x = f32::from_bits(x.to_bits() + 1);
            let y = tanh(x);
            assert!(y >= prev, "not monotone at {x:e}: {y} < {prev}");
            prev = y;
        }
    }
}
