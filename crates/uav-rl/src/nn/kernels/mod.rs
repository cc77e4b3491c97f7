//! The dense-layer kernels behind [`super::Mlp`], single-threaded:
//!
//! - `dense_forward`: `out[batch, out] = x[batch, in] · wᵀ + bias`;
//! - `dense_backward_params`: `gw[out, in] += deltaᵀ · x`, `gb += Σ_b delta`;
//! - `dense_backward_input`: `dx[batch, in] = delta[batch, out] · w`.
//!
//! Each is a matrix product `C (+)= A·B` tiled for registers. The `B` operand is copied,
//! a block of at most [`KC`] rows at a time, into a panel a few vectors wide (zero-padded at
//! the right edge) that stays in L1 while every row tile of `A` passes over it; `A` is read
//! in place. A tile of `MR` rows of `C` by one panel accumulates in registers, one
//! multiply-add per element and `k`. Of the two ways to lay a product out, each kernel
//! takes the one with less packing and padding for its shape; a forward pass to at most
//! [`DOT_OUTPUTS`] outputs is a dot product per element instead.
//!
//! Determinism: every element of `C` is one chain of multiply-adds over `k` in ascending
//! order, started from its initial value (zero, the bias or the gradient so far); the
//! dot products of the narrow forward pass keep a fixed number of partial sums combined
//! in a fixed order. The choice between the two depends only on the layer's widths, and
//! neither depends on which tile or layout computes an element, so a row of a batch gets
//! the same bits as that row alone. The instruction set ([`Isa`]) is detected once per
//! process; AVX-512 and AVX2 round each multiply-add once (FMA), the portable code
//! twice, so bits can differ between machines, never between calls.

use std::cell::RefCell;
use std::sync::OnceLock;

/// Rows of `B` packed per block: a 12 × 32 tile's panel then fills 32 KiB of L1.
pub const KC: usize = 256;

/// Forward passes to at most this many outputs (a critic's value, a small action) take
/// one dot product per output, not a tile padded to a whole vector of outputs.
pub const DOT_OUTPUTS: usize = 4;

static DETECTED: OnceLock<Isa> = OnceLock::new();

/// The instruction set the kernels run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Isa {
    /// Any CPU: the compiler's baseline vectors, separate multiply and add; 4 × 8 tiles.
    Portable,
    /// x86-64 with AVX2 and FMA: 6 × 16 tiles in 16 `ymm` registers.
    Avx2Fma,
    /// x86-64 with AVX-512 (F, VL) and FMA: 12 × 32 tiles in 32 `zmm` registers.
    Avx512,
}

impl Isa {
    /// Every variant, slowest first.
    pub const ALL: [Isa; 3] = [Isa::Portable, Isa::Avx2Fma, Isa::Avx512];

    /// The instruction set the kernels use: the fastest this CPU has, or the one the
    /// environment variable `UAV_KERNELS` names (`portable`, `avx2` or `avx512`) when the
    /// CPU has it. Chosen on the first call and cached, so every later call in the process
    /// takes the same path.
    ///
    /// Results are bit-identical run to run on one instruction set; `portable` gives the
    /// same bits on every machine, at a third of the speed.
    pub fn detected() -> Isa {
        *DETECTED.get_or_init(|| {
            let fastest = Isa::ALL.into_iter().rev().find(|isa| isa.is_available()).unwrap_or(Isa::Portable);
            match std::env::var("UAV_KERNELS").ok().as_deref().map(str::trim) {
                Some("portable") => Isa::Portable,
                Some("avx2") if Isa::Avx2Fma.is_available() => Isa::Avx2Fma,
                Some("avx512") if Isa::Avx512.is_available() => Isa::Avx512,
                _ => fastest,
            }
        })
    }

    /// Fixes the instruction set for the rest of the process, before any kernel has run;
    /// returns the one in use when it is too late (or `self` is not available here).
    ///
    /// Learning tests pin [`Isa::Portable`] so that their trajectories, and the returns
    /// they assert, are the same on every machine.
    pub fn pin(self) -> Result<(), Isa> {
        if !self.is_available() {
            return Err(Isa::detected());
        }
        DETECTED.set(self).or_else(|_| if Isa::detected() == self { Ok(()) } else { Err(Isa::detected()) })
    }

    /// Whether this CPU can run `self`.
    pub fn is_available(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2Fma => x86::has_avx2_fma(),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => x86::has_avx512(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// A short name: `portable`, `avx2+fma` or `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::Avx2Fma => "avx2+fma",
            Isa::Avx512 => "avx512",
        }
    }
}

/// `out[b, o] = sum_i x[b, i] w[o, i] + bias[o]`, on [`Isa::detected`].
pub fn dense_forward(x: &[f32], w: &[f32], bias: &[f32], out: &mut [f32], batch: usize, n_in: usize, n_out: usize) {
    dense_forward_on(Isa::detected(), x, w, bias, out, batch, n_in, n_out);
}

/// `gw[o, i] += sum_b delta[b, o] x[b, i]` and `gb[o] += sum_b delta[b, o]`, on
/// [`Isa::detected`].
pub fn dense_backward_params(
    x: &[f32],
    delta: &[f32],
    gw: &mut [f32],
    gb: &mut [f32],
    batch: usize,
    n_in: usize,
    n_out: usize,
) {
    dense_backward_params_on(Isa::detected(), x, delta, gw, gb, batch, n_in, n_out);
}

/// `dx[b, i] = sum_o delta[b, o] w[o, i]`, on [`Isa::detected`].
pub fn dense_backward_input(delta: &[f32], w: &[f32], dx: &mut [f32], batch: usize, n_in: usize, n_out: usize) {
    dense_backward_input_on(Isa::detected(), delta, w, dx, batch, n_in, n_out);
}

/// [`dense_forward`] on a given instruction set. Panics if this CPU lacks it.
#[allow(clippy::too_many_arguments)]
pub fn dense_forward_on(
    isa: Isa,
    x: &[f32],
    w: &[f32],
    bias: &[f32],
    out: &mut [f32],
    batch: usize,
    n_in: usize,
    n_out: usize,
) {
    assert!(x.len() >= batch * n_in && w.len() >= n_out * n_in && bias.len() >= n_out && out.len() >= batch * n_out);
    let (x, w, bias, out) = (&x[..batch * n_in], &w[..n_out * n_in], &bias[..n_out], &mut out[..batch * n_out]);
    let job = if n_out <= DOT_OUTPUTS {
        Job::Dots(Dots { x, w, bias, out, n_in, n_out })
    } else if batch * (n_in + 4 * n_out) < n_out * n_in {
        // Few rows: pack `xᵀ` rather than `wᵀ` and compute `outᵀ = w · xᵀ`, whose
        // scattered stores cost about four packed elements each.
        Job::Product(Product {
            m: n_out,
            n: batch,
            k: n_in,
            a: View { data: w, rs: n_in, cs: 1 },
            b: View { data: x, rs: 1, cs: n_in },
            c: out,
            rsc: 1,
            csc: n_out,
            start: Start::RowBias(bias),
        })
    } else {
        Job::Product(Product {
            m: batch,
            n: n_out,
            k: n_in,
            a: View { data: x, rs: n_in, cs: 1 },
            b: View { data: w, rs: 1, cs: n_in },
            c: out,
            rsc: n_out,
            csc: 1,
            start: Start::ColBias(bias),
        })
    };
    run(isa, job);
}

/// [`dense_backward_params`] on a given instruction set. Panics if this CPU lacks it.
#[allow(clippy::too_many_arguments)]
pub fn dense_backward_params_on(
    isa: Isa,
    x: &[f32],
    delta: &[f32],
    gw: &mut [f32],
    gb: &mut [f32],
    batch: usize,
    n_in: usize,
    n_out: usize,
) {
    assert!(x.len() >= batch * n_in && delta.len() >= batch * n_out && gw.len() >= n_out * n_in);
    let gb = &mut gb[..n_out];
    for row in delta[..batch * n_out].chunks_exact(n_out.max(1)) {
        gb.iter_mut().zip(row).for_each(|(g, &d)| *g += d);
    }
    let product = if n_in <= 8 && n_out > n_in {
        // Narrow inputs: `gwᵀ += xᵀ · delta` fills whole vectors of outputs.
        Product {
            m: n_in,
            n: n_out,
            k: batch,
            a: View { data: x, rs: 1, cs: n_in },
            b: View { data: delta, rs: n_out, cs: 1 },
            c: gw,
            rsc: 1,
            csc: n_in,
            start: Start::C,
        }
    } else {
        Product {
            m: n_out,
            n: n_in,
            k: batch,
            a: View { data: delta, rs: 1, cs: n_out },
            b: View { data: x, rs: n_in, cs: 1 },
            c: gw,
            rsc: n_in,
            csc: 1,
            start: Start::C,
        }
    };
    run(isa, Job::Product(product));
}

/// [`dense_backward_input`] on a given instruction set. Panics if this CPU lacks it.
pub fn dense_backward_input_on(
    isa: Isa,
    delta: &[f32],
    w: &[f32],
    dx: &mut [f32],
    batch: usize,
    n_in: usize,
    n_out: usize,
) {
    assert!(delta.len() >= batch * n_out && w.len() >= n_out * n_in && dx.len() >= batch * n_in);
    run(
        isa,
        Job::Product(Product {
            m: batch,
            n: n_in,
            k: n_out,
            a: View { data: delta, rs: n_out, cs: 1 },
            b: View { data: w, rs: n_in, cs: 1 },
            c: dx,
            rsc: n_in,
            csc: 1,
            start: Start::Zero,
        }),
    );
}

pub mod naive;
mod tiles;

pub use naive::{axpy, dot};

/// A strided matrix: element `(i, j)` is `data[i * rs + j * cs]`.
#[derive(Debug, Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rs: usize,
    cs: usize,
}

/// What an element of `C` starts from before the products are added.
#[derive(Debug, Clone, Copy)]
enum Start<'a> {
    /// Zero (`C = A·B`).
    Zero,
    /// Its current value (`C += A·B`).
    C,
    /// `bias[j]` for column `j`.
    ColBias(&'a [f32]),
    /// `bias[i]` for row `i`.
    RowBias(&'a [f32]),
}

/// `C = start + A·B` with `A` `m × k`, `B` `k × n` and `C(i, j) = c[i * rsc + j * csc]`.
/// `A` is read in place and needs `rs == 1` or `cs == 1`.
#[derive(Debug)]
struct Product<'a> {
    m: usize,
    n: usize,
    k: usize,
    a: View<'a>,
    b: View<'a>,
    c: &'a mut [f32],
    rsc: usize,
    csc: usize,
    start: Start<'a>,
}

/// `out[b, o] = bias[o] + dot(x[b, ..], w[o, ..])`, all slices exactly sized.
#[derive(Debug)]
struct Dots<'a> {
    x: &'a [f32],
    w: &'a [f32],
    bias: &'a [f32],
    out: &'a mut [f32],
    n_in: usize,
    n_out: usize,
}

/// One kernel call.
#[derive(Debug)]
enum Job<'a> {
    Product(Product<'a>),
    Dots(Dots<'a>),
}

thread_local! {
    /// Scratch for the packed `B` panel and for edge tiles, reused by every call on this
    /// thread.
    static PANEL: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

fn run(isa: Isa, job: Job<'_>) {
    match &job {
        Job::Product(p) if p.m == 0 || p.n == 0 => return,
        Job::Product(p) if p.k == 0 => return empty_sum(job),
        Job::Dots(d) if d.n_in == 0 || d.n_out == 0 => return empty_sum(job),
        _ => {}
    }
    PANEL.with_borrow_mut(|panel| match isa {
        Isa::Portable => tiles::portable::run(job, panel),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2Fma => x86::avx2_fma(job, panel),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => x86::avx512(job, panel),
        #[cfg(not(target_arch = "x86_64"))]
        _ => panic!("the {} kernels need an x86-64 CPU", isa.name()),
    });
}

/// A job with nothing to add: every element is its start value.
fn empty_sum(job: Job<'_>) {
    match job {
        Job::Product(Product { m, n, c, rsc, csc, start, .. }) => {
            for i in 0..m {
                for j in 0..n {
                    let v = &mut c[i * rsc + j * csc];
                    match start {
                        Start::Zero => *v = 0.0,
                        Start::C => {}
                        Start::ColBias(b) => *v = b[j],
                        Start::RowBias(b) => *v = b[i],
                    }
                }
            }
        }
        Job::Dots(Dots { bias, out, n_out, .. }) if n_out > 0 => {
            out.chunks_exact_mut(n_out).for_each(|row| row.copy_from_slice(bias));
        }
        Job::Dots(_) => {}
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Job;
    use super::tiles::{avx2, avx512};

    pub(super) fn has_avx2_fma() -> bool {
        is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
    }

    pub(super) fn has_avx512() -> bool {
        has_avx2_fma() && is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512vl")
    }

    #[allow(unsafe_code)]
    pub(super) fn avx2_fma(job: Job<'_>, panel: &mut Vec<f32>) {
        assert!(has_avx2_fma(), "this CPU lacks AVX2 or FMA");
        // SAFETY: `avx2::run` needs the target features avx2 and fma, which the assertion
        // above has just found on this CPU.
        unsafe { avx2::run(job, panel) }
    }

    #[allow(unsafe_code)]
    pub(super) fn avx512(job: Job<'_>, panel: &mut Vec<f32>) {
        assert!(has_avx512(), "this CPU lacks AVX-512 F/VL, AVX2 or FMA");
        // SAFETY: `avx512::run` needs the target features avx512f, avx512vl, avx2 and fma,
        // which the assertion above has just found on this CPU.
        unsafe { avx512::run(job, panel) }
    }
}

#[cfg(test)]
mod tests;
