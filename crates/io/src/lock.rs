//! An exclusive lock on a directory, held by one process at a time: [`DirLock`].
//!
//! The lock is an OS advisory lock (`flock` on Unix, `LockFileEx` on Windows, through
//! [`File::try_lock`]) on the file [`LOCK_FILE`] inside the directory, so it is released when its
//! holder exits, however it exits (`kill -9` included): a lock file left behind never blocks
//! anyone. While the lock is held the file names the holder (`pid <pid> <purpose>`), so a refusal
//! can say who has the directory. The file itself stays (removing it would let a second process
//! lock a new file of the same name while a third still holds the old one).
//!
//! Nothing here is specific to sweeps: any command that must be alone in a directory can take a
//! `DirLock` on it.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The name of the lock file inside a locked directory.
pub const LOCK_FILE: &str = "axonjam.lock";

/// Why a directory could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process (or another `DirLock` of this one) holds the lock.
    #[error("{}", held_message(.dir, .holder.as_deref()))]
    Held {
        dir: PathBuf,
        /// The holder as its lock file names it (`pid 1234 axonjam sweep`), if it could be read.
        holder: Option<String>,
    },
    /// The directory or its lock file could not be created, opened or locked.
    #[error("cannot lock {}: {source}", .path.display())]
    Io { path: PathBuf, source: io::Error },
}

fn held_message(dir: &Path, holder: Option<&str>) -> String {
    let who = match holder {
        Some(h) => format!("another process ({h})"),
        None => "another process".to_string(),
    };
    format!(
        "{} is in use by {who}: wait for it to finish, or use another directory",
        dir.display()
    )
}

/// An exclusive lock on a directory, released when dropped or when the process ends.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    dir: PathBuf,
}

impl DirLock {
    /// Creates `dir` if needed and locks it for this process, recording `purpose` (e.g.
    /// `"axonjam sweep"`) and the process id in its lock file. Never waits: a directory locked by
    /// someone else gives [`LockError::Held`] at once.
    pub fn acquire(dir: &Path, purpose: &str) -> Result<DirLock, LockError> {
        let path = dir.join(LOCK_FILE);
        let io_err = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io_err)?;
        // Not truncated on open: a holder's line must survive until the lock is ours.
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io_err)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut text = String::new();
                let holder = file
                    .read_to_string(&mut text)
                    .ok()
                    .map(|_| text.trim().replace(['\n', '\r'], " "))
                    .filter(|t| !t.is_empty());
                return Err(LockError::Held {
                    dir: dir.to_path_buf(),
                    holder,
                });
            }
            Err(TryLockError::Error(e)) => return Err(io_err(e)),
        }
        let line = format!("pid {} {}\n", std::process::id(), purpose.trim());
        file.set_len(0)
            .and_then(|()| file.seek(SeekFrom::Start(0)))
            .and_then(|_| file.write_all(line.as_bytes()))
            .and_then(|()| file.flush())
            .map_err(io_err)?;
        Ok(DirLock {
            file,
            dir: dir.to_path_buf(),
        })
    }

    /// The locked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Clear the holder's line while the lock is still ours; closing the file releases it.
        let _ = self.file.set_len(0);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_holder_until_the_first_is_dropped() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("sweep");
        let first = DirLock::acquire(&dir, "axonjam sweep").unwrap();
        assert_eq!(first.dir(), dir);
        let e = DirLock::acquire(&dir, "axonjam sweep").unwrap_err();
        let LockError::Held { holder, .. } = &e else {
            panic!("{e}");
        };
        let pid = format!("pid {} axonjam sweep", std::process::id());
        assert_eq!(holder.as_deref(), Some(pid.as_str()));
        let msg = e.to_string();
        assert!(
            msg.contains(dir.to_str().unwrap()) && msg.contains(&pid),
            "{msg}"
        );
        assert_eq!(msg.lines().count(), 1, "{msg}");
        drop(first);
        assert_eq!(std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap(), "");
        let again = DirLock::acquire(&dir, "axonjam sweep").unwrap();
        drop(again);
    }

    #[test]
    fn a_stale_lock_file_does_not_block() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join(LOCK_FILE), "pid 999999999 axonjam sweep\n").unwrap();
        let lock = DirLock::acquire(tmp.path(), "axonjam sweep").unwrap();
        let text = std::fs::read_to_string(tmp.path().join(LOCK_FILE)).unwrap();
        assert_eq!(text, format!("pid {} axonjam sweep\n", std::process::id()));
        drop(lock);
    }
}
