//! The forward pass of a small MLP policy, from borrowed weights into caller-owned
//! scratch: no allocation, no `std`, no libm.
//!
//! The order of every floating-point operation is fixed here, because it decides the
//! result's bits. It is the order of the host runtime's kernels (`uav-rl`'s
//! `nn/kernels.rs`) for one observation, so that the two can be checked bit for bit:
//!
//! - a layer with more than [`DOT_OUTPUTS`] outputs computes each output as one chain
//!   that starts from the bias and adds the products in ascending input order
//!   ([`Sum::Chain`]);
//! - a narrower layer computes each output as a dot product in [`Arithmetic::LANES`]
//!   partial sums (lane `l` takes the inputs `l`, `l + LANES`, ... of the whole chunks),
//!   combined pairwise (lane `l` with lane `l + w/2` for halving widths `w`), plus the
//!   remaining inputs in one chain, then the bias added last ([`Sum::Lanes`]).
//!
//! What differs between machines is the arithmetic, a type parameter: whether a
//! multiply-add rounds once or twice, how many lanes, which `tanh`. [`Reproducible`] is
//! the one every exported policy uses; the host check supplies its own.

use core::fmt;

/// Layers to at most this many outputs take [`Sum::Lanes`], wider ones [`Sum::Chain`]
/// (the host kernels' `DOT_OUTPUTS`).
pub const DOT_OUTPUTS: usize = 4;

/// The most lanes an [`Arithmetic`] may have.
pub const MAX_LANES: usize = 16;

/// How a machine does the arithmetic of a forward pass.
pub trait Arithmetic {
    /// Partial sums of a [`Sum::Lanes`] dot product: a power of two, at most [`MAX_LANES`].
    const LANES: usize;
    /// `a * b + c`, rounded once (fused) or twice.
    fn mul_add(a: f32, b: f32, c: f32) -> f32;
    /// The hyperbolic tangent.
    fn tanh(x: f32) -> f32;
}

/// The arithmetic of exported policies: each multiply and each add rounded on its own,
/// eight lanes, [`super::tanh::tanh`]. Basic IEEE 754 operations only, so any
/// single-precision FPU (or a soft-float library) that does not contract `a * b + c` into
/// a fused multiply-add gives the same bits. It is the host's portable kernels' arithmetic
/// (`UAV_KERNELS=portable`) with a libm-free `tanh`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Reproducible;

impl Arithmetic for Reproducible {
    const LANES: usize = 8;
    #[inline(always)]
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        a * b + c
    }
    #[inline(always)]
    fn tanh(x: f32) -> f32 {
        super::tanh::tanh(x)
    }
}

/// The nonlinearity after a layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// `x` if `x > 0`, else `+0` (NaN becomes 0).
    Relu,
    /// [`Arithmetic::tanh`].
    Tanh,
    /// No nonlinearity.
    Identity,
}

/// The summation order of a layer's outputs (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sum {
    /// Bias first, then the products in ascending input order.
    Chain,
    /// Partial sums in lanes, combined pairwise, the rest in a chain, the bias last.
    Lanes,
}

impl Sum {
    /// The order the host kernels use for a layer of `outputs` outputs.
    pub const fn for_outputs(outputs: usize) -> Sum {
        if outputs <= DOT_OUTPUTS { Sum::Lanes } else { Sum::Chain }
    }
}

/// One dense layer: `y = activation(W x + b)`.
#[derive(Debug, Clone, Copy)]
pub struct Dense<'a> {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// The weight, `[outputs, inputs]` row-major (PyTorch's `nn.Linear` layout).
    pub weight: &'a [f32],
    /// The bias, `[outputs]`.
    pub bias: &'a [f32],
    /// The nonlinearity.
    pub activation: Activation,
    /// The summation order. It follows the layer's width in the trained network, which
    /// may be wider than `outputs` where an exporter kept only the outputs the head reads
    /// (a squashed Gaussian's means, not its log-deviations).
    pub sum: Sum,
}

/// How the last layer's outputs become an action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Head {
    /// The outputs are the action in `[-1, 1]` (the network ends in tanh).
    Deterministic,
    /// The first `action_dim` outputs are a Gaussian's means; the action is their tanh.
    SquashedGaussianMean,
    /// The action is the index of the largest output (lowest index on ties), as `f32`.
    Argmax,
}

/// What can be wrong with a call; nothing here panics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// A layer's weight or bias has the wrong length, or a layer's input width is not the
    /// previous layer's output width.
    Shape {
        /// The layer.
        layer: usize,
    },
    /// The network has no layer.
    Empty,
    /// The observation's length is not the first layer's input width.
    Observation {
        /// Accepted.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// The action's length does not match the head.
    Action {
        /// Accepted.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// The scratch is shorter than [`Mlp::scratch_len`].
    Scratch {
        /// Needed.
        needed: usize,
        /// Given.
        got: usize,
    },
    /// The action bounds do not have one entry per action (the last layer's width for a
    /// deterministic head, that or half of it for a squashed Gaussian).
    Bounds,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Shape { layer } => write!(f, "layer {layer}: weight, bias or input width do not fit"),
            Error::Empty => write!(f, "the network has no layer"),
            Error::Observation { expected, got } => write!(f, "observation of {got} values, expected {expected}"),
            Error::Action { expected, got } => write!(f, "action of {got} values, expected {expected}"),
            Error::Scratch { needed, got } => write!(f, "scratch of {got} values, needs {needed}"),
            Error::Bounds => write!(f, "action bounds need one low and one high value per action"),
        }
    }
}

/// A policy network: layers, head and the physical action bounds.
#[derive(Debug, Clone, Copy)]
pub struct Mlp<'a> {
    /// The layers, in order.
    pub layers: &'a [Dense<'a>],
    /// How the output becomes an action.
    pub head: Head,
    /// Physical lower bounds, one per action: an action `a` in `[-1, 1]` maps to
    /// `low + (a + 1) / 2 (high - low)`. Empty for [`Head::Argmax`].
    pub action_low: &'a [f32],
    /// Physical upper bounds.
    pub action_high: &'a [f32],
}

impl<'a> Mlp<'a> {
    /// Checks every shape once, so that the passes below need no further checks to stay
    /// in bounds.
    pub fn check(&self) -> Result<(), Error> {
        if self.layers.is_empty() {
            return Err(Error::Empty);
        }
        for (i, l) in self.layers.iter().enumerate() {
            let chained = i == 0 || self.layers[i - 1].outputs == l.inputs;
            let sized = l.inputs > 0 && l.outputs > 0 && l.weight.len() == l.inputs * l.outputs;
            if !chained || !sized || l.bias.len() != l.outputs {
                return Err(Error::Shape { layer: i });
            }
        }
        let out = self.layers[self.layers.len() - 1].outputs;
        let n = self.action_low.len();
        let fits = match self.head {
            Head::Argmax => true,
            Head::Deterministic => out == n,
            Head::SquashedGaussianMean => out == n || out == 2 * n,
        };
        if !fits || self.action_high.len() != n {
            return Err(Error::Bounds);
        }
        Ok(())
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inputs)
    }

    /// Action width: 1 for [`Head::Argmax`], else one per bound.
    pub fn action_dim(&self) -> usize {
        if self.head == Head::Argmax { 1 } else { self.action_low.len() }
    }

    /// The scratch a pass needs: two buffers of the widest layer.
    pub fn scratch_len(&self) -> usize {
        2 * self.layers.iter().map(|l| l.outputs).max().unwrap_or(0)
    }

    /// The last layer's outputs for `obs`, written to the front of `scratch`; returns them.
    pub fn forward<'s, A: Arithmetic>(&self, obs: &[f32], scratch: &'s mut [f32]) -> Result<&'s [f32], Error> {
        self.check()?;
        if obs.len() != self.obs_dim() {
            return Err(Error::Observation { expected: self.obs_dim(), got: obs.len() });
        }
        let needed = self.scratch_len();
        if scratch.len() < needed {
            return Err(Error::Scratch { needed, got: scratch.len() });
        }
        let (a, b) = scratch[..needed].split_at_mut(needed / 2);
        let mut cur: &mut [f32] = a;
        let mut next: &mut [f32] = b;
        let mut width = obs.len();
        for (i, l) in self.layers.iter().enumerate() {
            if i == 0 {
                dense::<A>(l, obs, &mut cur[..l.outputs]);
            } else {
                dense::<A>(l, &cur[..width], &mut next[..l.outputs]);
                core::mem::swap(&mut cur, &mut next);
            }
            width = l.outputs;
        }
        Ok(&cur[..width])
    }

    /// The action in `[-1, 1]` (an index for [`Head::Argmax`]), as the host's `Policy::act`.
    pub fn act<A: Arithmetic>(&self, obs: &[f32], scratch: &mut [f32], action: &mut [f32]) -> Result<(), Error> {
        let n = self.action_dim();
        if action.len() != n {
            return Err(Error::Action { expected: n, got: action.len() });
        }
        let out = self.forward::<A>(obs, scratch)?;
        match self.head {
            Head::Deterministic => action.copy_from_slice(&out[..n]),
            Head::SquashedGaussianMean => {
                for (a, &m) in action.iter_mut().zip(out) {
                    *a = A::tanh(m);
                }
            }
            Head::Argmax => {
                let mut best = 0;
                for (i, &v) in out.iter().enumerate().skip(1) {
                    if v > out[best] {
                        best = i;
                    }
                }
                action[0] = best as f32;
            }
        }
        Ok(())
    }

    /// The action in physical units (an index stays an index), as the host's
    /// `Policy::act_physical`.
    pub fn act_physical<A: Arithmetic>(
        &self,
        obs: &[f32],
        scratch: &mut [f32],
        action: &mut [f32],
    ) -> Result<(), Error> {
        self.act::<A>(obs, scratch, action)?;
        if self.head != Head::Argmax {
            for ((a, &lo), &hi) in action.iter_mut().zip(self.action_low).zip(self.action_high) {
                *a = lo + (*a + 1.0) * 0.5 * (hi - lo);
            }
        }
        Ok(())
    }
}

/// `y = activation(W x + b)` in the layer's summation order. Shapes were checked by
/// [`Mlp::check`]; slices are indexed through iterators, so nothing can go out of bounds.
fn dense<A: Arithmetic>(l: &Dense<'_>, x: &[f32], y: &mut [f32]) {
    for ((yo, w), &b) in y.iter_mut().zip(l.weight.chunks_exact(l.inputs.max(1))).zip(l.bias) {
        let v = match l.sum {
            Sum::Chain => {
                let mut acc = b;
                for (&xi, &wi) in x.iter().zip(w) {
                    acc = A::mul_add(xi, wi, acc);
                }
                acc
            }
            Sum::Lanes => b + lanes::<A>(x, w),
        };
        *yo = match l.activation {
            Activation::Relu => {
                if v > 0.0 {
                    v
                } else {
                    0.0
                }
            }
            Activation::Tanh => A::tanh(v),
            Activation::Identity => v,
        };
    }
}

/// The dot product of [`Sum::Lanes`].
fn lanes<A: Arithmetic>(x: &[f32], w: &[f32]) -> f32 {
    let n = A::LANES.clamp(1, MAX_LANES);
    let mut acc = [0.0f32; MAX_LANES];
    let whole = x.len() / n * n;
    for (cx, cw) in x[..whole].chunks_exact(n).zip(w[..whole].chunks_exact(n)) {
        for ((a, &xi), &wi) in acc.iter_mut().zip(cx).zip(cw) {
            *a = A::mul_add(xi, wi, *a);
        }
    }
    let mut width = n;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            acc[l] += acc[l + width];
        }
    }
    let mut tail = 0.0;
    for (&xi, &wi) in x[whole..].iter().zip(&w[whole..]) {
        tail = A::mul_add(xi, wi, tail);
    }
    acc[0] + tail
}
