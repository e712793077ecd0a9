//! The exclusive lock of an output folder: `DIR/.multicruise.lock`, held with `flock` for as
//! long as a `run`, `cycle` or `suite` writes into DIR.
//!
//! The file names its holders (`pid <n> <command>` lines). A second writer gets an error naming
//! the folder and the holder's pid. A supervised run passes the lock's open file to its worker,
//! so the lock is held until the last of the two processes is gone: a worker orphaned by a
//! killed parent still holds it, and [`reclaim`] (used by a suite on the run folders of a dead
//! predecessor) stops such orphans before the folder is written again.

use std::fs::File;
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Name of the lock file inside the locked folder.
pub const LOCK_FILE: &str = ".multicruise.lock";

/// Errors of locking an output folder.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error(
        "output folder {dir} is in use by another multicruise process ({holder}); \
         wait for it to finish or choose another --out"
    )]
    Busy { dir: PathBuf, holder: String },
    #[error(
        "cannot lock output folder {dir}: {}",
        super::atomic::describe_io(source)
    )]
    Io {
        dir: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "output folder {dir} is still locked by {holder} after stopping it for {waited_s:.0} s"
    )]
    Stuck {
        dir: PathBuf,
        holder: String,
        waited_s: f64,
    },
}

/// A held folder lock; released when dropped (and when every process it was passed to exits).
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    dir: PathBuf,
}

fn open(dir: &Path) -> Result<File, LockError> {
    let io = |source| LockError::Io {
        dir: dir.to_owned(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(dir.join(LOCK_FILE))
        .map_err(io)?;
    f.set_permissions(std::os::unix::fs::PermissionsExt::from_mode(
        super::atomic::OUTPUT_FILE_MODE,
    ))
    .map_err(io)?;
    Ok(f)
}

/// `flock(LOCK_EX | LOCK_NB)`: `Ok(true)` if taken, `Ok(false)` if another holder has it.
fn try_flock(f: &File) -> std::io::Result<bool> {
    // SAFETY: flock on a valid, open file descriptor.
    let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// The holder lines of the lock file, e.g. `pid 1234 run`.
fn holder_text(f: &mut File) -> String {
    let mut s = String::new();
    let _ = f.rewind().and_then(|_| f.read_to_string(&mut s));
    let lines: Vec<&str> = s.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        "holder unknown".into()
    } else {
        lines.join(", ")
    }
}

/// The pids named in the lock file.
fn holder_pids(f: &mut File) -> Vec<i32> {
    holder_text(f)
        .split(", ")
        .filter_map(|l| l.strip_prefix("pid "))
        .filter_map(|l| l.split_whitespace().next())
        .filter_map(|p| p.parse().ok())
        .collect()
}

fn alive(pid: i32) -> bool {
    // SAFETY: kill with signal 0 only checks that the process exists.
    pid > 0 && unsafe { libc::kill(pid, 0) } == 0
}

impl FolderLock {
    /// Takes the lock of `dir` (created if missing) for `command`, or fails at once naming the
    /// holder.
    pub fn acquire(dir: &Path, command: &str) -> Result<Self, LockError> {
        let mut file = open(dir)?;
        let io = |source| LockError::Io {
            dir: dir.to_owned(),
            source,
        };
        if !try_flock(&file).map_err(io)? {
            return Err(LockError::Busy {
                dir: dir.to_owned(),
                holder: holder_text(&mut file),
            });
        }
        let mut lock = Self {
            file,
            dir: dir.to_owned(),
        };
        lock.set_holders(&[(std::process::id(), command)])
            .map_err(io)?;
        Ok(lock)
    }

    /// Rewrites the holder lines (e.g. the supervisor and its worker).
    pub fn set_holders(&mut self, holders: &[(u32, &str)]) -> std::io::Result<()> {
        let text: String = holders
            .iter()
            .map(|(pid, cmd)| format!("pid {pid} {cmd}\n"))
            .collect();
        self.file.set_len(0)?;
        self.file.rewind()?;
        self.file.write_all(text.as_bytes())?;
        self.file.flush()
    }

    /// The locked folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The lock's file descriptor, to be inherited by a worker (see [`super::worker`]).
    pub fn raw_fd(&self) -> i32 {
        self.file.as_raw_fd()
    }
}

/// Makes `dir` free for a new writer: if a dead predecessor's processes (orphans) still hold its
/// lock, sends them SIGTERM (they finish their files and stop), waits up to `grace`, then
/// SIGKILL; returns the pids that were stopped. Only for folders whose parent lock the caller
/// holds (a suite's run folders), so that no live owner can be stopped by mistake.
pub fn reclaim(dir: &Path, grace: Duration) -> Result<Vec<i32>, LockError> {
    if !dir.join(LOCK_FILE).exists() {
        return Ok(Vec::new());
    }
    let mut file = open(dir)?;
    let io = |source| LockError::Io {
        dir: dir.to_owned(),
        source,
    };
    if try_flock(&file).map_err(io)? {
        return Ok(Vec::new()); // free; dropping `file` releases it
    }
    let pids: Vec<i32> = holder_pids(&mut file)
        .into_iter()
        .filter(|&p| alive(p))
        .collect();
    let started = Instant::now();
    let mut signal = libc::SIGTERM;
    loop {
        for &p in &pids {
            // SAFETY: signalling a process named in the lock file of a folder we own.
            unsafe { libc::kill(p, signal) };
        }
        let deadline = started
            + if signal == libc::SIGTERM {
                grace
            } else {
                grace * 2 + Duration::from_secs(5)
            };
        while Instant::now() < deadline {
            if try_flock(&file).map_err(io)? {
                return Ok(pids);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        if signal == libc::SIGKILL {
            return Err(LockError::Stuck {
                dir: dir.to_owned(),
                holder: holder_text(&mut file),
                waited_s: started.elapsed().as_secs_f64(),
            });
        }
        signal = libc::SIGKILL;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_names_the_holder_pid() {
        let dir = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(dir.path(), "suite").unwrap();
        let e = FolderLock::acquire(dir.path(), "suite")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("pid {} suite", std::process::id()))
                && e.contains(&dir.path().display().to_string()),
            "{e}"
        );
        drop(first);
        FolderLock::acquire(dir.path(), "suite").expect("free again after drop");
    }

    #[test]
    fn reclaim_stops_an_orphan_that_still_holds_the_lock() {
        let dir = tempfile::tempdir().unwrap();
        let mut lock = FolderLock::acquire(dir.path(), "run").unwrap();
        // An "orphan": a process that inherited the lock, as a worker does, and outlives us.
        let mut cmd = std::process::Command::new("sleep");
        cmd.arg("600");
        crate::supervise::worker::die_with_parent(&mut cmd, libc::SIGKILL, Some(lock.raw_fd()));
        let mut orphan = cmd.spawn().unwrap();
        lock.set_holders(&[(orphan.id(), "run worker")]).unwrap();
        drop(lock);
        let e = FolderLock::acquire(dir.path(), "run")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("pid {} run worker", orphan.id())),
            "{e}"
        );
        let stopped = reclaim(dir.path(), Duration::from_secs(10)).unwrap();
        assert_eq!(stopped, vec![orphan.id() as i32]);
        let status = orphan.wait().unwrap();
        assert_eq!(
            std::os::unix::process::ExitStatusExt::signal(&status),
            Some(libc::SIGTERM)
        );
        FolderLock::acquire(dir.path(), "run").expect("free after the reclaim");
    }

    #[test]
    fn reclaiming_a_free_folder_stops_nobody() {
        let dir = tempfile::tempdir().unwrap();
        drop(FolderLock::acquire(dir.path(), "run").unwrap());
        assert!(
            reclaim(dir.path(), Duration::from_secs(1))
                .unwrap()
                .is_empty()
        );
    }
}
