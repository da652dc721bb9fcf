//! The controller process's loop: wait for the simulator's wake-up, answer each
//! observation, keep the heartbeats going, and notice the simulator's loss.

use std::time::{Duration, Instant};

use crate::interfaces::{Command, ControllerStatus, NodeHealth, NodeRole, Observation};
use crate::liveness::{Heard, Liveness, own_heartbeat};
use crate::pilot::Pilot;
use crate::ports::{CommandStamp, ControllerLink, LinkError, Waiting, clean_dead_nodes};
use crate::run_id::RunId;

/// What the controller does when the simulator falls silent (`--on-sim-lost`, feature `cli`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum SimLostPolicy {
    /// Report it and keep waiting for a simulator to come back (the default).
    #[default]
    Wait,
    /// Report it and exit (the binaries exit with status 3).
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

/// The mission orders taken in: the last valid one's number, destination and first tick, and
/// the number of a mission whose order was refused since.
#[derive(Default)]
struct Orders {
    last: Option<(u32, [f32; 2], u64)>,
    refused: Option<u32>,
}

impl Orders {
    /// Takes in every order waiting and starts `pilot` on each valid one; the planning time
    /// goes to the next command's compute.
    fn take(
        &mut self,
        link: &ControllerLink,
        pilot: &mut impl Pilot,
        stats: &mut ControllerStats,
        planning: &mut Duration,
        event: &mut dyn FnMut(&str),
    ) -> Result<(), LinkError> {
        while let Some(m) = link.receive_mission()? {
            match m.validate() {
                Ok(_) => {
                    let t = Instant::now();
                    pilot.start(&m);
                    *planning += t.elapsed();
                    self.last = Some((m.mission, m.destination, m.tick));
                    self.refused = None;
                }
                Err(e) => {
                    stats.rejected_other += 1;
                    event(&format!("rejected {e}"));
                    // Mission 0 is no mission: there is nobody to tell.
                    self.refused = Some(m.mission).filter(|&n| n != 0);
                }
            }
        }
        Ok(())
    }

    /// Whether `obs` belongs to the last order taken; if not, its order may be waiting. The
    /// first tick too: a restarted simulator's mission 1 may have the old one's destination.
    /// And no order was sent for it ([`Observation::NEW_ORDER`]): a `Resume` of the same
    /// mission changes none of the rest.
    fn is_for(&self, obs: &Observation) -> bool {
        obs.flags & Observation::NEW_ORDER == 0
            && self.last.is_some_and(|(m, d, first)| {
                (m, d) == (obs.mission, obs.destination) && obs.tick >= first
            })
    }

    /// `cmd`, answering `obs`, told that `obs`'s mission order was refused if it was and
    /// nothing more particular (arrived, no route, …) is said: the observation is sailed on
    /// its own, as the order was never trusted, and the sender learns why.
    fn tell_refused(&self, obs: &Observation, mut cmd: Command) -> Command {
        if self.refused == Some(obs.mission) && cmd.status == ControllerStatus::Ok as u8 {
            cmd.status = ControllerStatus::OrderRefused as u8;
        }
        cmd
    }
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
    let started = Instant::now();
    let mut next_beat = started;
    let mut seq = 0u64;
    let mut health = NodeHealth::Running;
    // Planning a new mission's route is the controller's own work, like the step, so it counts
    // as compute in the next command's stamp, not as round trip: the simulator sends the
    // mission just before its first observation, whose round trip the planning would delay.
    let mut planning = Duration::ZERO;
    let mut told_never_came = false;
    let mut orders = Orders::default();
    loop {
        let wait = next_beat.saturating_duration_since(Instant::now());
        link.wait(wait.min(opts.heartbeat))?;
        orders.take(&link, pilot, &mut stats, &mut planning, event)?;
        // Each observation is answered as it is taken, oldest first, as the bare ping-pong
        // answers: a newer one found behind it is answered next. (Looking for a newer one
        // first put a receive call inside every round trip.) The simulator drops answers to
        // ticks it has sailed, or counts them late; a tick of a mission since replaced makes
        // the controller plan that mission, and the next tick plans the new one again.
        while let Some(obs) = link.receive_observation()? {
            let arrived = Instant::now();
            if !orders.is_for(&obs) {
                // The order of a new mission is sent before its first observation, but can
                // land between the look for orders above and this one: stepped on the old
                // mission, that tick left the in-process trajectory (greedy steered for the
                // old destination) whenever the machine was busy.
                orders.take(&link, pilot, &mut stats, &mut planning, event)?;
            }
            let cmd = match obs.validate() {
                Ok(()) => orders.tell_refused(&obs, pilot.step(&obs)),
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
        link.send_heartbeat(&own_heartbeat(seq, NodeRole::Controller, h))?;
        seq += 1;
        if stop {
            return Ok((ControllerExit::Stopped, stats));
        }
        next_beat = now + opts.heartbeat;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::{Heartbeat, MissionKind, MissionMessage};
    use crate::ports::SimLink;

    /// A pilot that logs what it is given and, while it steps one mission's observation,
    /// publishes the next mission's order and first observation, as a simulator a tick ahead
    /// of it would: they land between the controller's look for orders and its next
    /// observation.
    struct RacingPilot {
        sim: SimLink,
        log: Vec<(&'static str, u32)>,
    }

    const LAST: u32 = 3;

    /// A controller that exits when the test's simulator stops, or within seconds without one.
    fn test_options(run: &RunId) -> ControllerNodeOptions {
        ControllerNodeOptions {
            sim_timeout: Duration::from_secs(5),
            startup_timeout: Some(Duration::from_secs(5)),
            on_sim_lost: SimLostPolicy::Exit,
            ..ControllerNodeOptions::new(run.clone())
        }
    }

    /// The simulator's ports of `run`, once the controller's are open (its first heartbeat).
    fn sim_once_the_controller_is_up(run: &RunId) -> SimLink {
        let sim = SimLink::open(run, Waiting::Blocking).unwrap();
        let until = Instant::now() + Duration::from_secs(30);
        while sim.receive_heartbeat().unwrap().is_none() {
            assert!(Instant::now() < until, "no controller heartbeat");
            std::thread::sleep(Duration::from_millis(1));
        }
        sim
    }

    /// Runs the controller of `run` with `pilot` while a thread, once the controller's ports
    /// are open (its first heartbeat), sends mission 1's order and first observation.
    fn run_with_first_order(
        run: &RunId,
        pilot: &mut impl Pilot,
    ) -> (ControllerExit, ControllerStats) {
        let kick = {
            let run = run.clone();
            std::thread::spawn(move || {
                let sim = sim_once_the_controller_is_up(&run);
                let (m, obs) = order(1, 0);
                send_order(&sim, &m, &obs);
                std::thread::sleep(Duration::from_millis(100));
            })
        };
        let done = run_controller_node(&test_options(run), pilot, &mut |_| {}).unwrap();
        kick.join().unwrap();
        done
    }

    /// Publishes `m` and the observation it was sent for, and wakes the controller.
    fn send_order(sim: &SimLink, m: &MissionMessage, obs: &Observation) {
        sim.send_mission(m).unwrap();
        sim.send_observation(obs).unwrap();
        sim.wake_peer().unwrap();
    }

    /// Heard as the simulator first: only the simulator followed can stop.
    fn say_stopping(sim: &SimLink) {
        for (seq, health) in [(0, NodeHealth::Running), (1, NodeHealth::Stopping)] {
            let h = Heartbeat::new(seq, 1, NodeRole::Simulator, health);
            sim.send_heartbeat(&h).unwrap();
        }
    }

    fn order(mission: u32, tick: u64) -> (MissionMessage, Observation) {
        let destination = [mission as f32, 0.0];
        let m = MissionMessage::new(mission, MissionKind::Start, tick, [0.0; 2], destination);
        let obs = Observation {
            tick,
            mission,
            destination,
            ..Default::default()
        };
        (m, obs)
    }

    impl Pilot for RacingPilot {
        fn start(&mut self, m: &MissionMessage) {
            self.log.push(("start", m.mission));
        }

        fn step(&mut self, obs: &Observation) -> Command {
            self.log.push(("step", obs.mission));
            if obs.mission < LAST {
                let (m, next) = order(obs.mission + 1, obs.tick + 1);
                send_order(&self.sim, &m, &next);
            } else {
                say_stopping(&self.sim);
            }
            Command::all_stop(obs.tick, obs.mission, ControllerStatus::Ok)
        }
    }

    #[test]
    fn a_missions_order_landing_just_before_its_first_observation_is_taken_first() {
        // The controller looked for orders once a wake-up and then answered every observation
        // waiting: an order and observation landing in between had the observation stepped on
        // the previous mission (greedy steered for the old destination, and a lockstep soak
        // on a busy machine left the in-process trajectories).
        let run = RunId::fresh();
        let mut pilot = RacingPilot {
            sim: SimLink::open(&run, Waiting::Blocking).unwrap(),
            log: Vec::new(),
        };
        let (exit, stats) = run_with_first_order(&run, &mut pilot);
        assert_eq!(exit, ControllerExit::Finished);
        assert_eq!(stats.commands, u64::from(LAST));
        let expected: Vec<_> = (1..=LAST)
            .flat_map(|m| [("start", m), ("step", m)])
            .collect();
        assert_eq!(pilot.log, expected);
    }

    /// A pilot that logs what it is given and, while it steps tick 0, publishes a `Resume` of
    /// the same mission and the observation of tick 1 it was sent for, as a simulator that
    /// lost and found its controller would.
    struct ResumingPilot {
        sim: SimLink,
        log: Vec<(&'static str, u64)>,
    }

    impl Pilot for ResumingPilot {
        fn start(&mut self, m: &MissionMessage) {
            self.log.push(("start", m.tick));
        }

        fn step(&mut self, obs: &Observation) -> Command {
            self.log.push(("step", obs.tick));
            if obs.tick == 0 {
                let (start, first) = order(1, 0);
                let resume =
                    MissionMessage::new(1, MissionKind::Resume, 1, [5.0, 5.0], start.destination);
                let next = Observation {
                    tick: 1,
                    flags: Observation::NEW_ORDER,
                    ..first
                };
                send_order(&self.sim, &resume, &next);
            } else {
                say_stopping(&self.sim);
            }
            Command::all_stop(obs.tick, obs.mission, ControllerStatus::Ok)
        }
    }

    #[test]
    fn a_resume_of_the_mission_under_way_landing_just_before_its_observation_is_taken_first() {
        // A resume changes neither the mission nor the destination, so its observation looked
        // like the old order's: landing between the look for orders and the observation, it
        // left that tick on the plan it replaced.
        let run = RunId::fresh();
        let mut pilot = ResumingPilot {
            sim: SimLink::open(&run, Waiting::Blocking).unwrap(),
            log: Vec::new(),
        };
        let (exit, stats) = run_with_first_order(&run, &mut pilot);
        assert_eq!(exit, ControllerExit::Finished);
        assert_eq!(stats.commands, 2);
        assert_eq!(
            pilot.log,
            [("start", 0), ("step", 0), ("start", 1), ("step", 1)]
        );
    }

    /// Steers every observation with `Ok`, as a controller with a route does.
    struct SteeringPilot;

    impl Pilot for SteeringPilot {
        fn start(&mut self, _: &MissionMessage) {}

        fn step(&mut self, obs: &Observation) -> Command {
            Command {
                action: 0,
                ..Command::all_stop(obs.tick, obs.mission, ControllerStatus::Ok)
            }
        }
    }

    #[test]
    fn a_refused_mission_order_is_told_back_on_that_missions_commands() {
        // A malformed order was refused with a log line and a counter only: its sender never
        // learnt, as every command of the mission said `Ok`.
        let run = RunId::fresh();
        let opts = test_options(&run);
        let sim = std::thread::spawn(move || {
            let sim = sim_once_the_controller_is_up(&run);
            let until = Instant::now() + Duration::from_secs(30);
            let mut statuses = Vec::new();
            let (good, _) = order(2, 1);
            let not_finite = MissionMessage {
                destination: [f32::NAN, 0.0],
                ..order(1, 0).0
            };
            for (m, obs) in [(not_finite, order(1, 0).1), (good, order(2, 1).1)] {
                send_order(&sim, &m, &obs);
                loop {
                    assert!(Instant::now() < until, "no command");
                    sim.wait(Duration::from_millis(10)).unwrap();
                    if let Some((c, _)) = sim.receive_command().unwrap() {
                        statuses.push((c.mission, c.action, c.status));
                        break;
                    }
                }
            }
            say_stopping(&sim);
            statuses
        });
        let mut events = Vec::new();
        let (exit, stats) = run_controller_node(&opts, &mut SteeringPilot, &mut |e| {
            events.push(e.to_owned())
        })
        .unwrap();
        let statuses = sim.join().unwrap();
        assert_eq!(exit, ControllerExit::Finished);
        assert_eq!(stats.rejected_other, 1);
        assert!(
            events.iter().any(|e| e.contains("not finite")),
            "{events:?}"
        );
        assert_eq!(
            statuses,
            [
                (1, 0, ControllerStatus::OrderRefused as u8),
                (2, 0, ControllerStatus::Ok as u8)
            ]
        );
    }
}
