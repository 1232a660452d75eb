//! An exclusive lock on a run folder, held by every process that writes into it (a run, a
//! resume, a merge into it), so that two processes can never append to one records file.
//!
//! The lock is the file `run.lock` in the folder, locked with the operating system's advisory
//! file lock ([`std::fs::File::try_lock`], `flock` on Unix). Taking the lock is one atomic call
//! of the kernel; the kernel drops the lock when the holder exits, however it exits (a
//! `kill -9` included), so a lock left by a killed process is never an obstacle: the next
//! writer takes it over. The holder writes its process id into the file, so that a refused
//! writer can name it; a pid found in a file whose lock is free is reported as stale.
//!
//! The file is never deleted (deleting a locked file would let a second process lock a new
//! file of the same name); releasing empties it.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// The lock file's name inside a run folder.
pub const LOCK_FILE: &str = "run.lock";

/// Why a run folder could not be locked.
#[derive(Debug, Error)]
pub enum RunLockError {
    /// Another live process holds the lock.
    #[error("{folder} is in use by another sain process{holder}; wait for it to finish or use another --out folder", holder = holder_text(*.pid))]
    Busy {
        /// The run folder.
        folder: PathBuf,
        /// The holder's process id, when it has written it yet.
        pid: Option<u32>,
    },
    /// The lock file could not be created, locked or written.
    #[error("cannot lock {path}: {source}")]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn holder_text(pid: Option<u32>) -> String {
    pid.map_or_else(String::new, |pid| format!(" (pid {pid})"))
}

/// A held run-folder lock; released when dropped.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
    file: File,
    stale_pid: Option<u32>,
}

impl RunLock {
    /// Locks the folder `dir` (which must exist) for this process, or fails with
    /// [`RunLockError::Busy`] naming the holder's pid.
    pub fn acquire(dir: &Path) -> Result<Self, RunLockError> {
        let path = dir.join(LOCK_FILE);
        let io = |source| RunLockError::Io {
            path: path.clone(),
            source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(RunLockError::Busy {
                    folder: dir.to_path_buf(),
                    pid: read_pid(&mut file),
                })
            }
            Err(TryLockError::Error(source)) => return Err(io(source)),
        }
        // The lock is ours: a pid still in the file belongs to a process that ended without
        // releasing it (killed).
        let stale_pid = read_pid(&mut file).filter(|&pid| pid != std::process::id());
        file.set_len(0).map_err(io)?;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        file.sync_data().map_err(io)?;
        Ok(Self {
            path,
            file,
            stale_pid,
        })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The pid of a killed process whose lock was taken over, if any.
    pub fn stale_pid(&self) -> Option<u32> {
        self.stale_pid
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // Best effort: the kernel releases the lock when the file is closed anyway.
        let _ = self.file.set_len(0);
        let _ = self.file.unlock();
    }
}

fn read_pid(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.seek(SeekFrom::Start(0)).ok()?;
    file.take(64).read_to_string(&mut text).ok()?;
    text.trim().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let held = RunLock::acquire(dir.path()).unwrap();
        // A second open file description in the same process conflicts like another process.
        let err = RunLock::acquire(dir.path()).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, RunLockError::Busy { pid: Some(p), .. } if p == std::process::id()),
            "{msg}"
        );
        assert!(
            msg.contains(&format!("pid {}", std::process::id())),
            "{msg}"
        );
        drop(held);
        let again = RunLock::acquire(dir.path()).unwrap();
        assert_eq!(again.stale_pid(), None);
    }

    #[test]
    fn a_stale_lock_file_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        // What a killed process leaves: its pid in an unlocked file.
        std::fs::write(dir.path().join(LOCK_FILE), "4000000\n").unwrap();
        let lock = RunLock::acquire(dir.path()).unwrap();
        assert_eq!(lock.stale_pid(), Some(4_000_000));
        let text = std::fs::read_to_string(lock.path()).unwrap();
        assert_eq!(text.trim(), std::process::id().to_string());
    }
}
