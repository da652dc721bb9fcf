//! The controller process's loop: wait for the simulator's wake-up, answer each
//! observation, keep the heartbeats going, and notice the simulator's loss.

// The crate is `no_std`; this module is `std` (feature `ipc`).
use std::format;
use std::prelude::rust_2024::*;

use std::time::{Duration, Instant};

use super::link::{CommandStamp, ControllerLink, LinkError, Waiting, clean_dead_nodes};
use super::liveness::{Heard, Liveness};
use super::pilot::Pilot;
use super::run_id::RunId;
use crate::interfaces::{Command, ControllerStatus, Heartbeat, NodeHealth, NodeRole};

/// What the controller does when the simulator falls silent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SimLostPolicy {
    /// Report it and keep waiting for a simulator to come back (the default).
    #[default]
    Wait,
    /// Report it and exit.
    Exit,
}

/// How the controller process runs.
#[derive(Debug, Clone)]
pub struct ControllerNodeOptions {
    /// The run whose services to join.
    pub run: RunId,
    /// Blocking wake-ups or busy polling.
    pub waiting: Waiting,
    /// Interval of its own heartbeats, and longest wait between looks at the simulator's.
    pub heartbeat: Duration,
    /// Silence after which a simulator that was heard is lost.
    pub sim_timeout: Duration,
    /// How long to wait for a first simulator before reporting it lost, once (`None`: never
    /// reported).
    pub startup_timeout: Option<Duration>,
    /// What to do when the simulator is lost.
    pub on_sim_lost: SimLostPolicy,
}

impl ControllerNodeOptions {
    /// The defaults for `run`: 10 ms heartbeats, the simulator lost after 500 ms.
    pub fn new(run: RunId) -> Self {
        Self {
            run,
            waiting: Waiting::Blocking,
            heartbeat: Duration::from_millis(10),
            sim_timeout: Duration::from_millis(500),
            startup_timeout: Some(Duration::from_secs(30)),
            on_sim_lost: SimLostPolicy::Wait,
        }
    }
}

/// Why the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerExit {
    /// The simulator said it was done.
    Finished,
    /// The simulator was lost (or never came) and the policy is to exit.
    SimLost,
    /// SIGINT or SIGTERM.
    Stopped,
}

/// What the controller saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControllerStats {
    /// Commands sent.
    pub commands: u64,
    /// Observations refused by `validate` (answered with `InvalidObservation`).
    pub rejected_observations: u64,
    /// Mission orders or heartbeats refused.
    pub rejected_other: u64,
    /// Times the simulator was lost.
    pub sim_lost: u64,
}

/// The loop failed.
#[derive(Debug, thiserror::Error)]
pub enum ControllerNodeError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Link(#[from] LinkError),
}

/// Runs the controller's side of the loop with `pilot` until the simulator finishes, is lost
/// (with [`SimLostPolicy::Exit`]) or a signal stops it. `event` is told what happens, one line
/// each (`sim_found`, `sim_lost`, `rejected …`).
pub fn run_controller_node(
    opts: &ControllerNodeOptions,
    pilot: &mut impl Pilot,
    event: &mut dyn FnMut(&str),
) -> Result<(ControllerExit, ControllerStats), ControllerNodeError> {
    let cleaned = clean_dead_nodes();
    if cleaned > 0 {
        event(&format!("cleaned {cleaned} dead iceoryx2 node(s)"));
    }
    let link = ControllerLink::open(&opts.run, opts.waiting)?;
    let mut stats = ControllerStats::default();
    let mut sim = Liveness::new(NodeRole::Simulator, opts.sim_timeout);
    let pid = std::process::id();
    let started = Instant::now();
    let mut next_beat = started;
    let mut seq = 0u64;
    let mut health = NodeHealth::Running;
    // Planning a new mission's route is the controller's own work, like the step, so it counts
    // as compute in the next command's stamp, not as round trip: the simulator sends the
    // mission just before its first observation, whose round trip the planning would delay.
    let mut planning = Duration::ZERO;
    let mut told_never_came = false;
    loop {
        let wait = next_beat.saturating_duration_since(Instant::now());
        link.wait(wait.min(opts.heartbeat))?;
        while let Some(m) = link.receive_mission()? {
            match m.validate() {
                Ok(_) => {
                    let t = Instant::now();
                    pilot.start(&m);
                    planning += t.elapsed();
                }
                Err(e) => {
                    stats.rejected_other += 1;
                    event(&format!("rejected {e}"));
                }
            }
        }
        // Each observation is answered as it is taken, oldest first, as the bare ping-pong
        // answers: a newer one found behind it is answered next. (Looking for a newer one
        // first put a receive call inside every round trip.) The simulator drops answers to
        // ticks it has sailed, or counts them late; a tick of a mission since replaced makes
        // the controller plan that mission, and the next tick plans the new one again.
        while let Some(obs) = link.receive_observation()? {
            let arrived = Instant::now();
            let cmd = match obs.validate() {
                Ok(()) => pilot.step(&obs),
                Err(e) => {
                    stats.rejected_observations += 1;
                    event(&format!("rejected observation of tick {}: {e}", obs.tick));
                    Command::all_stop(obs.tick, obs.mission, ControllerStatus::InvalidObservation)
                }
            };
            let stamp = CommandStamp {
                compute_ns: (planning + arrived.elapsed()).as_nanos() as u64,
            };
            planning = Duration::ZERO;
            link.send_command(&cmd, stamp)?;
            link.wake_peer()?;
            stats.commands += 1;
        }
        let now = Instant::now();
        if now < next_beat {
            continue;
        }
        while let Some(h) = link.receive_heartbeat()? {
            match sim.heard(&h, now) {
                Ok(Heard::New { pid }) => {
                    health = NodeHealth::Running;
                    event(&format!("sim_found pid {pid}"));
                }
                Ok(Heard::Same) => {}
                Ok(Heard::Stopping) => {
                    event("sim_finished");
                    return Ok((ControllerExit::Finished, stats));
                }
                Err(e) => {
                    stats.rejected_other += 1;
                    event(&format!("rejected {e}"));
                }
            }
        }
        let lost = if sim.just_lost(now) {
            Some(format!(
                "sim_lost: no heartbeat for {} ms",
                opts.sim_timeout.as_millis()
            ))
        } else {
            match opts.startup_timeout {
                Some(t) if !told_never_came && sim.pid().is_none() && now - started > t => {
                    // Told once: a controller left waiting told it every heartbeat, for ever.
                    told_never_came = true;
                    Some(format!(
                        "sim_lost: no simulator within {} ms",
                        t.as_millis()
                    ))
                }
                _ => None,
            }
        };
        if let Some(why) = lost {
            stats.sim_lost += 1;
            health = NodeHealth::PeerLost;
            event(&why);
            if opts.on_sim_lost == SimLostPolicy::Exit {
                return Ok((ControllerExit::SimLost, stats));
            }
        }
        let stop = link.stop_requested();
        let h = if stop { NodeHealth::Stopping } else { health };
        link.send_heartbeat(&Heartbeat::new(seq, pid, NodeRole::Controller, h))?;
        seq += 1;
        if stop {
            return Ok((ControllerExit::Stopped, stats));
        }
        next_beat = now + opts.heartbeat;
    }
}
