//! Small-sample statistics for comparisons over seeds: mean, sample standard deviation,
//! the 95 % confidence interval of a mean (Student's t) and of a difference of two means
//! (Welch's unequal-variance t), which is what "significant" means in the reports.

/// Two-sided 95 % quantiles `t_{0.975}` of Student's t for 1..=30 degrees of freedom.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
    2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

/// `t_{0.975}` for `dof` degrees of freedom. A fractional `dof` (Welch's) is rounded down,
/// which widens the interval a little: the conservative side. Past 30 the tabulated 40,
/// 60, 120 and infinity are interpolated in `1/dof`.
pub fn t975(dof: f64) -> f64 {
    if dof.is_nan() || dof < 1.0 {
        return f64::INFINITY;
    }
    let d = dof.floor();
    if d <= 30.0 {
        return T975[d as usize - 1];
    }
    let knots = [(30.0, 2.042), (40.0, 2.021), (60.0, 2.000), (120.0, 1.980), (f64::INFINITY, 1.960)];
    for w in knots.windows(2) {
        let ((d0, t0), (d1, t1)) = (w[0], w[1]);
        if d <= d1 {
            let (x0, x1, x) = (1.0 / d0, 1.0 / d1, 1.0 / d);
            return t0 + (t1 - t0) * (x0 - x) / (x0 - x1);
        }
    }
    1.960
}

/// The mean of a stream of values, summed in order; 0 for none (an empty column of a
/// report, not an error).
pub fn mean(v: impl IntoIterator<Item = f64>) -> f64 {
    let (s, n) = v.into_iter().fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

/// Mean and sample standard deviation (`n - 1`; 0 for one value, NaN for none).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / n;
    if v.len() == 1 {
        return (mean, 0.0);
    }
    (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// The mean and the half-width of its 95 % confidence interval (infinite for one value).
pub fn mean_ci95(v: &[f64]) -> (f64, f64) {
    let (mean, sd) = mean_sd(v);
    (mean, t975(v.len() as f64 - 1.0) * sd / (v.len() as f64).sqrt())
}

/// `mean(a) - mean(b)` and the half-width of its 95 % confidence interval by Welch's t
/// (Welch-Satterthwaite degrees of freedom). When neither sample varies the interval is
/// empty (half-width 0).
pub fn diff_ci95(a: &[f64], b: &[f64]) -> (f64, f64) {
    let ((ma, sa), (mb, sb)) = (mean_sd(a), mean_sd(b));
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let se = (va + vb).sqrt();
    if se == 0.0 {
        return (ma - mb, 0.0);
    }
    let dof = (va + vb).powi(2) / (va * va / (a.len() as f64 - 1.0) + vb * vb / (b.len() as f64 - 1.0));
    (ma - mb, t975(dof) * se)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Student's t density, and its CDF from 0 by Simpson's rule: an independent check of
    /// the table.
    fn cdf(t: f64, nu: f64) -> f64 {
        let ln_gamma = |x: f64| {
            // Lanczos (g = 7, n = 9).
            let c = [
                0.999_999_999_999_809_9,
                676.520_368_121_885_1,
                -1_259.139_216_722_402_8,
                771.323_428_777_653_1,
                -176.615_029_162_140_6,
                12.507_343_278_686_905,
                -0.138_571_095_265_720_12,
                9.984_369_578_019_572e-6,
                1.505_632_735_149_311_6e-7,
            ];
            let x = x - 1.0;
            let mut a = c[0];
            let t = x + 7.5;
            for (i, &ci) in c.iter().enumerate().skip(1) {
                a += ci / (x + i as f64);
            }
            0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
        };
        let k = (ln_gamma((nu + 1.0) / 2.0) - ln_gamma(nu / 2.0)).exp() / (nu * std::f64::consts::PI).sqrt();
        let f = |x: f64| k * (1.0 + x * x / nu).powf(-(nu + 1.0) / 2.0);
        let n = 20_000;
        let h = t / n as f64;
        let mut s = f(0.0) + f(t);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        0.5 + s * h / 3.0
    }

    #[test]
    fn the_table_is_the_975_quantile() {
        for nu in 1..=30 {
            let p = cdf(t975(nu as f64), nu as f64);
            assert!((p - 0.975).abs() < 2e-4, "dof {nu}: P(T < t) = {p}");
        }
        for nu in [35.0, 50.0, 90.0, 500.0] {
            let p = cdf(t975(nu), nu);
            assert!((p - 0.975).abs() < 3e-4, "dof {nu}: P(T < t) = {p}");
        }
        assert!((t975(2.7) - t975(2.0)).abs() < 1e-12, "fractional dof rounds down");
        assert_eq!(t975(0.5), f64::INFINITY);
    }

    #[test]
    fn intervals_of_known_samples() {
        let (m, h) = mean_ci95(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert!((m - 3.0).abs() < 1e-12);
        // sd = sqrt(2.5), t(4) = 2.776.
        assert!((h - 2.776 * 2.5f64.sqrt() / 5f64.sqrt()).abs() < 1e-12);
        // Equal sizes and variances: Welch's dof is 2 (n - 1), here 8.
        let (d, h) = diff_ci95(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!((d + 1.0).abs() < 1e-12);
        assert!((h - 2.306 * (2.0 * 2.5 / 5.0f64).sqrt()).abs() < 1e-12);
        assert_eq!(diff_ci95(&[1.0, 1.0], &[0.0, 0.0]), (1.0, 0.0));
        assert_eq!(mean_sd(&[4.0]), (4.0, 0.0));
    }
}
