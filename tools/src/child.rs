//! A child process of `vnplv` (one node of the loop): started from this very executable with a
//! hidden subcommand, killed by its id if it is still running when dropped, its memory readable.
//!
//! Drop cannot run when the parent is killed, so a node also asks the kernel to send it
//! SIGTERM when its parent dies ([`die_with_parent`]) and shuts down as on Ctrl-C: a
//! supervisor that signals only `vnplv run` leaves no node sailing on.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Why a child could not be run.
#[derive(Debug, thiserror::Error)]
pub enum ChildError {
    /// The parent that started it is gone already.
    #[error("the parent process {0} is gone")]
    Orphaned(u32),
    /// It could not be started.
    #[error("cannot start {what}: {err}")]
    Spawn {
        /// Which node.
        what: String,
        /// What the OS said.
        err: std::io::Error,
    },
    /// Waiting on it failed.
    #[error("waiting for {what}: {err}")]
    Wait {
        /// Which node.
        what: String,
        /// What the OS said.
        err: std::io::Error,
    },
}

/// A running node, killed on drop.
#[derive(Debug)]
pub struct NodeChild {
    /// Its name in messages.
    pub what: String,
    child: Child,
}

impl NodeChild {
    /// Starts `exe args…` in `dir`, stdout piped when `pipe_stdout`, stderr to `log` (or
    /// inherited). On Linux the child dies with the thread that calls this (see
    /// [`die_with_parent`]): call it from one that outlives the child.
    pub fn spawn(
        what: &str,
        exe: &Path,
        args: &[String],
        pipe_stdout: bool,
        log: Option<&Path>,
    ) -> Result<Self, ChildError> {
        let spawn_err = |err| ChildError::Spawn {
            what: what.into(),
            err,
        };
        let stderr = match log {
            Some(p) => Stdio::from(std::fs::File::create(p).map_err(spawn_err)?),
            None => Stdio::inherit(),
        };
        let child = Command::new(exe)
            .args(args)
            .env(PARENT_ENV, std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(if pipe_stdout {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .stderr(stderr)
            .spawn()
            .map_err(spawn_err)?;
        Ok(Self {
            what: what.into(),
            child,
        })
    }

    /// Its process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Its stdout, once (when piped).
    pub fn take_stdout(&mut self) -> Option<std::process::ChildStdout> {
        self.child.stdout.take()
    }

    /// Waits for it to exit, at most `timeout`; `None` if it is still running.
    pub fn wait_for(&mut self, timeout: Duration) -> Result<Option<ExitStatus>, ChildError> {
        let until = Instant::now() + timeout;
        loop {
            let s = self.child.try_wait().map_err(|err| ChildError::Wait {
                what: self.what.clone(),
                err,
            })?;
            if s.is_some() || Instant::now() >= until {
                return Ok(s);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Waits for it to exit.
    pub fn wait(&mut self) -> Result<ExitStatus, ChildError> {
        self.child.wait().map_err(|err| ChildError::Wait {
            what: self.what.clone(),
            err,
        })
    }

    /// Its resident memory now, KiB (`None` once it has exited, or off Linux).
    pub fn rss_kib(&self) -> Option<u64> {
        rss_kib(self.child.id())
    }
}

impl Drop for NodeChild {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            // Asked first, as Ctrl-C asks: a node killed outright leaves its shared memory
            // for the next run to clean.
            if self.terminate() && matches!(self.wait_for(STOP_GRACE), Ok(Some(_))) {
                return;
            }
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// How long a dropped node has to shut down after SIGTERM before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(2);

impl NodeChild {
    /// Sends SIGTERM; whether it was sent.
    fn terminate(&self) -> bool {
        terminate(self.child.id())
    }
}

/// Sends SIGTERM to process `pid`; whether it was sent.
pub fn terminate(pid: u32) -> bool {
    #[cfg(target_os = "linux")]
    {
        use rustix::process::{Pid, Signal, kill_process};
        let pid = i32::try_from(pid).ok().and_then(Pid::from_raw);
        pid.is_some_and(|p| kill_process(p, Signal::TERM).is_ok())
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = pid;
        false
    }
}

/// Where [`NodeChild::spawn`] tells a child its parent's process id.
const PARENT_ENV: &str = "VNPLV_PARENT_PID";

/// In a child that [`NodeChild::spawn`] started: asks for SIGTERM when the parent dies, and
/// fails if it died before the request was made. Elsewhere (no parent id given, or off
/// Linux) it does nothing.
pub fn die_with_parent() -> Result<(), ChildError> {
    let Some(parent) = std::env::var(PARENT_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    else {
        return Ok(());
    };
    #[cfg(target_os = "linux")]
    {
        use rustix::process::{Signal, getppid, set_parent_process_death_signal};
        // Refused only for a bad signal number; nothing else to do then.
        let _ = set_parent_process_death_signal(Some(Signal::TERM));
        // A parent that died before the request leaves the child to a reaper.
        if getppid().map(|p| p.as_raw_nonzero().get() as u32) != Some(parent) {
            return Err(ChildError::Orphaned(parent));
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = parent;
    Ok(())
}

/// `VmRSS` of process `pid`, KiB, from `/proc`.
pub fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_node_is_asked_to_stop_before_it_is_killed() {
        // bench ipc killed its pong outright, leaving the pong's services and a dead node in
        // shared memory after every successful run.
        let dir = std::env::temp_dir().join(format!("vnplv-child-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let stopped = dir.join("stopped");
        let script = format!(
            "trap 'touch {}; exit 0' TERM; touch {}/up; while :; do sleep 0.01; done",
            stopped.display(),
            dir.display()
        );
        let args = ["-c".to_string(), script];
        let child = NodeChild::spawn("a shell", Path::new("/bin/sh"), &args, false, None).unwrap();
        let until = Instant::now() + Duration::from_secs(20);
        while !dir.join("up").exists() {
            assert!(Instant::now() < until, "the shell did not start");
            std::thread::sleep(Duration::from_millis(5));
        }
        drop(child);
        assert!(stopped.exists(), "the child was not sent SIGTERM first");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
