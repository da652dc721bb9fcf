//! The simulator process's loop: publish each tick's observation, wait for its command, step
//! the world; notice a lost controller, stop the vessel, resume when one comes back.
//!
//! **Lockstep** (tests, evaluation): tick N is published and the world advances only on the
//! command for tick N, so the trajectory is exactly the in-process evaluation's. A tick left
//! unanswered for `lockstep_timeout` is published again (a deadline miss); after
//! `failsafe_ticks` misses in a row, or as soon as the controller's heartbeats stop or say it
//! is stopping, the controller is lost: that tick is sailed as an all-stop (a lost tick), the
//! world waits, and the mission resumes (sent again with `Resume`) when a controller's
//! heartbeat returns. A new controller process heard before the old one was found lost is
//! sent the mission too.
//!
//! **Real time**: a tick every `period`; a command not there by the end of its period is a
//! deadline miss and the previous command holds; `failsafe_ticks` misses in a row, or silent
//! heartbeats, engage all-stop until a controller returns. A missed tick whose command never
//! arrives, even late, is a lost tick. A tick the simulator itself begins a whole period late
//! (a mission's set-up, a stalled machine) restarts the schedule from then: an overrun, not
//! the controller's miss.
//!
//! In both modes a controller lost for longer than `controller_wait` ends the run with
//! [`SimNodeError::NoController`].

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use vnplv_interfaces::{
    Action, ControllerStatus, EpisodeEnd, MissionKind, MissionMessage, NodeHealth, NodeRole,
    Observation, Order,
};
use vnplv_link::Heard;
use vnplv_link::{
    Latencies, LatencySummary, LinkError, Liveness, RunId, SimLink, Waiting, clean_dead_nodes,
    own_heartbeat,
};

use super::controller_presence::ControllerPresence;
use super::kept_events::KeptEvents;
use crate::env::{Env, ResetError};
use crate::eval::{MissionResult, mission_seed};
use crate::mission::Mission;

/// How ticks are paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopMode {
    /// Each tick waits for its command.
    Lockstep,
    /// A tick every period, whatever the controller does.
    Realtime {
        /// The period.
        period: Duration,
    },
}

impl LoopMode {
    /// The real-time period the command lines take when none is given, milliseconds: 50 Hz,
    /// a usual rate for a vessel's control loop, and one `vnplv-sim`, `vnplv run` and
    /// `vnplv soak` share.
    pub const DEFAULT_PERIOD_MS: u64 = 20;
}

/// How the simulator process runs.
#[derive(Debug, Clone)]
pub struct SimNodeOptions {
    /// The run whose services to open.
    pub run: RunId,
    /// Lockstep or real time.
    pub mode: LoopMode,
    /// Blocking wake-ups or busy polling.
    pub waiting: Waiting,
    /// Interval of its own heartbeats.
    pub heartbeat: Duration,
    /// Controller heartbeat silence after which it is lost.
    pub controller_timeout: Duration,
    /// Lockstep: how long a tick waits for its command before it is published again.
    pub lockstep_timeout: Duration,
    /// Missed ticks in a row that make the controller lost (3).
    pub failsafe_ticks: u32,
    /// How long to wait for a first controller, or for a lost one to come back.
    pub controller_wait: Duration,
    /// Start no mission after this long (a timed soak); `None`: sail them all.
    pub max_duration: Option<Duration>,
}

impl SimNodeOptions {
    /// The defaults for `run` in `mode`.
    pub fn new(run: RunId, mode: LoopMode) -> Self {
        Self {
            run,
            mode,
            waiting: Waiting::Blocking,
            heartbeat: Duration::from_millis(10),
            controller_timeout: Duration::from_millis(500),
            lockstep_timeout: Duration::from_millis(200),
            failsafe_ticks: 3,
            controller_wait: Duration::from_secs(30),
            max_duration: None,
        }
    }
}

/// The loop's statistics (`"ipc"` in `vnplv run --json`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoopStats {
    /// Observation sent → its command received, less the controller's own compute, ns.
    pub rtt_ns: LatencySummary,
    /// The controller's compute per command, as it stamped it, ns.
    pub compute_ns: LatencySummary,
    /// Ticks whose command was not there in time.
    pub deadline_misses: u64,
    /// Ticks sailed without their command ever arriving.
    pub lost_ticks: u64,
    /// Times the controller was lost.
    pub controller_lost: u64,
    /// Commands refused (malformed, or for a tick not asked).
    pub rejected: u64,
    /// Missions whose order the controller refused as malformed (`OrderRefused`, told on
    /// the mission's commands; it sails them planned from the observations).
    #[serde(default)]
    pub orders_refused: u64,
    /// Ticks sailed.
    pub ticks: u64,
    /// Wall time from the first mission sent to the last one ended, ns: over `ticks`, the
    /// loop's tick interval, which a paced ping-pong copies.
    pub sailing_ns: u64,
    /// Real time: ticks the simulator began a whole period late, by its own doing (physics,
    /// or the machine); the schedule starts again from each, and they are not misses.
    #[serde(default)]
    pub overruns: u64,
    /// Events told but not kept in the record, past the first [`MAX_KEPT_EVENTS`].
    #[serde(default)]
    pub events_dropped: u64,
}

/// Events a record keeps (see [`KeptEvents`]).
pub const MAX_KEPT_EVENTS: usize = 10_000;

/// Something the loop noticed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum SimEvent {
    /// A controller's first heartbeat (or its first after a loss).
    ControllerFound {
        /// The tick about to be sailed.
        tick: u64,
        /// Its process id.
        pid: u32,
    },
    /// The controller was declared lost.
    ControllerLost {
        /// The tick left unanswered.
        tick: u64,
        /// The mission sailing.
        mission: u32,
        /// The last tick it answered, if any.
        last_answered: Option<u64>,
    },
    /// The vessel was ordered to all-stop by the failsafe.
    AllStop {
        /// The tick sailed as all-stop.
        tick: u64,
        /// The mission.
        mission: u32,
    },
    /// The mission was sent again: to a controller back after a loss, or to a new process
    /// heard in place of the one sailing.
    Resumed {
        /// The first tick it applies to.
        tick: u64,
        /// The mission.
        mission: u32,
    },
    /// The goals could not be planned again from where the vessel resumed; the mission kept
    /// the plan it had.
    ReplanFailed {
        /// The tick it resumed at.
        tick: u64,
        /// The mission.
        mission: u32,
        /// The planner's reason.
        why: String,
    },
    /// The controller refused the mission's order as malformed and sails it planned from
    /// the observations; told once a mission.
    OrderRefused {
        /// The tick whose command said so first.
        tick: u64,
        /// The mission.
        mission: u32,
    },
    /// A command was refused.
    Rejected {
        /// The tick being waited for.
        tick: u64,
        /// Why.
        why: String,
    },
}

/// Why the loop stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimNodeError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// A mission could not start.
    #[error(transparent)]
    Reset(#[from] ResetError),
    /// No controller came (or came back) in time.
    #[error("no controller on run {run} within {secs} s")]
    NoController {
        /// The run.
        run: RunId,
        /// The wait, seconds.
        secs: u64,
    },
    /// SIGINT or SIGTERM.
    #[error("stopped by a signal")]
    Stopped,
}

/// What one tick's exchange gave.
enum Answer {
    Order(Option<Action>),
    Lost,
}

struct Loop<'a> {
    link: SimLink,
    opts: &'a SimNodeOptions,
    controller: Liveness,
    stats: LoopStats,
    rtt: Latencies,
    compute: Latencies,
    event: &'a mut dyn FnMut(&SimEvent),
    events: KeptEvents<SimEvent>,
    seq: u64,
    next_beat: Instant,
    /// Whether the controller is lost, and whether the one heard has the mission.
    presence: ControllerPresence,
    last_answered: Option<u64>,
    held: Option<Action>,
    next_tick_at: Option<Instant>,
    /// Real time: a missed tick (mission, tick) whose command may still arrive late. The
    /// mission too: the last tick of one mission is answered during the next one's first.
    overdue: Option<(u32, u64)>,
    /// Real time: ticks missed in a row.
    misses: u32,
    /// The last mission the controller said it refused the order of.
    order_refused: Option<u32>,
    /// Whether the command taken for the tick just answered said the shield overrode the
    /// network; counted once, by the mission's loop.
    overrode: bool,
}

impl Loop<'_> {
    fn emit(&mut self, e: SimEvent) {
        (self.event)(&e);
        self.events.push(e);
    }

    /// Heartbeats both ways when due; `tick` is the tick about to be sailed.
    fn beat(&mut self, tick: u64, health: NodeHealth) -> Result<(), SimNodeError> {
        let now = Instant::now();
        if now < self.next_beat {
            return Ok(());
        }
        self.next_beat = now + self.opts.heartbeat;
        if self.link.stop_requested() {
            let h = own_heartbeat(self.seq, NodeRole::Simulator, NodeHealth::Stopping);
            self.link.send_heartbeat(&h)?;
            return Err(SimNodeError::Stopped);
        }
        let h = own_heartbeat(self.seq, NodeRole::Simulator, health);
        self.link.send_heartbeat(&h)?;
        self.seq += 1;
        while let Some(h) = self.link.receive_heartbeat()? {
            match self.controller.heard(&h, now) {
                Ok(Heard::New { pid }) => {
                    self.presence.heard_new();
                    self.emit(SimEvent::ControllerFound { tick, pid });
                }
                // A controller stopping on SIGTERM is lost at once (`just_lost` tells it).
                Ok(Heard::Same | Heard::Stopping) => {}
                Err(e) => self.reject(tick, e.to_string()),
            }
        }
        Ok(())
    }

    /// Waits until a controller's heartbeat is heard (again), unless one was heard back
    /// already since the mission began (a return heard while the lost tick was exchanged).
    fn await_controller(&mut self, tick: u64) -> Result<(), SimNodeError> {
        let until = Instant::now() + self.opts.controller_wait;
        while !self.presence.needs_mission() {
            if Instant::now() > until {
                return Err(SimNodeError::NoController {
                    run: self.opts.run.clone(),
                    secs: self.opts.controller_wait.as_secs(),
                });
            }
            self.link.wait(self.opts.heartbeat)?;
            // Commands of a controller that is gone, or answers to ticks already sailed.
            while self.link.receive_command()?.is_some() {}
            self.beat(tick, NodeHealth::PeerLost)?;
        }
        Ok(())
    }

    fn lost(&self) -> bool {
        self.presence.is_lost()
    }

    /// Fails once the controller has been lost for longer than `controller_wait`. Lockstep
    /// waits in `await_controller`, which has the same limit; real time sails on, all-stop,
    /// and without this a dead controller left every remaining mission to drift to its step
    /// limit, one period a tick (hours, for a soak).
    fn give_up_after_controller_wait(&self) -> Result<(), SimNodeError> {
        match self.presence.lost_for(Instant::now()) {
            Some(d) if d > self.opts.controller_wait => Err(SimNodeError::NoController {
                run: self.opts.run.clone(),
                secs: self.opts.controller_wait.as_secs(),
            }),
            _ => Ok(()),
        }
    }

    /// Takes in every command waiting, keeping in `answer` the first valid order for `obs`,
    /// its round trip counted from `asked`, when `obs` was first sent.
    ///
    /// The first, not the last: an observation sent again (lockstep, after a late answer) is
    /// answered twice by a controller that answers each one it takes, the second time with an
    /// all-stop for a tick it has already answered, and keeping the last sailed that tick
    /// stopped, off the in-process trajectory.
    fn drain(
        &mut self,
        obs: &Observation,
        asked: Instant,
        answer: &mut Option<Option<Action>>,
    ) -> Result<(), SimNodeError> {
        while let Some((c, stamp)) = self.link.receive_command()? {
            if Some((c.mission, c.tick)) == self.overdue {
                // A late answer settles its tick only if it is one: a malformed one is
                // refused like any other, and the tick stays owed (then lost).
                match c.validate() {
                    Ok(_) => self.overdue = None,
                    Err(e) => self.reject(obs.tick, e.to_string()),
                }
                continue;
            }
            if c.tick != obs.tick || c.mission != obs.mission {
                // Ticks count across missions: one asked now belongs to this mission alone.
                if c.tick > obs.tick {
                    self.reject(
                        obs.tick,
                        format!("command for tick {} not yet asked", c.tick),
                    );
                } else if c.tick == obs.tick {
                    let why = format!(
                        "command for tick {} of mission {}, which is mission {}'s",
                        c.tick, c.mission, obs.mission
                    );
                    self.reject(obs.tick, why);
                }
                continue;
            }
            match c.validate() {
                Ok(_) if answer.is_some() => {}
                Ok((order, status)) => {
                    if status == ControllerStatus::OrderRefused
                        && self.order_refused != Some(obs.mission)
                    {
                        self.order_refused = Some(obs.mission);
                        self.stats.orders_refused += 1;
                        self.emit(SimEvent::OrderRefused {
                            tick: obs.tick,
                            mission: obs.mission,
                        });
                    }
                    let rtt = asked.elapsed().as_nanos() as u64;
                    self.rtt.record(rtt.saturating_sub(stamp.compute_ns));
                    self.compute.record(stamp.compute_ns);
                    *answer = Some(match order {
                        Order::Move(a) => Some(a),
                        Order::AllStop => None,
                    });
                    self.overrode = c.shield_overrode();
                }
                Err(e) => self.reject(obs.tick, e.to_string()),
            }
        }
        Ok(())
    }

    /// Counts and tells a message refused at `tick`.
    fn reject(&mut self, tick: u64, why: String) {
        self.stats.rejected += 1;
        self.emit(SimEvent::Rejected { tick, why });
    }

    /// Real time: gives the run's last missed tick one period to be answered late, as every
    /// other missed tick has, before it is counted lost.
    fn settle_overdue(&mut self) -> Result<(), SimNodeError> {
        let LoopMode::Realtime { period } = self.opts.mode else {
            return Ok(());
        };
        let until = Instant::now() + period;
        while let Some(late) = self.overdue {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                self.stats.lost_ticks += 1;
                self.overdue = None;
                break;
            }
            self.link.wait_precisely(left)?;
            while let Some((c, _)) = self.link.receive_command()? {
                if (c.mission, c.tick) == late {
                    match c.validate() {
                        Ok(_) => self.overdue = None,
                        Err(e) => self.reject(c.tick, e.to_string()),
                    }
                }
            }
        }
        Ok(())
    }

    /// Sends `obs` and wakes the controller; the instant the round trip began. It is taken
    /// before the send: a controller already awake can answer before the wake-up call returns,
    /// and a clock started after it read round trips shorter than the controller's compute.
    fn publish(&mut self, obs: &Observation) -> Result<Instant, SimNodeError> {
        let sent = Instant::now();
        self.link.send_observation(obs)?;
        self.link.wake_peer()?;
        Ok(sent)
    }

    fn exchange(&mut self, obs: &Observation) -> Result<Answer, SimNodeError> {
        let health = if self.lost() {
            NodeHealth::PeerLost
        } else {
            NodeHealth::Running
        };
        self.beat(obs.tick, health)?;
        match self.opts.mode {
            LoopMode::Lockstep => self.exchange_lockstep(obs),
            LoopMode::Realtime { period } => self.exchange_realtime(obs, period),
        }
    }

    fn exchange_lockstep(&mut self, obs: &Observation) -> Result<Answer, SimNodeError> {
        let mut misses = 0;
        let asked = self.publish(obs)?;
        let mut sent = asked;
        let mut answer = None;
        loop {
            let left = self.opts.lockstep_timeout.saturating_sub(sent.elapsed());
            self.link.wait(left.min(self.opts.heartbeat))?;
            self.drain(obs, asked, &mut answer)?;
            if let Some(order) = answer {
                self.last_answered = Some(obs.tick);
                return Ok(Answer::Order(order));
            }
            self.beat(obs.tick, NodeHealth::Running)?;
            if self.controller.just_lost(Instant::now()) {
                return Ok(Answer::Lost);
            }
            if sent.elapsed() >= self.opts.lockstep_timeout {
                misses += 1;
                self.stats.deadline_misses += 1;
                if misses >= self.opts.failsafe_ticks {
                    self.controller.mark_lost();
                    return Ok(Answer::Lost);
                }
                sent = self.publish(obs)?;
            }
        }
    }

    fn exchange_realtime(
        &mut self,
        obs: &Observation,
        period: Duration,
    ) -> Result<Answer, SimNodeError> {
        let now = Instant::now();
        let mut start = self.next_tick_at.unwrap_or(now);
        if now >= start + period {
            // The simulator itself is a whole period late (its physics, or the machine):
            // holding to the old schedule would publish ticks whose deadlines are gone and
            // blame the controller for each; the schedule starts again from now.
            self.stats.overruns += 1;
            start = now;
        }
        let deadline = start + period;
        self.next_tick_at = Some(deadline);
        let sent = self.publish(obs)?;
        let mut got = None;
        let health = if self.lost() {
            NodeHealth::PeerLost
        } else {
            NodeHealth::Running
        };
        loop {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            self.link
                .wait_precisely((deadline - now).min(self.opts.heartbeat))?;
            self.drain(obs, sent, &mut got)?;
            self.beat(obs.tick, health)?;
        }
        if self.overdue.take().is_some() {
            self.stats.lost_ticks += 1;
        }
        match got {
            // Answered in time: sailed, even if the controller said after it that it is
            // stopping (SIGTERM); that loss is taken at the next tick.
            Some(order) => {
                self.last_answered = Some(obs.tick);
                self.held = order;
                self.misses = 0;
                Ok(Answer::Order(order))
            }
            None => {
                let silent = self.controller.just_lost(Instant::now());
                self.stats.deadline_misses += 1;
                self.overdue = Some((obs.mission, obs.tick));
                self.misses += 1;
                if silent || self.misses >= self.opts.failsafe_ticks || self.lost() {
                    if !self.lost() {
                        self.controller.mark_lost();
                    }
                    Ok(Answer::Lost)
                } else {
                    Ok(Answer::Order(self.held))
                }
            }
        }
    }

    /// Sails mission `m` from `tick` to its end, in `env`, seeded as the in-process evaluation
    /// seeds it; `tick` is left at the next mission's first.
    fn sail(
        &mut self,
        env: &mut Env<'_>,
        m: Mission,
        seed: u64,
        next_tick: &mut u64,
    ) -> Result<MissionResult, SimNodeError> {
        let mut tick = *next_tick;
        let mut obs = env.reset(&m, mission_seed(seed, m.id))?;
        self.link.send_mission(&MissionMessage::new(
            m.id,
            MissionKind::Start,
            tick,
            m.origin,
            m.destination,
        ))?;
        // A controller heard back after the last mission's loss has this start order for
        // its resume; forgetting that it came back would wait for it for ever.
        if self.presence.briefed() {
            self.misses = 0;
        }
        self.held = None;
        let mut reward = 0.0f64;
        let mut overrides = 0u64;
        let mut order_tick = tick;
        let end = loop {
            obs.tick = tick;
            if tick == order_tick {
                obs.flags |= Observation::NEW_ORDER;
            }
            let order = match self.exchange(&obs)? {
                Answer::Order(o) => {
                    overrides += u64::from(core::mem::take(&mut self.overrode));
                    o
                }
                Answer::Lost => {
                    if !self.lost() {
                        // One heard before the loss is forgotten with it: the mission is
                        // sent again to the next one heard after it.
                        self.presence.lost_at(Instant::now());
                        self.stats.controller_lost += 1;
                        let last_answered = self.last_answered;
                        self.emit(SimEvent::ControllerLost {
                            tick,
                            mission: m.id,
                            last_answered,
                        });
                        self.emit(SimEvent::AllStop {
                            tick,
                            mission: m.id,
                        });
                    }
                    if self.opts.mode == LoopMode::Lockstep {
                        self.stats.lost_ticks += 1;
                    }
                    self.give_up_after_controller_wait()?;
                    None
                }
            };
            let r = match env.step(order) {
                Ok(r) => r,
                Err(_) => break env.end().unwrap_or(EpisodeEnd::StepLimit),
            };
            tick += 1;
            self.stats.ticks += 1;
            reward += f64::from(r.reward);
            obs = r.observation;
            if let Some(e) = r.end {
                break e;
            }
            if self.lost() && self.opts.mode == LoopMode::Lockstep {
                // The vessel has been stopped; virtual time waits for a controller.
                self.await_controller(tick)?;
            }
            // Back after a loss, or a new process in place of one not yet found lost (a
            // restart inside the heartbeat timeout): either lacks the mission.
            if self.presence.needs_mission() {
                self.presence.briefed();
                self.held = None;
                self.misses = 0;
                let here = obs.position;
                self.link.send_mission(&MissionMessage::new(
                    m.id,
                    MissionKind::Resume,
                    tick,
                    here,
                    m.destination,
                ))?;
                order_tick = tick;
                self.emit(SimEvent::Resumed {
                    tick,
                    mission: m.id,
                });
                // The controller plans its route again from here, so the mission is judged
                // on that route too.
                if let Err(e) = env.replan_from_here() {
                    self.emit(SimEvent::ReplanFailed {
                        tick,
                        mission: m.id,
                        why: e.to_string(),
                    });
                }
            }
        };
        *next_tick = tick;
        Ok(MissionResult {
            mission: m,
            end,
            decisions: env.tick(),
            shield_overrides: overrides,
            reward,
            goals: env.goals().to_vec(),
            track: env.track().to_vec(),
            obstacle_track: env.obstacle_track().to_vec(),
        })
    }
}

/// What a loop sailed: its statistics and events, and why it stopped early if it did.
#[derive(Debug)]
pub struct SimNodeRun {
    /// The loop's statistics, up to where it stopped.
    pub stats: LoopStats,
    /// What the loop noticed, in order.
    pub events: Vec<SimEvent>,
    /// Why it stopped early (a controller that never came back, a signal, iceoryx2), or failed
    /// after its last mission (waiting for a late answer): what it sailed is kept all the same.
    pub ended_early: Option<SimNodeError>,
}

/// Runs `missions` through the loop, one after the other in `env`, each seeded as the
/// in-process evaluation seeds it (`mission_seed(seed, id)`). `on_result` is given each
/// mission as it ends; `event` is told what the loop notices. Fails only if the loop cannot
/// start; a loop that stops early returns what it sailed, with why.
pub fn run_sim_node(
    env: &mut Env<'_>,
    missions: &mut dyn Iterator<Item = Mission>,
    seed: u64,
    opts: &SimNodeOptions,
    on_result: &mut dyn FnMut(MissionResult),
    event: &mut dyn FnMut(&SimEvent),
) -> Result<SimNodeRun, SimNodeError> {
    clean_dead_nodes();
    let link = SimLink::open(&opts.run, opts.waiting)?;
    let mut lp = Loop {
        link,
        opts,
        controller: Liveness::new(NodeRole::Controller, opts.controller_timeout),
        stats: LoopStats::default(),
        rtt: Latencies::default(),
        compute: Latencies::default(),
        event,
        events: KeptEvents::new(MAX_KEPT_EVENTS),
        seq: 0,
        next_beat: Instant::now(),
        presence: ControllerPresence::Awaiting,
        last_answered: None,
        held: None,
        next_tick_at: None,
        overdue: None,
        order_refused: None,
        misses: 0,
        overrode: false,
    };
    let mut tick = 0u64;
    let mut began = None;
    let result = (|| -> Result<(), SimNodeError> {
        lp.await_controller(tick)?;
        let began = *began.insert(Instant::now());
        for m in missions {
            if opts.max_duration.is_some_and(|d| began.elapsed() >= d) {
                break;
            }
            if lp.lost() && lp.opts.mode == LoopMode::Lockstep {
                // Lost at the tick that ended the last mission: virtual time waits here too,
                // or this mission's first tick went to the lost controller (three timeouts
                // more, and a tick sailed without it).
                lp.await_controller(tick)?;
            }
            on_result(lp.sail(env, m, seed, &mut tick)?);
        }
        lp.stats.sailing_ns = began.elapsed().as_nanos() as u64;
        lp.settle_overdue()
    })();
    let stopping = own_heartbeat(lp.seq, NodeRole::Simulator, NodeHealth::Stopping);
    let _ = lp.link.send_heartbeat(&stopping);
    if let (Err(_), Some(began), 0) = (&result, began, lp.stats.sailing_ns) {
        lp.stats.sailing_ns = began.elapsed().as_nanos() as u64;
    }
    // A run stopped early (a signal, a controller given up on) has no late answer to wait
    // for: a tick still owed then was never answered, and is lost.
    if lp.overdue.take().is_some() {
        lp.stats.lost_ticks += 1;
    }
    lp.stats.rtt_ns = lp.rtt.summary();
    lp.stats.compute_ns = lp.compute.summary();
    lp.stats.events_dropped = lp.events.dropped();
    Ok(SimNodeRun {
        stats: lp.stats,
        events: lp.events.into_vec(),
        ended_early: result.err(),
    })
}
