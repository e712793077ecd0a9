//! The worker's beacon: where the worker is (phase) and the simulated time, in a 16-byte file
//! `DIR/.worker-beacon` that the worker maps shared and updates with two plain stores per FMU
//! call. The pages belong to the kernel's page cache, so they survive the worker's crash, and
//! the supervisor reads them to name the cause: "signal 11 (SIGSEGV) in doStep at t = 5.01 s".

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// File name of the beacon inside the output folder.
pub const BEACON_FILE: &str = ".worker-beacon";

/// Where the worker was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Phase {
    /// Reading inputs, extracting and loading the FMU.
    Setup = 1,
    /// `fmi2Instantiate` … `fmi2ExitInitializationMode`.
    Instantiate = 2,
    /// Harness code between FMU calls (planner, traffic, recording).
    Harness = 3,
    /// `fmi2SetReal`/`fmi2GetReal` (inputs and outputs).
    Exchange = 4,
    /// `fmi2DoStep`.
    DoStep = 5,
    /// `fmi2Terminate`.
    Terminate = 6,
    /// Writing the outputs.
    Finish = 7,
}

impl Phase {
    fn from_u64(v: u64) -> Option<Self> {
        Some(match v {
            1 => Phase::Setup,
            2 => Phase::Instantiate,
            3 => Phase::Harness,
            4 => Phase::Exchange,
            5 => Phase::DoStep,
            6 => Phase::Terminate,
            7 => Phase::Finish,
            _ => return None,
        })
    }

    /// How a failure report names the phase: `in doStep`, `while loading the FMU`, …
    pub fn describe(self) -> &'static str {
        match self {
            Phase::Setup => "while loading the FMU",
            Phase::Instantiate => "while instantiating the FMU",
            Phase::Harness => "in the harness between FMU calls",
            Phase::Exchange => "in an FMU get/set call",
            Phase::DoStep => "in doStep",
            Phase::Terminate => "in fmi2Terminate",
            Phase::Finish => "while writing the outputs",
        }
    }
}

/// The worker's side: a shared mapping of the beacon file.
pub struct Beacon {
    words: *mut AtomicU64,
}

// SAFETY: the mapping lives as long as the process (never unmapped) and is only accessed
// through atomics.
unsafe impl Send for Beacon {}
unsafe impl Sync for Beacon {}

impl std::fmt::Debug for Beacon {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Beacon")
    }
}

/// The beacon's path in `dir`.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(BEACON_FILE)
}

impl Beacon {
    /// Maps `dir/.worker-beacon` (created, 16 bytes) shared.
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        use std::os::fd::AsRawFd;
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path(dir))?;
        f.set_len(16)?;
        // SAFETY: a fresh 16-byte shared mapping of a file we own; the fd may be closed after.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                16,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                f.as_raw_fd(),
                0,
            )
        };
        if p == libc::MAP_FAILED {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Self {
            words: p.cast::<AtomicU64>(),
        })
    }

    /// Records the phase and the simulated time [s]: two relaxed stores.
    #[inline]
    pub fn set(&self, phase: Phase, time_s: f64) {
        // SAFETY: two aligned u64 words of a live mapping.
        unsafe {
            (*self.words.add(1)).store(time_s.to_bits(), Ordering::Relaxed);
            (*self.words).store(phase as u64, Ordering::Relaxed);
        }
    }
}

/// What the supervisor reads after the worker is gone: the last phase and simulated time [s].
pub fn read(dir: &Path) -> Option<(Phase, f64)> {
    let b = std::fs::read(path(dir)).ok()?;
    if b.len() < 16 {
        return None;
    }
    let w0 = u64::from_ne_bytes(b[0..8].try_into().ok()?);
    let w1 = u64::from_ne_bytes(b[8..16].try_into().ok()?);
    Some((Phase::from_u64(w0)?, f64::from_bits(w1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_holds_the_last_phase_and_time() {
        let dir = tempfile::tempdir().unwrap();
        let b = Beacon::create(dir.path()).unwrap();
        assert_eq!(read(dir.path()), None, "nothing recorded yet");
        b.set(Phase::DoStep, 5.01);
        assert_eq!(read(dir.path()), Some((Phase::DoStep, 5.01)));
    }
}
