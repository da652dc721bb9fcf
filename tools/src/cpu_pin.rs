//! The CPUs the loop's two nodes run on (`--cpus`).
//!
//! In lockstep the simulator and the controller take turns: one waits while the other works.
//! With blocking waits, each turn on two CPUs is a wake-up sent to a CPU that has gone idle —
//! on a virtual machine an interrupt the hypervisor delivers in tens of microseconds — while on
//! one CPU it is a context switch. Busy-polling nodes need a CPU each instead: two spinners on
//! one CPU take turns by the scheduler's time slice. Left alone, the OS places them.
//!
//! ```
//! use vnplv_tools::cpu_pin::NodeCpus;
//!
//! assert_eq!("1".parse(), Ok(NodeCpus { sim: 1, controller: 1 }));
//! assert_eq!("0,1".parse(), Ok(NodeCpus { sim: 0, controller: 1 }));
//! assert!("0,1,2".parse::<NodeCpus>().is_err());
//! ```

use std::str::FromStr;

/// The simulator's CPU and the controller's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeCpus {
    /// The simulator's CPU (and the bench's ping side).
    pub sim: usize,
    /// The controller's CPU (and the bench's pong side).
    pub controller: usize,
}

impl FromStr for NodeCpus {
    type Err = String;

    /// `A` (both nodes on CPU A) or `A,B` (the simulator on A, the controller on B).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let cpu = |p: &str| {
            p.trim()
                .parse::<usize>()
                .map_err(|_| format!("{p:?} is not a CPU number"))
        };
        match s.split(',').collect::<Vec<_>>()[..] {
            [a] => Ok(Self {
                sim: cpu(a)?,
                controller: cpu(a)?,
            }),
            [a, b] => Ok(Self {
                sim: cpu(a)?,
                controller: cpu(b)?,
            }),
            _ => Err(format!(
                "{s:?}: give one CPU (both nodes) or two (sim,controller)"
            )),
        }
    }
}

/// Why the calling thread could not be pinned.
#[derive(Debug, thiserror::Error)]
pub enum PinError {
    /// The CPU is not among those this process may run on.
    #[error("CPU {cpu} is not one this process may run on (it may run on {allowed})")]
    NotAllowed {
        /// The CPU asked for.
        cpu: usize,
        /// Those allowed, as a list.
        allowed: String,
    },
    /// The OS refused.
    #[error("cannot pin to CPU {cpu}: {err}")]
    Os {
        /// The CPU asked for.
        cpu: usize,
        /// What the OS said.
        err: std::io::Error,
    },
    /// Not on Linux.
    #[error("--cpus needs Linux (sched_setaffinity); use the OS's own tool here")]
    Unsupported,
}

/// The CPUs this process may run on.
#[cfg(target_os = "linux")]
pub fn allowed_cpus() -> Vec<usize> {
    use rustix::thread::{CpuSet, sched_getaffinity};
    sched_getaffinity(None).map_or_else(
        |_| Vec::new(),
        |set| (0..CpuSet::MAX_CPU).filter(|&c| set.is_set(c)).collect(),
    )
}

/// The CPUs this process may run on (unknown off Linux).
#[cfg(not(target_os = "linux"))]
pub fn allowed_cpus() -> Vec<usize> {
    Vec::new()
}

/// Checks that `cpu` is one this process may run on.
pub fn check_cpu(cpu: usize) -> Result<(), PinError> {
    if cfg!(not(target_os = "linux")) {
        return Err(PinError::Unsupported);
    }
    let allowed = allowed_cpus();
    if allowed.contains(&cpu) {
        return Ok(());
    }
    Err(PinError::NotAllowed {
        cpu,
        allowed: allowed
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(","),
    })
}

/// Pins the calling thread (and the threads it starts from now on) to `cpu`. Any CPU of the
/// machine will do, not only those the thread runs on now: a child of a pinned parent may move.
#[cfg(target_os = "linux")]
pub fn pin_current_thread(cpu: usize) -> Result<(), PinError> {
    use rustix::thread::{CpuSet, sched_setaffinity};
    if cpu >= CpuSet::MAX_CPU {
        return check_cpu(cpu);
    }
    let mut set = CpuSet::new();
    set.set(cpu);
    sched_setaffinity(None, &set).map_err(|e| {
        if e == rustix::io::Errno::INVAL {
            check_cpu(cpu)
                .err()
                .unwrap_or(PinError::Os { cpu, err: e.into() })
        } else {
            PinError::Os { cpu, err: e.into() }
        }
    })
}

/// Pinning needs Linux.
#[cfg(not(target_os = "linux"))]
pub fn pin_current_thread(_cpu: usize) -> Result<(), PinError> {
    Err(PinError::Unsupported)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_lists_say_what_is_wrong() {
        assert!("x".parse::<NodeCpus>().unwrap_err().contains("not a CPU"));
        assert!("".parse::<NodeCpus>().is_err());
        assert!("1,".parse::<NodeCpus>().is_err());
        assert_eq!(
            " 2 , 3".parse(),
            Ok(NodeCpus {
                sim: 2,
                controller: 3
            })
        );
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_pinned_thread_runs_only_on_its_cpu_and_a_cpu_out_of_reach_is_refused() {
        let allowed = allowed_cpus();
        let cpu = *allowed.last().unwrap();
        std::thread::spawn(move || {
            pin_current_thread(cpu).unwrap();
            assert_eq!(allowed_cpus(), vec![cpu]);
            assert_eq!(rustix::thread::sched_getcpu(), cpu);
        })
        .join()
        .unwrap();
        let e = pin_current_thread(100_000).unwrap_err();
        assert!(
            matches!(e, PinError::NotAllowed { cpu: 100_000, .. }),
            "{e}"
        );
    }
}
