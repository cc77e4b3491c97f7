//! Neural networks without a framework: the MLP, its kernels, the Adam optimiser, and the
//! critic steps the actor-critic learners share.

pub mod adam;
pub mod critic;
pub mod kernels;
pub mod mlp;

pub use adam::{Adam, AdamConfig};
pub use critic::{CriticPass, concat_rows, sizes};
pub use mlp::{Activation, LayerSpec, Mlp, Tape};
