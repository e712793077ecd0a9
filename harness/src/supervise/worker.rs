//! Spawning the worker child and waiting for it: the time-out, signal forwarding, and the
//! child's death with its parent.

use std::ffi::OsString;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::signals;

/// How long a worker may take to stop after a forwarded SIGINT/SIGTERM (it finishes the current
/// planner tick, its MCAP and summary) before it is killed.
pub const STOP_GRACE: Duration = Duration::from_secs(5);
/// Poll period of the supervisor's wait loop (for signals and the time limit; the worker's
/// exit ends a wait at once, see [`ExitWatch`]).
const POLL: Duration = Duration::from_millis(10);

/// Waits for a child's exit without reaping it: a pidfd (Linux ≥ 5.3) becomes readable when the
/// child exits, so a wait for it returns then instead of at the end of a poll period. Where the
/// kernel has no pidfds the wait is a plain sleep of the period (the exit is seen after it).
#[derive(Debug)]
pub struct ExitWatch {
    pidfd: Option<std::os::fd::OwnedFd>,
}

impl ExitWatch {
    /// Watches the child `pid` (not yet reaped).
    pub fn new(pid: u32) -> Self {
        use std::os::fd::FromRawFd;
        // SAFETY: pidfd_open(pid, 0) takes no pointers; the fd it returns is ours alone.
        let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) };
        let pidfd = (fd >= 0).then(|| {
            // SAFETY: a fresh, valid file descriptor owned by nobody else.
            unsafe { std::os::fd::OwnedFd::from_raw_fd(fd as i32) }
        });
        Self { pidfd }
    }

    /// Returns once the child has exited or `period` has passed (or a signal interrupted the
    /// wait), whichever is first.
    pub fn wait(&self, period: Duration) {
        use std::os::fd::AsRawFd;
        let Some(fd) = &self.pidfd else {
            std::thread::sleep(period);
            return;
        };
        let mut pfd = libc::pollfd {
            fd: fd.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = i32::try_from(period.as_millis()).unwrap_or(i32::MAX);
        // SAFETY: one valid pollfd, its count 1.
        let n = unsafe { libc::poll(&mut pfd, 1, ms) };
        if n < 0 && std::io::Error::last_os_error().raw_os_error() != Some(libc::EINTR) {
            std::thread::sleep(period);
        }
    }
}

/// The worker to start.
#[derive(Debug, Clone)]
pub struct WorkerSpec {
    pub exe: PathBuf,
    pub args: Vec<OsString>,
    /// Environment variables to set (e.g. `TMPDIR` = the run folder's `.tmp`).
    pub env: Vec<(OsString, OsString)>,
    /// Wall-clock limit; past it the worker is stopped and the run fails.
    pub timeout: Option<Duration>,
    /// A file descriptor the worker inherits (the output folder's lock).
    pub inherit_fd: Option<i32>,
    /// Signal the worker gets when this thread dies (`PR_SET_PDEATHSIG`).
    pub death_signal: i32,
}

/// How the worker ended.
#[derive(Debug, Clone, Copy)]
pub struct WorkerEnd {
    pub status: ExitStatus,
    /// Stopped for exceeding the time limit.
    pub timed_out: bool,
    /// The SIGINT/SIGTERM this supervisor received and forwarded.
    pub interrupted: Option<i32>,
    /// The worker had to be killed (did not stop in its grace period).
    pub killed: bool,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
}

impl WorkerEnd {
    /// The signal that ended the worker, if one did.
    pub fn signal(&self) -> Option<i32> {
        self.status.signal()
    }
}

/// Sets up the child between fork and exec: dies with its parent, keeps `inherit_fd`.
fn child_setup(
    parent: libc::pid_t,
    death_signal: i32,
    inherit_fd: Option<i32>,
) -> std::io::Result<()> {
    // SAFETY: async-signal-safe calls only (prctl, getppid, fcntl) between fork and exec.
    unsafe {
        if libc::prctl(
            libc::PR_SET_PDEATHSIG,
            death_signal as libc::c_ulong,
            0,
            0,
            0,
        ) != 0
        {
            return Err(std::io::Error::last_os_error());
        }
        // The parent may have died before prctl took effect.
        if libc::getppid() != parent {
            libc::_exit(1);
        }
        if let Some(fd) = inherit_fd {
            if libc::fcntl(fd, libc::F_SETFD, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
    }
    Ok(())
}

/// Adds the parent-death and fd-inheritance set-up to `cmd` (also used for suite children).
pub fn die_with_parent(cmd: &mut Command, death_signal: i32, inherit_fd: Option<i32>) {
    // SAFETY: getpid is always safe.
    let parent = unsafe { libc::getpid() };
    // SAFETY: the closure only makes async-signal-safe calls.
    unsafe {
        cmd.pre_exec(move || child_setup(parent, death_signal, inherit_fd));
    }
}

fn send(pid: u32, sig: i32) {
    // SAFETY: signalling our own child.
    unsafe { libc::kill(pid as libc::pid_t, sig) };
}

/// Starts the worker; `started(pid)` is called once it runs (e.g. to name it in the lock file).
/// Waits for it, forwarding SIGINT/SIGTERM (see [`signals`]) and enforcing the time limit.
pub fn run(spec: &WorkerSpec, started: &mut dyn FnMut(u32)) -> std::io::Result<WorkerEnd> {
    let t0 = Instant::now();
    let mut cmd = Command::new(&spec.exe);
    cmd.args(&spec.args).stdin(Stdio::null());
    for (k, v) in &spec.env {
        cmd.env(k, v);
    }
    die_with_parent(&mut cmd, spec.death_signal, spec.inherit_fd);
    let mut child = cmd.spawn()?;
    let pid = child.id();
    let exit = ExitWatch::new(pid);
    started(pid);
    let mut timed_out = false;
    let mut interrupted = None;
    let mut killed = false;
    // When the worker gets SIGKILL if it is still running.
    let mut kill_at: Option<Instant> = None;
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        let now = Instant::now();
        if interrupted.is_none() {
            if let Some(sig) = signals::requested() {
                interrupted = Some(sig);
                send(pid, sig);
                kill_at = Some(kill_at.map_or(now + STOP_GRACE, |k| k.min(now + STOP_GRACE)));
            }
        }
        if !timed_out && spec.timeout.is_some_and(|t| now - t0 >= t) {
            // A hung FMU does not return to the harness, so there is nothing to wait for; the
            // supervisor repairs the MCAP file and writes the summary.
            timed_out = true;
            kill_at = Some(now);
        }
        if kill_at.is_some_and(|k| now >= k) && !killed {
            killed = true;
            send(pid, libc::SIGKILL);
        }
        exit.wait(POLL);
    };
    Ok(WorkerEnd {
        status,
        timed_out,
        interrupted,
        killed,
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exit_ends_the_wait_at_once_and_a_running_child_lasts_the_period() {
        let mut quick = Command::new("true").spawn().unwrap();
        let watch = ExitWatch::new(quick.id());
        let t0 = Instant::now();
        watch.wait(Duration::from_secs(20));
        assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
        // Not reaped by the watch: the status is still there to take.
        assert!(quick.wait().unwrap().success());

        let mut slow = Command::new("sleep").arg("30").spawn().unwrap();
        let watch = ExitWatch::new(slow.id());
        let t0 = Instant::now();
        watch.wait(Duration::from_millis(50));
        assert!(t0.elapsed() >= Duration::from_millis(50));
        assert!(slow.try_wait().unwrap().is_none());
        slow.kill().unwrap();
        slow.wait().unwrap();
    }
}
