//! `tanh` in `f32` from the four basic operations only (`+ - * /`, each rounded once as
//! IEEE 754 requires), so that every machine computes the same bits without a libm: libm
//! implementations of `tanhf` differ from each other in the last bit, and a policy
//! checked against test vectors on the host must give the same actions on the flight
//! controller.
//!
//! Accuracy: within 1.56 ulp of the exact value over every `f32` (measured by this crate's
//! `tests/tanh.rs`, which asserts 2 ulp); 97.6 % of the results are correctly rounded.
//! The ranges:
//!
//! - `|x| < 2^-12`: `x` itself (the cubic term is below half an ulp);
//! - `|x| < 0.55`: `x + x z Q(z)`, `z = x²`, with `Q` a degree-4 polynomial fitted for
//!   relative error on that range (4.4e-9 before rounding to `f32`);
//! - `|x| < 9.1`: `1 - 2t / (1 + t)` with `t = e^{-2|x|}`, where the exponential is
//!   `2^-k e^{-r}`, `k` the nearest integer to `2|x| / ln 2`, `r` the rest (split
//!   `ln 2` in two so that `k ln 2` is exact in its high part) and `e^{-r}` its Taylor
//!   polynomial of degree 7 (truncation below 6e-9 for `|r| <= ln 2 / 2`);
//! - beyond: `±1` (`1 - tanh(9.1)` is below half an ulp of 1).
//!
//! The sign is restored at the end, so `tanh(-x) = -tanh(x)` exactly; NaN stays NaN.

// The constants are public so that the C exporter writes exactly these values.

/// `ln 2` rounded to 16 significant bits, so that `k * LN2_HI` is exact for `k < 256`.
pub const LN2_HI: f32 = 0.693_145_75;
/// `ln 2 - LN2_HI`.
pub const LN2_LO: f32 = 1.428_606_8e-6;
/// `1 / ln 2`.
pub const INV_LN2: f32 = core::f32::consts::LOG2_E;

/// The odd polynomial's coefficients, lowest degree first.
pub const Q: [f32; 5] = [-0.333_333_16, 0.133_325_86, -0.053_852_31, 0.021_071_678, -0.006_274_239];

/// `1 / n!` for `n = 0..8`: the Taylor polynomial of `e^s`.
pub const EXP_TAYLOR: [f32; 8] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0, 1.0 / 5040.0];

/// Below this, `tanh(x)` rounds to `x`.
pub const TINY: f32 = 1.0 / 4096.0;
/// Below this, the polynomial; above, the exponential form.
pub const SMALL: f32 = 0.55;
/// From here on, `tanh(x)` rounds to 1.
pub const SATURATED: f32 = 9.1;

/// The hyperbolic tangent of `x`, the same bits on every IEEE 754 machine.
pub fn tanh(x: f32) -> f32 {
    let a = if x < 0.0 { -x } else { x };
    let r = if a < TINY {
        a
    } else if a < SMALL {
        let z = a * a;
        let q = Q[0] + z * (Q[1] + z * (Q[2] + z * (Q[3] + z * Q[4])));
        a + a * (z * q)
    } else if a < SATURATED {
        let y = a + a;
        // `y < 18.2`, so `k <= 26` and the conversion is exact and in range.
        let k = (y * INV_LN2 + 0.5) as u32;
        let kf = k as f32;
        let s = (kf * LN2_HI - y) + kf * LN2_LO;
        // e^s, s = -r in [-ln 2 / 2, ln 2 / 2], by Horner.
        let c = EXP_TAYLOR;
        let e = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * (c[5] + s * (c[6] + s * c[7]))))));
        // 2^-k is exact: a power of two from an exact integer.
        let t = e / ((1u32 << k) as f32);
        1.0 - (t + t) / (1.0 + t)
    } else if a >= SATURATED {
        1.0
    } else {
        // NaN.
        return x;
    };
    if x < 0.0 { -r } else { r }
}
