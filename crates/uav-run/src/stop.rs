//! Stopping long work from outside: a token the caller owns.
//!
//! A training checks its token every step; once it is raised the run writes a checkpoint,
//! closes its logs, marks itself `interrupted` and returns. A grid of runs starts no new
//! run after it. The machinery never installs a signal handler itself: the command line
//! raises the token from its Ctrl-C handler, the Python package from its own check of
//! pending signals, a test from another thread. Because the token belongs to the caller, a
//! process can interrupt one training and start another with a fresh token.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A shared flag that asks work to stop. Clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct StopToken(Arc<AtomicBool>);

impl StopToken {
    /// A token that is not raised.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the work that holds a clone of this token to stop; returns whether it had
    /// been asked before (a front end may end the process on a second request).
    pub fn stop(&self) -> bool {
        self.0.swap(true, Ordering::SeqCst)
    }

    /// Whether stopping was asked.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// The flag itself, for a signal handler to raise (setting an atomic is all a handler
    /// may safely do).
    pub fn shared_flag(&self) -> Arc<AtomicBool> {
        self.0.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_flag_and_new_tokens_start_lowered() {
        let a = StopToken::new();
        let b = a.clone();
        assert!(!b.is_stopped());
        assert!(!a.stop());
        assert!(b.is_stopped() && a.stop());
        assert!(!StopToken::new().is_stopped());
    }
}
