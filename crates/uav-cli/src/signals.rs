//! Ctrl-C (SIGINT), SIGTERM and SIGHUP stop the work of this process cleanly: the stop
//! token every run of the process holds is raised, and the run checkpoints, closes its logs
//! and marks itself `interrupted`. A second signal while that happens ends the process at
//! once with exit code [`INTERRUPTED`].

use std::sync::OnceLock;

use signal_hook::consts::signal::{SIGHUP, SIGINT, SIGTERM};
use uav_run::stop::StopToken;

/// The exit code of a command whose work was interrupted by a signal (128 + SIGINT, as a
/// shell reports Ctrl-C).
pub const INTERRUPTED: u8 = 130;

/// The process's stop token, with the handlers installed on first use.
pub fn stop_token() -> StopToken {
    static TOKEN: OnceLock<StopToken> = OnceLock::new();
    TOKEN
        .get_or_init(|| {
            let token = StopToken::new();
            for signal in [SIGINT, SIGTERM, SIGHUP] {
                // The shutdown goes first: it ends the process only when the flag is already
                // raised, that is on the second signal.
                let _ = signal_hook::flag::register_conditional_shutdown(
                    signal,
                    i32::from(INTERRUPTED),
                    token.shared_flag(),
                );
                let _ = signal_hook::flag::register(signal, token.shared_flag());
            }
            token
        })
        .clone()
}
