//! `uav bench dynamics`: physics steps per second of every model, on one core.
//!
//! Each model is stepped in a closed loop for a fixed wall-clock time after a warm-up;
//! the state feeds back into the next step, so the compiler cannot hoist the work.

use std::fmt;
use std::hint::black_box;
use std::time::{Duration, Instant};

use nalgebra::{Vector3, Vector4};

/// One measured model.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// What was stepped, with its configuration.
    pub name: String,
    /// Steps per second.
    pub steps_per_s: f64,
    /// Nanoseconds per step.
    pub ns_per_step: f64,
}

/// The measurements with the machine they ran on.
#[derive(Debug, Clone)]
pub struct BenchReport {
    /// Logical cores of the machine (the benchmark itself uses one).
    pub cores: usize,
    /// The CPU model, from `/proc/cpuinfo` where available.
    pub cpu: String,
    /// One row per model.
    pub rows: Vec<BenchRow>,
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "machine: {} logical cores, {}; single thread", self.cores, self.cpu)?;
        writeln!(f, "{:<64} {:>16} {:>10}", "model (config)", "steps/s", "ns/step")?;
        for r in &self.rows {
            writeln!(f, "{:<64} {:>16.0} {:>10.1}", r.name, r.steps_per_s, r.ns_per_step)?;
        }
        Ok(())
    }
}

/// Times `step` (which performs `per_call` model steps) for about `seconds`.
pub fn measure(name: &str, seconds: f64, per_call: u64, mut step: impl FnMut()) -> BenchRow {
    let budget = Duration::from_secs_f64(seconds);
    let warm = Instant::now();
    while warm.elapsed() < budget / 10 {
        step();
    }
    let start = Instant::now();
    let mut calls = 0u64;
    loop {
        for _ in 0..64 {
            step();
        }
        calls += 64;
        if start.elapsed() >= budget {
            break;
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let steps = (calls * per_call) as f64;
    BenchRow { name: name.to_string(), steps_per_s: steps / elapsed, ns_per_step: elapsed * 1e9 / steps }
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

/// Measures every model for `seconds` each.
pub fn dynamics(seconds: f64) -> BenchReport {
    let mut rows = Vec::new();
    rows.extend(quadrotor_rows(seconds));
    rows.extend(fixed_wing_rows(seconds));
    rows.extend(formation_and_wind_rows(seconds));
    BenchReport { cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1), cpu: cpu_model(), rows }
}

fn quadrotor_rows(seconds: f64) -> Vec<BenchRow> {
    use uav_dynamics::control::quadrotor_cascade::{
        PositionController, PositionLoopConfig, QuadrotorCascade, QuadrotorCascadeConfig, Setpoint,
    };
    use uav_dynamics::models::quadrotor::{DEFAULT_DT_S, Quadrotor, QuadrotorInputs, QuadrotorState, Surface};
    use uav_dynamics::models::quadrotor_params::QuadrotorParams;
    let mut rows = Vec::new();
    for (label, params) in
        [("crazyflie2x", QuadrotorParams::crazyflie2x()), ("indoor_1kg", QuadrotorParams::indoor_1kg())]
    {
        let quad = Quadrotor::new(params).expect("built-in parameters are valid");
        let hover = quad.hover_rotor_speed();
        // Open loop: rotors commanded slightly off hover so the state keeps changing.
        let mut state = QuadrotorState::at_rest(Vector3::new(0.0, 0.0, -1.0), 0.0, hover);
        let inputs = QuadrotorInputs {
            rotor_speed_cmd: Vector4::new(hover * 1.001, hover, hover * 0.999, hover),
            wind_earth: Vector3::new(0.5, -0.2, 0.0),
        };
        rows.push(measure(&format!("quadrotor {label}: RK4 step, motors, drag, dt 1/240 s"), seconds, 1, || {
            quad.step(&mut state, black_box(&inputs), &Surface::NONE, DEFAULT_DT_S);
            if state.position.norm() > 1e3 {
                state = QuadrotorState::at_rest(Vector3::new(0.0, 0.0, -1.0), 0.0, hover);
            }
        }));
        // Closed loop: position loop, cascade and the step, as `uav sim quadrotor` runs them.
        let mut cascade = QuadrotorCascade::new(QuadrotorCascadeConfig::default(), &params).expect("valid");
        let mut position = PositionController::new(PositionLoopConfig::default()).expect("valid");
        let mut state = QuadrotorState::at_rest(Vector3::new(0.0, 0.0, -1.0), 0.0, hover);
        let mut k = 0u64;
        rows.push(measure(&format!("quadrotor {label}: position loop + cascade + RK4 step"), seconds, 1, || {
            k += 1;
            let target =
                if (k / 2400).is_multiple_of(2) { Vector3::new(1.0, 0.0, -1.5) } else { Vector3::new(0.0, 1.0, -1.0) };
            let accel = position.update(&state, &Setpoint::hover(target, 0.0), DEFAULT_DT_S);
            let out = cascade.update(&state, &accel, 0.0, DEFAULT_DT_S);
            let inputs = QuadrotorInputs::calm(out.rotor_speed_cmd);
            quad.step(&mut state, &inputs, &Surface::NONE, DEFAULT_DT_S);
        }));
    }
    rows
}

fn fixed_wing_rows(seconds: f64) -> Vec<BenchRow> {
    use nalgebra::{SVector, Vector2};
    use uav_dynamics::control::ftc_pid::{FtcPid, FtcPidConfig, FtcReference};
    use uav_dynamics::control::yaw_loop::{YawLoop, YawLoopConfig};
    use uav_dynamics::models::fixed_wing_lateral::{FixedWingLateral, FixedWingLateralConfig, LateralState};
    use uav_dynamics::models::fixed_wing_linear::{FixedWingLon, FixedWingLonConfig, lat_model, lon_model};
    let mut rows = Vec::new();
    // The bare discrete models: one x <- Ad x + Bd u on stack matrices.
    for (name, model) in [("lon (5.29-5.32)", lon_model()), ("lat (5.33-5.36)", lat_model())] {
        let d = model.discretize(0.05).expect("the printed models discretise");
        let mut x = SVector::<f64, 5>::from_element(0.01);
        let u = Vector2::new(0.001, -0.002);
        rows.push(measure(&format!("fixed-wing {name}: ZOH step, dt 0.05 s"), seconds, 1, || {
            x = d.step(&x, black_box(&u));
            // Both models have unstable or marginal modes: rescale instead of overflowing.
            if x.amax() > 1e6 {
                x /= 1e6;
            }
        }));
    }
    let pf = uav_dynamics::models::fixed_wing_lateral::path_following_model().discretize(0.01).expect("discretises");
    let mut x = SVector::<f64, 4>::from_element(0.01);
    let u = Vector2::new(0.001, -0.002);
    rows.push(measure("fixed-wing path-following (4.18-4.21): ZOH step, dt 0.01 s", seconds, 1, || {
        x = pf.step(&x, black_box(&u));
        if x.amax() > 1e6 {
            x /= 1e6;
        }
    }));
    // Closed loops as `uav sim` runs them.
    let mut plane = FixedWingLateral::new(FixedWingLateralConfig::default()).expect("valid");
    let mut yaw = YawLoop::new(YawLoopConfig::default()).expect("valid");
    let mut k = 0u64;
    rows.push(measure("fixed-wing path-following: yaw PID + ZOH + kinematics, dt 0.01 s", seconds, 1, || {
        k += 1;
        let psi_d = if (k / 1000).is_multiple_of(2) { 0.3 } else { -0.3 };
        let cmd = yaw.update(psi_d, &plane.state().x, 0.01);
        plane.step(&cmd);
        if plane.state().north_m.abs() > 1e7 {
            plane.reset(LateralState::at(0.0, 0.0, 0.0));
        }
    }));
    let mut lon = FixedWingLon::new(FixedWingLonConfig::default()).expect("valid");
    let mut pid = FtcPid::new(FtcPidConfig::default()).expect("valid");
    let reference = FtcReference::hold(0.0, 0.0, 20.0);
    rows.push(measure("fixed-wing lon: altitude PID + actuators + ZOH, dt 0.05 s", seconds, 1, || {
        let x = *lon.state();
        let cmd = pid.lon(&reference, &x, 0.05);
        lon.step(&cmd);
    }));
    rows
}

fn formation_and_wind_rows(seconds: f64) -> Vec<BenchRow> {
    use uav_dynamics::models::formation::{FollowerConfig, FollowerModel};
    use uav_dynamics::wind::dryden::{Dryden, DrydenConfig};
    use uav_dynamics::wind::gauss_markov::{GaussMarkovConfig, GaussMarkovWind};
    let mut rows = Vec::new();
    let model = FollowerModel::new(FollowerConfig::default()).expect("default config is valid");
    let start = FollowerModel::state(Vector3::new(0.0, 0.0, -100.0), 14.0, 0.3, 0.0);
    let mut x = start;
    let mut k = 0u64;
    rows.push(measure("formation follower: RK4 step of (4.24), dt 0.01 s", seconds, 1, || {
        k += 1;
        // A slow weave keeps heading and pitch changing.
        let a = Vector3::new(0.1, if (k / 500).is_multiple_of(2) { 2.0 } else { -2.0 }, 0.2);
        x = model.step(&x, black_box(&a), 0.01);
        if !x[0].is_finite() || x[0].abs() > 1e6 {
            x = start;
        }
    }));
    let mut gust = GaussMarkovWind::new(&GaussMarkovConfig::default(), 0.01, 1).expect("default config is valid");
    rows.push(measure("wind: Gauss-Markov gust step, 3 axes, dt 0.01 s", seconds, 1, || {
        black_box(gust.step());
    }));
    let mut dryden = Dryden::new(&DrydenConfig::default(), 0.01, 1).expect("default config is valid");
    rows.push(measure("wind: Dryden MIL-F-8785C step (u, v, w), dt 0.01 s", seconds, 1, || {
        black_box(dryden.step());
    }));
    rows
}

/// One row of `uav bench rl`.
#[derive(Debug, Clone)]
pub struct RlBenchRow {
    /// The configuration's name (`thesis`, `zoo`, `rltools`).
    pub config: &'static str,
    /// The algorithm.
    pub algo: &'static str,
    /// Network widths and batch size, spelled out.
    pub detail: String,
    /// Environment steps taken (one gradient update per step once learning starts).
    pub steps: u64,
    /// Gradient updates done.
    pub updates: u64,
    /// Wall-clock seconds of the whole loop (acting, storing, updating, final evaluation).
    pub wall_s: f64,
    /// Mean deterministic return over 10 evaluation episodes at the end.
    pub final_return: f64,
}

/// One configuration of the speed comparison.
#[derive(Debug, Clone, Copy)]
pub struct RlBenchConfig {
    /// Its name on the command line.
    pub name: &'static str,
    /// Hidden widths of every network.
    pub hidden: &'static [usize],
    /// Mini-batch size.
    pub batch: usize,
    /// Environment steps.
    pub steps: u64,
    /// Random steps before learning starts.
    pub learning_starts: u64,
    /// Polyak rate.
    pub tau: f32,
}

/// The three configurations: the thesis's, RL Zoo's and RLtools' own Pendulum setting.
pub const RL_CONFIGS: &[RlBenchConfig] = &[
    RlBenchConfig { name: "thesis", hidden: &[32, 32, 32], batch: 20, steps: 20_000, learning_starts: 100, tau: 0.003 },
    RlBenchConfig { name: "zoo", hidden: &[400, 300], batch: 100, steps: 20_000, learning_starts: 10_000, tau: 0.005 },
    RlBenchConfig { name: "rltools", hidden: &[64, 64], batch: 100, steps: 10_000, learning_starts: 1_000, tau: 0.005 },
];

/// Trains each algorithm in `algos` on Pendulum in each named configuration, single
/// thread, one update per environment step, and reports throughput and the return reached.
pub fn rl(configs: &[&str], algos: &[&str], seed: u64, mut on_row: impl FnMut(&RlBenchRow)) -> Vec<RlBenchRow> {
    use rand::SeedableRng;
    use uav_rl::agent::Agent;
    use uav_rl::algo::{Ddpg, DdpgConfig, Sac, SacConfig, Td3, Td3Config};
    use uav_rl::noise::NoiseConfig;
    use uav_rl::tasks::Pendulum;
    use uav_rl::trainer::{Silent, TrainConfig, TrainState, evaluate, train};

    let mut rows = Vec::new();
    for &RlBenchConfig { name, hidden, batch, steps, learning_starts: starts, tau } in
        RL_CONFIGS.iter().filter(|c| configs.contains(&c.name))
    {
        for &algo in algos {
            let train_cfg = TrainConfig {
                total_steps: steps,
                learning_starts: starts,
                batch_size: batch,
                buffer_size: 200_000,
                noise: NoiseConfig::Gaussian { sigma: 0.1 },
                eval_every: 0,
                checkpoint_every: 0,
                ..TrainConfig::default()
            };
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            // The Zoo row runs SAC as RL Zoo does: [256, 256] at batch 256, learning from
            // step 100 (SB3's default for SAC).
            let (hidden, batch, starts): (&[usize], usize, u64) =
                if algo == "sac" && name == "zoo" { (&[256, 256], 256, 100) } else { (hidden, batch, starts) };
            let train_cfg = TrainConfig { batch_size: batch, learning_starts: starts, ..train_cfg };
            let h = hidden.to_vec();
            let (agent, algo_name) = match algo {
                "ddpg" => {
                    let c = DdpgConfig {
                        actor_hidden: h.clone(),
                        critic_hidden: h,
                        tau,
                        gamma: 0.98,
                        ..DdpgConfig::default()
                    };
                    (Agent::Ddpg(Box::new(Ddpg::new(c, 3, 1, &mut rng))), "ddpg")
                }
                "sac" => {
                    let c = SacConfig {
                        actor_hidden: h.clone(),
                        critic_hidden: h,
                        tau,
                        gamma: 0.98,
                        ..SacConfig::default()
                    };
                    (Agent::Sac(Box::new(Sac::new(c, 3, 1, &mut rng))), "sac")
                }
                _ => {
                    let c = Td3Config {
                        actor_hidden: h.clone(),
                        critic_hidden: h,
                        tau,
                        gamma: 0.98,
                        ..Td3Config::default()
                    };
                    (Agent::Td3(Box::new(Td3::new(c, 3, 1, &mut rng))), "td3")
                }
            };
            let mut state =
                TrainState::new(agent, Pendulum::new(seed), &train_cfg, seed, rng).expect("bench configs are valid");
            let t0 = Instant::now();
            train(&mut state, &TrainConfig { eval_episodes: 1, ..train_cfg.clone() }, &mut Silent)
                .expect("training runs");
            let wall_s = t0.elapsed().as_secs_f64();
            let returns = evaluate(&mut state.agent, &state.env, 10, 2_000_000_000).expect("evaluation runs");
            let row = RlBenchRow {
                config: name,
                algo: algo_name,
                detail: format!("hidden {hidden:?}, batch {batch}, {steps} steps, learning starts {starts}"),
                steps,
                updates: steps.saturating_sub(starts),
                wall_s,
                final_return: returns.iter().sum::<f64>() / returns.len() as f64,
            };
            on_row(&row);
            rows.push(row);
        }
    }
    rows
}

impl RlBenchRow {
    /// Environment steps per second over the whole loop.
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.wall_s
    }

    /// Gradient updates per second over the whole loop.
    pub fn updates_per_s(&self) -> f64 {
        self.updates as f64 / self.wall_s
    }
}

impl fmt::Display for RlBenchRow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:<8} {:<5} {:>9.0} steps/s {:>9.0} updates/s {:>7.1} s  return {:>8.1}  ({})",
            self.config,
            self.algo,
            self.steps_per_s(),
            self.updates_per_s(),
            self.wall_s,
            self.final_return,
            self.detail
        )
    }
}

/// The machine line printed above benchmark tables.
pub fn machine_line() -> String {
    format!(
        "machine: {} logical cores, {}; single thread",
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        cpu_model()
    )
}
