//! Throughput of the dense-layer kernels, single-threaded, against the naive loops and the
//! matrixmultiply crate: GFLOP/s per shape (batch × in × out) and operation, then whole-network and
//! whole-TD3-update rates.
//!
//! `cargo run --release -p uav-rl --example gemm_bench [-- --quick] [--td3]`: `--quick`
//! takes fewer, shorter samples; `--td3` times only the TD3 updates. Every candidate is
//! checked against the naive loops before it is timed.

use std::hint::black_box;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uav_rl::algo::{Td3, Td3Config};
use uav_rl::nn::kernels::{self, Isa};
use uav_rl::nn::{Activation, Mlp, Tape};
use uav_rl::replay::{Batch, ReplayBuffer};

const BATCHES: [usize; 3] = [20, 100, 256];
const WIDTHS: [usize; 5] = [32, 64, 256, 300, 400];
/// The other layers of the pendulum and TD3 [400, 300] networks (batch, in, out).
const EXTRA: [(usize, usize, usize); 5] = [(100, 4, 64), (100, 64, 1), (256, 21, 400), (256, 400, 300), (256, 300, 1)];

/// One implementation of the three layer operations.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Candidate {
    Naive,
    MatrixMultiply,
    Ours(Isa),
}

impl Candidate {
    fn name(self) -> String {
        match self {
            Candidate::Naive => "naive".into(),
            Candidate::MatrixMultiply => "matrixmultiply".into(),
            Candidate::Ours(isa) => format!("ours/{}", isa.name()),
        }
    }
}

/// The operands of one layer, sized for `batch × n_in × n_out`.
#[derive(Debug)]
struct Layer {
    batch: usize,
    n_in: usize,
    n_out: usize,
    x: Vec<f32>,
    w: Vec<f32>,
    bias: Vec<f32>,
    delta: Vec<f32>,
    out: Vec<f32>,
    gw: Vec<f32>,
    gb: Vec<f32>,
    dx: Vec<f32>,
}

impl Layer {
    fn new(batch: usize, n_in: usize, n_out: usize) -> Self {
        let fill = |n: usize, s: f32| (0..n).map(|i| ((i as f32 + s) * 0.618).sin() * 0.5).collect::<Vec<f32>>();
        Self {
            batch,
            n_in,
            n_out,
            x: fill(batch * n_in, 1.0),
            w: fill(n_out * n_in, 2.0),
            bias: fill(n_out, 3.0),
            delta: fill(batch * n_out, 4.0),
            out: vec![0.0; batch * n_out],
            gw: vec![0.0; n_out * n_in],
            gb: vec![0.0; n_out],
            dx: vec![0.0; batch * n_in],
        }
    }

    fn flops(&self) -> f64 {
        2.0 * (self.batch * self.n_in * self.n_out) as f64
    }

    /// Runs operation `op` (0 forward, 1 parameter gradient, 2 input gradient) once.
    fn run(&mut self, cand: Candidate, op: usize) {
        let (b, i, o) = (self.batch, self.n_in, self.n_out);
        match (cand, op) {
            (Candidate::Naive, 0) => {
                kernels::naive::dense_forward(&self.x, &self.w, &self.bias, &mut self.out, b, i, o)
            }
            (Candidate::Naive, 1) => {
                kernels::naive::dense_backward_params(&self.x, &self.delta, &mut self.gw, &mut self.gb, b, i, o)
            }
            (Candidate::Naive, _) => kernels::naive::dense_backward_input(&self.delta, &self.w, &mut self.dx, b, i, o),
            (Candidate::Ours(isa), 0) => {
                kernels::dense_forward_on(isa, &self.x, &self.w, &self.bias, &mut self.out, b, i, o)
            }
            (Candidate::Ours(isa), 1) => {
                kernels::dense_backward_params_on(isa, &self.x, &self.delta, &mut self.gw, &mut self.gb, b, i, o)
            }
            (Candidate::Ours(isa), _) => {
                kernels::dense_backward_input_on(isa, &self.delta, &self.w, &mut self.dx, b, i, o)
            }
            (lib, 0) => {
                // out = bias, then out += x · wᵀ.
                for row in self.out.chunks_exact_mut(o) {
                    row.copy_from_slice(&self.bias);
                }
                let w_t = Strided { data: &self.w, rs: 1, cs: i };
                product(lib, b, i, o, Strided { data: &self.x, rs: i, cs: 1 }, w_t, true, &mut self.out, o);
            }
            (lib, 1) => {
                // gw += deltaᵀ · x, gb += column sums of delta.
                for row in self.delta.chunks_exact(o) {
                    self.gb.iter_mut().zip(row).for_each(|(g, &d)| *g += d);
                }
                let d_t = Strided { data: &self.delta, rs: 1, cs: o };
                product(lib, o, b, i, d_t, Strided { data: &self.x, rs: i, cs: 1 }, true, &mut self.gw, i);
            }
            (lib, _) => {
                let d = Strided { data: &self.delta, rs: o, cs: 1 };
                product(lib, b, o, i, d, Strided { data: &self.w, rs: i, cs: 1 }, false, &mut self.dx, i);
            }
        }
    }
}

/// Panics unless every candidate computes what the naive loops compute (to rounding).
fn check(candidates: &[Candidate], batch: usize, n_in: usize, n_out: usize) {
    let mut want = Layer::new(batch, n_in, n_out);
    (0..3).for_each(|op| want.run(Candidate::Naive, op));
    for &cand in candidates {
        let mut got = Layer::new(batch, n_in, n_out);
        (0..3).for_each(|op| got.run(cand, op));
        let pairs = [(&got.out, &want.out), (&got.gw, &want.gw), (&got.gb, &want.gb), (&got.dx, &want.dx)];
        for (name, (g, w)) in ["out", "gw", "gb", "dx"].iter().zip(pairs) {
            let err = g.iter().zip(w).map(|(a, b)| (a - b).abs() / (1.0 + b.abs())).fold(0.0f32, f32::max);
            assert!(err < 1e-3, "{} {batch}×{n_in}×{n_out}: {name} differs from the naive loops by {err}", cand.name());
        }
    }
}

/// A strided matrix: element `(r, c)` is `data[r * rs + c * cs]`.
#[derive(Debug, Clone, Copy)]
struct Strided<'a> {
    data: &'a [f32],
    rs: usize,
    cs: usize,
}

impl Strided<'_> {
    fn covers(&self, rows: usize, cols: usize) -> bool {
        rows == 0 || cols == 0 || (rows - 1) * self.rs + (cols - 1) * self.cs < self.data.len()
    }
}

/// `c = a · b` (`c += a · b` when `accumulate`), `a` `m × k`, `b` `k × n`, `c` row-major
/// with row stride `ldc`, through matrixmultiply on one thread.
#[allow(unsafe_code, clippy::too_many_arguments)]
fn product(
    lib: Candidate,
    m: usize,
    k: usize,
    n: usize,
    a: Strided<'_>,
    b: Strided<'_>,
    accumulate: bool,
    c: &mut [f32],
    ldc: usize,
) {
    assert!(a.covers(m, k) && b.covers(k, n) && (m == 0 || n == 0 || (m - 1) * ldc + n <= c.len()));
    let beta = if accumulate { 1.0 } else { 0.0 };
    match lib {
        // SAFETY: the assertion above keeps every element the strides reach inside its
        // slice; `c` is borrowed mutably and does not alias `a` or `b`.
        Candidate::MatrixMultiply => unsafe {
            matrixmultiply::sgemm(
                m,
                k,
                n,
                1.0,
                a.data.as_ptr(),
                a.rs as isize,
                a.cs as isize,
                b.data.as_ptr(),
                b.rs as isize,
                b.cs as isize,
                beta,
                c.as_mut_ptr(),
                ldc as isize,
                1,
            )
        },
        _ => unreachable!("not a matrix-product crate"),
    }
}

/// Best-of-`samples` seconds per call of `f`, each sample at least `min_sample` long.
fn best_seconds(samples: usize, min_sample: Duration, mut f: impl FnMut()) -> f64 {
    f();
    let mut reps = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        if t.elapsed() >= min_sample / 4 {
            break;
        }
        reps *= 2;
    }
    let reps = reps * 4;
    let mut best = f64::INFINITY;
    for _ in 0..samples {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / reps as f64);
    }
    best
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into())
}

fn random_batch(obs_dim: usize, act_dim: usize, n: usize, rng: &mut ChaCha8Rng) -> Batch {
    use rand::RngExt;
    let mut buffer = ReplayBuffer::new(obs_dim, act_dim, 10 * n);
    for _ in 0..10 * n {
        let obs: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let next: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let act: Vec<f32> = (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        buffer.push(&obs, &act, rng.random_range(-1.0..0.0), &next, false);
    }
    let mut batch = Batch::default();
    buffer.sample(n, rng, &mut batch);
    batch
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let only_td3 = std::env::args().any(|a| a == "--td3");
    let (samples, min_sample) = if quick { (3, Duration::from_millis(5)) } else { (7, Duration::from_millis(20)) };
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    println!("cpu: {} ({cores} cores); kernels run on one thread", cpu_model());
    let available: Vec<&str> = Isa::ALL.iter().filter(|i| i.is_available()).map(|i| i.name()).collect();
    println!("instruction sets: {} available, {} dispatched", available.join(", "), Isa::detected().name());

    if !only_td3 {
        layers(samples, min_sample);
    }
    td3_updates(samples, min_sample);
}

/// GFLOP/s per layer shape and candidate, then whole networks.
fn layers(samples: usize, min_sample: Duration) {
    let mut candidates = vec![Candidate::Naive, Candidate::MatrixMultiply];
    candidates.extend(Isa::ALL.into_iter().filter(|i| i.is_available()).map(Candidate::Ours));
    println!("\nGFLOP/s, best of {samples}; fwd = x·wᵀ+b, gW = δᵀ·x, dx = δ·w, layer = all three");
    print!("{:>15}", "batch×in×out");
    for c in &candidates {
        print!(" {:>24}", c.name());
    }
    println!();
    print!("{:>15}", "");
    for _ in &candidates {
        print!(" {:>5} {:>5} {:>5} {:>6}", "fwd", "gW", "dx", "layer");
    }
    println!();
    let shapes = BATCHES.iter().flat_map(|&b| WIDTHS.iter().map(move |&w| (b, w, w))).chain(EXTRA);
    for (batch, n_in, n_out) in shapes {
        check(&candidates, batch, n_in, n_out);
        let mut layer = Layer::new(batch, n_in, n_out);
        print!("{:>15}", format!("{batch}×{n_in}×{n_out}"));
        for &cand in &candidates {
            let secs: Vec<f64> = (0..3).map(|op| best_seconds(samples, min_sample, || layer.run(cand, op))).collect();
            let gf = |s: f64| layer.flops() / s * 1e-9;
            print!(
                " {:>5.1} {:>5.1} {:>5.1} {:>6.1}",
                gf(secs[0]),
                gf(secs[1]),
                gf(secs[2]),
                3.0 * gf(secs.iter().sum())
            );
            black_box((&layer.out, &layer.gw, &layer.dx));
        }
        println!();
    }

    println!("\nwhole networks on {} (forward + backward with parameter and input gradients):", Isa::detected().name());
    let nets: [(&str, Vec<usize>, Activation, usize); 3] = [
        ("thesis actor [32, 32, 32]", vec![18, 32, 32, 32, 4], Activation::Tanh, 20),
        ("pendulum critic [64, 64]", vec![4, 64, 64, 1], Activation::Identity, 100),
        ("TD3 critic [400, 300]", vec![21, 400, 300, 1], Activation::Identity, 256),
    ];
    for (name, sizes, output, batch) in nets {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mlp = Mlp::new(&sizes, Activation::Relu, output, &mut rng);
        let x: Vec<f32> = (0..batch * sizes[0]).map(|i| (i as f32 * 0.37).sin()).collect();
        let d_out = vec![0.01; batch * sizes[sizes.len() - 1]];
        let mut grad = vec![0.0; mlp.params().len()];
        let mut d_in = vec![0.0; x.len()];
        let mut tape = Tape::default();
        let flops: f64 = sizes.windows(2).map(|w| 6.0 * (batch * w[0] * w[1]) as f64).sum();
        let s = best_seconds(samples, min_sample, || {
            mlp.forward(&x, batch, &mut tape);
            mlp.backward(&x, &mut tape, &d_out, Some(&mut grad), Some(&mut d_in));
        });
        println!("  {name:<28} batch {batch:>3}: {:>8.1} µs, {:>6.1} GFLOP/s", s * 1e6, flops / s * 1e-9);
    }
}

/// Whole TD3 updates per second.
fn td3_updates(samples: usize, min_sample: Duration) {
    println!("\nTD3 updates (twin critics, actor every second update):");
    let configs: [(&str, Vec<usize>, usize); 2] =
        [("thesis [32, 32, 32]", vec![32, 32, 32], 20), ("[400, 300]", vec![400, 300], 256)];
    for (name, hidden, batch) in configs {
        let (obs_dim, act_dim) = (17, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let config = Td3Config { actor_hidden: hidden.clone(), critic_hidden: hidden, ..Td3Config::default() };
        let mut td3 = Td3::new(config, obs_dim, act_dim, &mut rng);
        let sample = random_batch(obs_dim, act_dim, batch, &mut rng);
        let s = best_seconds(samples, min_sample * 5, || {
            black_box(td3.update(&sample, &mut rng));
        });
        println!("  {name:<28} batch {batch:>3}: {:>8.1} µs per update, {:>8.0} updates/s", s * 1e6, 1.0 / s);
    }
}
