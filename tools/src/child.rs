//! A child process of `vnplv` (one node of the loop): started from this very executable with a
//! hidden subcommand, killed by its id if it is still running when dropped, its memory readable.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Why a child could not be run.
#[derive(Debug, thiserror::Error)]
pub enum ChildError {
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
    /// inherited).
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
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// `VmRSS` of process `pid`, KiB, from `/proc`.
pub fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}
