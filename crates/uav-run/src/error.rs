//! The run machinery's one error type. A front end maps it to what its users expect: the
//! command line to an exit code ([`RunError::is_usage`]: 2 for bad usage or bad input
//! files, 1 for failures while running), the Python package to an exception class.

use std::path::Path;

use uav_planner::PlannerError;
use uav_rl::RlError;

/// What went wrong in a run, an evaluation, a reproduction or a sweep.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad usage or a bad input file: the message says what, where (file, key, flag) and
    /// what is accepted.
    #[error("{0}")]
    Usage(String),
    /// A file or directory could not be read or written while running (the path is
    /// empty where the message or its context names the file).
    #[error("{}{message}", if path.is_empty() { String::new() } else { format!("{path}: ") })]
    Io {
        /// The file or directory.
        path: String,
        /// The operating system's or the format's message.
        message: String,
    },
    /// A failure of the learning crate (its kind says whether the input was bad).
    #[error(transparent)]
    Rl(#[from] RlError),
    /// A failure of the planner crate.
    #[error(transparent)]
    Planner(#[from] PlannerError),
    /// Anything else that stopped the work, said in words.
    #[error("{0}")]
    Failed(String),
    /// Stopping was asked (Ctrl-C, SIGTERM, SIGHUP) before every run of the work was
    /// complete; the message says how many and how to resume. The command line exits 130.
    #[error("{0}")]
    Interrupted(String),
    /// An error with what was being done when it happened.
    #[error("{context}: {source}")]
    Context {
        /// What was being done.
        context: String,
        /// What went wrong.
        source: Box<RunError>,
    },
}

/// The machinery's result type.
pub type Result<T, E = RunError> = std::result::Result<T, E>;

impl RunError {
    /// A usage error with this message.
    pub fn usage(message: impl Into<String>) -> Self {
        RunError::Usage(message.into())
    }

    /// A failure with this message.
    pub fn failed(message: impl Into<String>) -> Self {
        RunError::Failed(message.into())
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, e: impl std::fmt::Display) -> Self {
        RunError::Io { path: path.display().to_string(), message: e.to_string() }
    }

    /// This error, said to have happened while doing `context`.
    pub fn context(self, context: impl Into<String>) -> Self {
        RunError::Context { context: context.into(), source: Box::new(self) }
    }

    /// Whether the input was at fault (bad usage, a bad file or value), which the command
    /// line reports with exit code 2, rather than something failing while running.
    pub fn is_usage(&self) -> bool {
        match self {
            RunError::Usage(_) => true,
            RunError::Context { source, .. } => source.is_usage(),
            RunError::Io { .. }
            | RunError::Rl(_)
            | RunError::Planner(_)
            | RunError::Failed(_)
            | RunError::Interrupted(_) => false,
        }
    }

    /// Whether the work stopped because stopping was asked, resumable by running it again.
    pub fn is_interrupted(&self) -> bool {
        matches!(self.root(), RunError::Interrupted(_))
    }

    /// The innermost error, past every [`RunError::Context`].
    pub fn root(&self) -> &RunError {
        match self {
            RunError::Context { source, .. } => source.root(),
            other => other,
        }
    }

    /// This error as bad input: its message unchanged, its kind a usage error. For errors of
    /// the crates below whose cause is known to be the user's input here.
    pub fn as_usage(self) -> Self {
        match self {
            RunError::Usage(_) => self,
            RunError::Context { context, source } => RunError::Context { context, source: Box::new(source.as_usage()) },
            other => RunError::Usage(other.to_string()),
        }
    }
}

impl From<std::fmt::Error> for RunError {
    fn from(e: std::fmt::Error) -> Self {
        RunError::Failed(format!("formatting: {e}"))
    }
}

impl From<std::io::Error> for RunError {
    fn from(e: std::io::Error) -> Self {
        RunError::Io { path: String::new(), message: e.to_string() }
    }
}

impl From<uav_dynamics::DynamicsError> for RunError {
    fn from(e: uav_dynamics::DynamicsError) -> Self {
        RunError::Rl(RlError::from(e))
    }
}

// The sinks' libraries: their errors say what failed; the recorder adds which file.
impl From<mcap::McapError> for RunError {
    fn from(e: mcap::McapError) -> Self {
        RunError::Failed(format!("MCAP: {e}"))
    }
}

impl From<rerun::RecordingStreamError> for RunError {
    fn from(e: rerun::RecordingStreamError) -> Self {
        RunError::Failed(format!("Rerun: {e}"))
    }
}

impl From<rerun::SerializationError> for RunError {
    fn from(e: rerun::SerializationError) -> Self {
        RunError::Failed(format!("Rerun: {e}"))
    }
}

impl From<serde_json::Error> for RunError {
    fn from(e: serde_json::Error) -> Self {
        RunError::Failed(format!("JSON: {e}"))
    }
}

/// Attaches a description of what was being done to an error, as `anyhow`'s `context`
/// would, keeping the error's kind.
pub trait Context<T> {
    /// Adds `context` to the error.
    fn context(self, context: impl Into<String>) -> Result<T>;
    /// Adds the context `f` makes, only when there is an error.
    fn with_context<S: Into<String>>(self, f: impl FnOnce() -> S) -> Result<T>;
}

impl<T, E: Into<RunError>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl Into<String>) -> Result<T> {
        self.map_err(|e| e.into().context(context))
    }

    fn with_context<S: Into<String>>(self, f: impl FnOnce() -> S) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

/// Reads a file, naming it in the error.
pub fn read_to_string(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| RunError::io(path, format!("cannot read: {e}")))
}

/// Writes a file (not atomically: for files a crash may leave behind to be rewritten),
/// naming it in the error.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, bytes).map_err(|e| RunError::io(path, format!("cannot write: {e}")))
}

/// Creates a directory and its parents, naming it in the error.
pub fn create_dir_all(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(|e| RunError::io(path, format!("cannot create: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_keeps_the_kind_and_says_both() {
        let e = RunError::usage("bad key").context("config.toml");
        assert!(e.is_usage());
        assert_eq!(e.to_string(), "config.toml: bad key");
        let e = RunError::io(Path::new("/x/y"), "disk full").context("writing metrics");
        assert!(!e.is_usage());
        assert_eq!(e.to_string(), "writing metrics: /x/y: disk full");
        assert!(RunError::failed("boom").as_usage().is_usage());
    }
}
