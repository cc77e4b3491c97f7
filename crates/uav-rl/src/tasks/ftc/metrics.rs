//! Tracking figures of one channel over an episode: RMSE, largest error, the largest error in
//! the transient (the [`TRANSIENT_S`] after the fault time), the RMSE after the transient, and
//! the recovery time after the fault time.
//!
//! The recovery time is how long after the fault time `t_f` the error last lies outside its
//! band: `t_last_out + dt - t_f`, 0 when it never leaves the band after `t_f`. A channel
//! still outside its band at the end has not recovered; its recovery time is then the whole
//! rest of the episode, `T - t_f`, and `recovered` is false. The same definition applies
//! without a fault (from the same `t_f`), so the figures of every scenario compare.

use serde::{Deserialize, Serialize};

/// The transient after the fault time whose largest error is a figure of its own (s): chapter
/// 5's plots show a fault's effect settle within about this.
pub const TRANSIENT_S: f64 = 10.0;

/// Running figures of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ChannelStats {
    sum_sq: f64,
    n: u64,
    max_abs: f64,
    max_transient: f64,
    sum_sq_late: f64,
    n_late: u64,
    last_out_s: Option<f64>,
    out_now: bool,
    end_s: f64,
}

/// The figures of a finished channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelFigures {
    /// Root mean square error over the episode.
    pub rmse: f64,
    /// Largest absolute error.
    pub max_error: f64,
    /// Largest absolute error from `t_f` to `t_f + TRANSIENT_S` (0 when the episode ends
    /// before `t_f`).
    pub max_transient: f64,
    /// Root mean square error from `t_f + late_after_s` on.
    pub rmse_late: f64,
    /// Recovery time (s) after `t_f` (see the module notes).
    pub recovery_s: f64,
    /// Whether the error ended within its band.
    pub recovered: bool,
}

impl ChannelStats {
    /// Adds the error `e` at time `t` (s); `late_s` starts the late RMSE, `band` is the
    /// recovery band.
    pub fn push(&mut self, e: f64, t: f64, fault_s: f64, late_s: f64, band: f64) {
        let a = e.abs();
        self.sum_sq += e * e;
        self.n += 1;
        self.max_abs = self.max_abs.max(a);
        if t >= fault_s - 1e-9 && t <= fault_s + TRANSIENT_S + 1e-9 {
            // NaN stays NaN here (f64::max would drop it): a diverged flight is no figure.
            self.max_transient =
                if a.is_nan() || self.max_transient.is_nan() { f64::NAN } else { self.max_transient.max(a) };
        }
        if t >= late_s - 1e-9 {
            self.sum_sq_late += e * e;
            self.n_late += 1;
        }
        // A NaN error counts as outside the band.
        self.out_now = a.is_nan() || a > band;
        if self.out_now && t >= fault_s - 1e-9 {
            self.last_out_s = Some(t);
        }
        self.end_s = t;
    }

    /// The figures so far, for fault time `fault_s`.
    pub fn figures(&self, fault_s: f64, dt: f64) -> ChannelFigures {
        let rms = |s: f64, n: u64| if n == 0 { 0.0 } else { (s / n as f64).sqrt() };
        let end = self.end_s;
        let (recovery_s, recovered) = if self.out_now {
            ((end - fault_s).max(0.0), false)
        } else {
            (self.last_out_s.map(|t| t + dt - fault_s).unwrap_or(0.0).max(0.0), true)
        };
        ChannelFigures {
            rmse: rms(self.sum_sq, self.n),
            max_error: self.max_abs,
            max_transient: self.max_transient,
            rmse_late: rms(self.sum_sq_late, self.n_late),
            recovery_s,
            recovered,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovery_is_the_last_exit_from_the_band_after_the_fault() {
        let dt = 0.5;
        let mut s = ChannelStats::default();
        // Out before the fault (ignored), in, out from 12 s to 13.5 s, in to the end at 20 s.
        for k in 1..=40 {
            let t = k as f64 * dt;
            let e = if t < 3.0 || (12.0..=13.5).contains(&t) { 5.0 } else { 0.5 };
            s.push(e, t, 10.0, 15.0, 2.0);
        }
        let f = s.figures(10.0, dt);
        assert_eq!(f.recovery_s, 13.5 + 0.5 - 10.0);
        assert!(f.recovered);
        assert_eq!(f.max_error, 5.0);
        assert_eq!(f.max_transient, 5.0, "12-13.5 s lies within 10 s of the fault");
        assert_eq!(f.rmse_late, 0.5);
        // Still out at the end: not recovered, the whole rest of the episode.
        s.push(9.0, 20.5, 10.0, 15.0, 2.0);
        let f = s.figures(10.0, dt);
        assert!(!f.recovered);
        assert_eq!(f.recovery_s, 10.5);
        assert_eq!(f.max_transient, 5.0, "20.5 s is past the transient");
    }

    #[test]
    fn the_transient_is_the_largest_error_in_the_ten_seconds_after_the_fault() {
        let mut s = ChannelStats::default();
        for (t, e) in [(9.9, 7.0), (10.0, 1.0), (15.0, -3.0), (20.0, 2.0), (20.1, 9.0)] {
            s.push(e, t, 10.0, 15.0, 2.0);
        }
        let f = s.figures(10.0, 0.1);
        assert_eq!((f.max_transient, f.max_error), (3.0, 9.0));
        let mut diverged = ChannelStats::default();
        diverged.push(f64::NAN, 12.0, 10.0, 15.0, 2.0);
        diverged.push(1.0, 13.0, 10.0, 15.0, 2.0);
        assert!(diverged.figures(10.0, 0.1).max_transient.is_nan());
    }
}
