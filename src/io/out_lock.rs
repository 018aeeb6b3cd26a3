//! One writer per output folder: a run holds an exclusive advisory lock (`flock`) on
//! `<out>/.granresp.lock` while it writes the folder, and the file names its process id. A
//! second run on the same folder is refused with that id; a lock whose holder has died is
//! released by the kernel, so a killed run never blocks the next one.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file's name inside an output folder.
pub const LOCK_NAME: &str = ".granresp.lock";

/// Why a folder could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds the lock.
    #[error(
        "{}: another granresp run (pid {pid}) is writing into this folder; wait for it to finish or use another --out",
        .dir.display()
    )]
    Held {
        /// The output folder.
        dir: PathBuf,
        /// The holder's process id as its lock file says (`?` if unreadable).
        pid: String,
    },
    /// The lock file cannot be created, read or written.
    #[error("{}: cannot lock the output folder: {source}", .path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
}

/// The held lock of an output folder; released (and the lock file removed) when dropped.
#[derive(Debug)]
pub struct OutLock {
    file: File,
    path: PathBuf,
}

impl OutLock {
    /// Locks the existing folder `dir` for this process, or says who holds it.
    pub fn acquire(dir: &Path) -> Result<OutLock, LockError> {
        let path = dir.join(LOCK_NAME);
        let io = |source| LockError::Io { path: path.clone(), source };
        loop {
            let mut file =
                OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut pid = String::new();
                    let _ = file.read_to_string(&mut pid);
                    let pid = pid.trim().to_string();
                    return Err(LockError::Held {
                        dir: dir.to_path_buf(),
                        pid: if pid.is_empty() { "?".into() } else { pid },
                    });
                }
                Err(TryLockError::Error(e)) => return Err(io(e)),
            }
            // The holder before us may have removed the file between our open and our lock:
            // then we locked a file nobody else sees, and must start over.
            if same_file(&file, &path) {
                file.set_len(0).map_err(io)?;
                file.rewind().map_err(io)?;
                writeln!(file, "{}", std::process::id()).map_err(io)?;
                return Ok(OutLock { file, path });
            }
        }
    }
}

/// True when `path` still names the open `file`.
fn same_file(file: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        true
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        // Remove while still holding the lock, so that nobody locks the old file afterwards
        // without noticing (see the check in `acquire`).
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_with_the_holders_pid_and_a_released_one_is_taken() {
        let dir = tempfile::tempdir().unwrap();
        let first = OutLock::acquire(dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join(LOCK_NAME)).unwrap();
        assert_eq!(text.trim(), std::process::id().to_string());
        match OutLock::acquire(dir.path()) {
            Err(LockError::Held { pid, .. }) => assert_eq!(pid, std::process::id().to_string()),
            other => panic!("second lock: {other:?}"),
        }
        drop(first);
        assert!(!dir.path().join(LOCK_NAME).exists(), "lock file left behind");
        let _again = OutLock::acquire(dir.path()).unwrap();
    }

    #[test]
    fn a_lock_file_left_by_a_dead_process_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        // What a killed run leaves: the file with its pid, but no lock held.
        std::fs::write(dir.path().join(LOCK_NAME), "999999999\n").unwrap();
        let _l = OutLock::acquire(dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join(LOCK_NAME)).unwrap();
        assert_eq!(text.trim(), std::process::id().to_string());
    }
}
