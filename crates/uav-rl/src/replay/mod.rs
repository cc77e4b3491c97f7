//! Replay buffers.

pub mod dcrb;
pub mod derb;
pub mod memory;
pub mod prioritized;
pub mod sum_tree;
pub mod uniform;

pub use dcrb::{CapacityRule, Dcrb, DcrbConfig};
pub use derb::{Derb, DerbConfig};
pub use memory::{Memory, MemoryConfig};
pub use prioritized::{PrioritizedConfig, PrioritizedReplay, PriorityVariant};
pub use sum_tree::SumTree;
pub use uniform::{Batch, ReplayBuffer};

/// Working memory of a buffer's sampling, kept so that sampling allocates nothing once warm.
/// It holds no state: serde skips it and any two compare equal, so a restored buffer equals
/// the one saved.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    /// Slots being gathered.
    pub(crate) indices: Vec<usize>,
    /// Priority masses being searched for.
    pub(crate) masses: Vec<f64>,
    /// Tree nodes being recomputed.
    pub(crate) nodes: Vec<usize>,
    /// Rows gathered from a second buffer before they are appended to the caller's batch.
    pub(crate) batch: Batch,
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}
