//! The advisory lock a training holds on its run directory for as long as it writes there,
//! so that two writers (two `--resume` of one directory, a `--force` onto a running one)
//! never interleave rows of `metrics.csv` or overwrite each other's checkpoints.
//!
//! The lock is an exclusive `flock`-style lock on `DIR/.uav-lock`, which holds the
//! holder's process id for the error message. The operating system releases it when the
//! holder exits in any way (`kill -9` included), so a stale file never blocks: the next
//! writer takes the lock and the file is removed when a holder finishes.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::{Result, RunError};

/// The lock file's name inside a run directory.
pub const LOCK_FILE: &str = ".uav-lock";

/// A held lock on a run directory; dropping it releases the lock and removes the file.
#[derive(Debug)]
pub struct RunLock {
    file: File,
    path: PathBuf,
}

fn held_by(dir: &Path, file: &mut File) -> RunError {
    let mut pid = String::new();
    let _ = file.read_to_string(&mut pid);
    let holder = match pid.trim() {
        "" => "another process".to_string(),
        p => format!("process {p}"),
    };
    RunError::usage(format!(
        "run directory '{}' is in use by {holder} (a training or resume writing there); wait for it to end or stop it first",
        dir.display()
    ))
}

impl RunLock {
    /// Takes the lock of `dir` (which must exist), or fails with a usage error naming the
    /// process that holds it. Never waits.
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| RunError::usage(format!("cannot create the lock file '{}': {e}", path.display())))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => return Err(held_by(dir, &mut file)),
            Err(TryLockError::Error(e)) => return Err(RunError::io(&path, e)),
        }
        file.set_len(0).map_err(|e| RunError::io(&path, e))?;
        file.seek(SeekFrom::Start(0)).map_err(|e| RunError::io(&path, e))?;
        write!(file, "{}", std::process::id()).map_err(|e| RunError::io(&path, e))?;
        file.flush().map_err(|e| RunError::io(&path, e))?;
        Ok(Self { file, path })
    }

    /// Fails, naming the holder, when another process holds the lock of `dir`; succeeds
    /// when it is free or `dir` has no lock file. Takes nothing (before `--force` clears
    /// the directory, which would remove a holder's lock file under it).
    pub fn check_free(dir: &Path) -> Result<()> {
        let path = dir.join(LOCK_FILE);
        let Ok(mut file) = OpenOptions::new().read(true).write(true).open(&path) else {
            return Ok(());
        };
        match file.try_lock() {
            Ok(()) => {
                let _ = file.unlock();
                Ok(())
            }
            Err(TryLockError::WouldBlock) => Err(held_by(dir, &mut file)),
            Err(TryLockError::Error(e)) => Err(RunError::io(&path, e)),
        }
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // Removed while still held, so no other process can have taken this file's lock.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_is_refused_with_the_first_ones_pid_and_the_file_goes_with_the_lock() {
        let dir = std::env::temp_dir().join(format!("uav-lock-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = RunLock::acquire(&dir).unwrap();
        // A lock on another open file description of the same file conflicts, as another
        // process's would.
        let e = RunLock::acquire(&dir).unwrap_err();
        assert!(e.is_usage() && e.to_string().contains(&format!("process {}", std::process::id())), "{e}");
        assert!(RunLock::check_free(&dir).is_err());
        drop(first);
        assert!(!dir.join(LOCK_FILE).exists());
        RunLock::check_free(&dir).unwrap();
        drop(RunLock::acquire(&dir).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
