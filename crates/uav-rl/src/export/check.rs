//! The no_std forward pass checked bit for bit against the host runtime.
//!
//! [`Policy::act`] runs the training kernels (`nn/kernels.rs`), whose arithmetic depends
//! on the instruction set: the portable kernels round each multiply and add, AVX2 and
//! AVX-512 fuse them, and the lanes of a narrow layer's dot product are 8 or 16 wide; all
//! take `tanh` from the platform's libm. [`Host`] is that arithmetic as a `uav-infer`
//! [`Arithmetic`], so `uav-infer`'s pass with it must give exactly the bits of
//! [`Policy::act`]: this is what proves that the exported pass has the host's structure
//! (layer order, summation order, head), leaving `tanh` and the fused rounding as the
//! only differences between an export and the host.

use uav_infer::Arithmetic;

use super::ExportNet;
use crate::error::{Result, RlError};
use crate::nn::kernels::{DOT_OUTPUTS, Isa};
use crate::policy::Policy;

// The two must choose the same summation order for a layer's width.
const _: () = assert!(uav_infer::DOT_OUTPUTS == DOT_OUTPUTS);

/// The host kernels' arithmetic: fused multiply-adds or not, `LANES` partial sums, libm's
/// `tanh`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Host<const FUSED: bool, const LANES: usize>;

impl<const FUSED: bool, const LANES: usize> Arithmetic for Host<FUSED, LANES> {
    const LANES: usize = LANES;
    #[inline]
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        if FUSED { a.mul_add(b, c) } else { a * b + c }
    }
    #[inline]
    fn tanh(x: f32) -> f32 {
        x.tanh()
    }
}

/// The action (in `[-1, 1]`, as [`Policy::act`]) that `uav-infer`'s pass computes for `obs`
/// with the arithmetic of `isa`'s kernels.
pub fn host_act(net: &ExportNet, isa: Isa, obs: &[f32], action: &mut [f32]) -> Result<()> {
    let mut scratch = vec![0.0; 2 * net.max_width()];
    net.with_mlp(|m| match isa {
        Isa::Portable => m.act::<Host<false, 8>>(obs, &mut scratch, action),
        Isa::Avx2Fma => m.act::<Host<true, 8>>(obs, &mut scratch, action),
        Isa::Avx512 => m.act::<Host<true, 16>>(obs, &mut scratch, action),
    })
    .map_err(|e| RlError::Internal(format!("uav-infer: {e}")))
}

/// Equal bits, except that `+0` and `-0` are one value (a ReLU may return either: the
/// host's `max(x, 0)` leaves the sign of a zero to the instruction).
pub fn same_bits(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0)
}

/// Checks that `uav-infer`'s pass with the host's arithmetic reproduces [`Policy::act`]
/// bit for bit on every observation (`observations` is `[n, obs_dim]`, row-major).
pub fn matches_host(net: &ExportNet, policy: &mut Policy, observations: &[f32]) -> Result<()> {
    let isa = Isa::detected();
    let n = net.action_dim();
    let (mut want, mut got) = (vec![0.0; n], vec![0.0; n]);
    for (i, obs) in observations.chunks_exact(net.obs_dim()).enumerate() {
        policy.act(obs, &mut want);
        host_act(net, isa, obs, &mut got)?;
        if let Some(j) = (0..n).find(|&j| !same_bits(want[j], got[j])) {
            return Err(RlError::Internal(format!(
                "the exported forward pass does not reproduce Policy::act ({} kernels): observation {i}, action {j}: {} vs {}",
                isa.name(),
                got[j],
                want[j]
            )));
        }
    }
    Ok(())
}
