//! The forward pass of a trained uav policy that needs nothing: no `std`, no allocator,
//! no libm. Weights are borrowed (`&'static [f32]` in firmware, a loaded file on the host),
//! scratch is the caller's, and every operation's order is fixed, so a policy gives the
//! same bits on the host and on a flight controller's FPU.
//!
//! The host runtime (`uav-rl`'s `Policy::act`) does not call this crate: it runs the
//! training kernels, which pick fused multiply-adds and wider vectors per instruction set
//! and `tanh` from the platform's libm, and it must stay bit-identical to the live actor.
//! Instead this pass is generic over its [`Arithmetic`], and `uav-rl` checks it bit for
//! bit against `Policy::act` with the host's arithmetic plugged in; exported policies use
//! [`Reproducible`].
//!
//! The exporters of `uav-rl` embed this crate's source ([`SOURCES`]) in the Rust export,
//! so that an exported module is self-contained and runs exactly this code.
#![no_std]
#![deny(missing_docs)]

pub mod mlp;
pub mod tanh;

pub use mlp::{Activation, Arithmetic, DOT_OUTPUTS, Dense, Error, Head, MAX_LANES, Mlp, Reproducible, Sum};

/// The source of the modules above, `(module name, text)`, in an order in which each
/// refers only to earlier ones (`mlp` uses `super::tanh`).
pub const SOURCES: [(&str, &str); 2] = [("tanh", include_str!("tanh.rs")), ("mlp", include_str!("mlp.rs"))];
