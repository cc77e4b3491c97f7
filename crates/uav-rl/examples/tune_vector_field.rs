//! Chooses the vector-field baseline's gain on the path-following training missions, with
//! seeds apart from every evaluation's (evaluations use their own seeds, 0 and up):
//!
//!     cargo run --release -p uav-rl --example tune_vector_field [EPISODES] [SEED]
//!
//! Prints, per gain and drift filter, the mean over episodes of the mean and of the largest cross-track
//! error, and the share of effective episodes.

use uav_rl::eval::{Pilot, Unobserved, fly};
use uav_rl::tasks::path_following::baseline::VectorField;
use uav_rl::tasks::path_following::{PathFollowing, PathFollowingConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let episodes: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(30);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(50_000);
    println!("training missions, {episodes} episodes from seed {seed}");
    for (gain, tau) in
        [(0.02, 2.0), (0.05, 2.0), (0.1, 2.0), (0.2, 2.0), (0.3, 2.0), (0.5, 2.0), (0.1, 0.1), (0.1, 5.0)]
    {
        let mut env = PathFollowing::new(PathFollowingConfig::default(), seed).unwrap();
        let mut vf = VectorField::default();
        vf.gain_per_m = gain;
        vf.drift_tau_s = tau;
        let flown = fly(&mut env, Pilot::Baseline(Box::new(vf)), episodes, seed, &mut Unobserved, |_| {}).unwrap();
        let n = flown.len() as f64;
        let mean = flown.iter().map(|e| e.info.metrics[0]).sum::<f64>() / n;
        let max = flown.iter().map(|e| e.info.metrics[1]).sum::<f64>() / n;
        let ok = flown.iter().filter(|e| e.info.success == Some(true)).count() as f64 / n;
        println!(
            "k {gain:>5.2} /m, drift over {tau:>3.1} s: mean |e| {mean:6.2} m, max |e| {max:6.2} m, effective {:5.1} %",
            100.0 * ok
        );
    }
}
