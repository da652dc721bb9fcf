//! [`Liveness`]: a peer's heartbeats, and when its silence counts as loss.

use std::sync::OnceLock;
use std::time::{Duration, Instant, SystemTime};

use crate::interfaces::{Heartbeat, HeartbeatError, NodeHealth, NodeRole};

/// Heartbeat `seq` of this process, as `role`, saying `health`: this process's pid and
/// start time ([`Heartbeat::started_ns`], the first call's clock) filled in.
pub fn own_heartbeat(seq: u64, role: NodeRole, health: NodeHealth) -> Heartbeat {
    static STARTED_NS: OnceLock<u64> = OnceLock::new();
    let started = *STARTED_NS.get_or_init(|| {
        SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
    });
    Heartbeat::new(seq, std::process::id(), role, health).started_at(started)
}

/// What one heartbeat told.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heard {
    /// A peer not heard before, or heard again after it was lost: a (re)start.
    New {
        /// Its process id.
        pid: u32,
    },
    /// The same peer, alive.
    Same,
    /// The peer says it is shutting down on request.
    Stopping,
}

/// Why a heartbeat was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LivenessError {
    /// The bytes do not decode.
    #[error("{0}")]
    Malformed(HeartbeatError),
    /// A heartbeat from a process of the wrong role.
    #[error("heartbeat from a {0:?}, expected the peer's role")]
    WrongRole(NodeRole),
}

/// Tracks one peer by its heartbeats.
#[derive(Debug, Clone)]
pub struct Liveness {
    role: NodeRole,
    timeout: Duration,
    last: Option<Instant>,
    /// The process followed: its pid and start time.
    peer: Option<(u32, u64)>,
    seq: u64,
    lost: bool,
    /// It said it is stopping, and `just_lost` has not told that yet.
    stopping: bool,
}

impl Liveness {
    /// A peer of `role`, lost after `timeout` without a heartbeat.
    pub fn new(role: NodeRole, timeout: Duration) -> Self {
        Self {
            role,
            timeout,
            last: None,
            peer: None,
            seq: 0,
            lost: false,
            stopping: false,
        }
    }

    /// Takes in one heartbeat received at `now`.
    pub fn heard(&mut self, h: &Heartbeat, now: Instant) -> Result<Heard, LivenessError> {
        let (role, health) = h.validate().map_err(LivenessError::Malformed)?;
        if role != self.role {
            return Err(LivenessError::WrongRole(role));
        }
        let same_process = self.peer == Some((h.pid, h.started_ns));
        if health == NodeHealth::Stopping {
            // Only the peer followed can stop: the last words of one it has replaced (read
            // after the new one's first heartbeat) would mark the new one lost.
            if !same_process {
                return Ok(Heard::Same);
            }
            self.last = None;
            self.stopping = true;
            return Ok(Heard::Stopping);
        }
        if same_process && self.last.is_some() && h.seq <= self.seq {
            // Left in the buffer from before: says nothing about now.
            return Ok(Heard::Same);
        }
        if let Some((_, followed_ns)) = self.peer
            && !same_process
            && h.started_ns <= followed_ns
            && self.alive(now)
        {
            // An older process than the one followed, beating again (one that stalled, was
            // replaced, and woke): followed, the two took turns every heartbeat.
            return Ok(Heard::Same);
        }
        let new = self.lost || !same_process || self.last.is_none();
        self.last = Some(now);
        self.peer = Some((h.pid, h.started_ns));
        self.seq = h.seq;
        self.lost = false;
        // A successor heard in the same batch as its predecessor's last words does not take
        // the loss back: told, the tick owed by the one that stopped is all-stopped at once
        // instead of waiting out three timeouts, and the successor is found again after it.
        if same_process {
            self.stopping = false;
        }
        Ok(if new {
            Heard::New { pid: h.pid }
        } else {
            Heard::Same
        })
    }

    /// Whether a heartbeat came within the timeout before `now`.
    pub fn alive(&self, now: Instant) -> bool {
        !self.lost
            && self
                .last
                .is_some_and(|t| now.saturating_duration_since(t) <= self.timeout)
    }

    /// True once, at the first call after a peer that was alive fell silent or said it is
    /// stopping (then at once, not a timeout later).
    pub fn just_lost(&mut self, now: Instant) -> bool {
        if std::mem::take(&mut self.stopping) {
            let first = !self.lost;
            self.lost = true;
            return first;
        }
        if self.lost || self.last.is_none() || self.alive(now) {
            return false;
        }
        self.lost = true;
        true
    }

    /// Declares the peer lost now (its ticks went unanswered), whatever its heartbeats say.
    pub fn mark_lost(&mut self) {
        self.lost = true;
    }

    /// The peer's process id, once heard.
    pub fn pid(&self) -> Option<u32> {
        self.peer.map(|p| p.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loss_and_return_are_told_once() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mut l = Liveness::new(NodeRole::Simulator, ms(50));
        // A later pid is a later process here.
        let hb = |seq, pid: u32| {
            Heartbeat::new(seq, pid, NodeRole::Simulator, NodeHealth::Running)
                .started_at(u64::from(pid))
        };
        assert!(!l.alive(t0) && !l.just_lost(t0 + ms(500)));
        assert_eq!(l.heard(&hb(0, 7), t0), Ok(Heard::New { pid: 7 }));
        assert_eq!(l.heard(&hb(1, 7), t0 + ms(10)), Ok(Heard::Same));
        assert!(l.alive(t0 + ms(60)) && !l.just_lost(t0 + ms(60)));
        assert!(l.just_lost(t0 + ms(61)) && !l.just_lost(t0 + ms(62)));
        // A stale heartbeat from before the loss does not bring the peer back.
        assert_eq!(l.heard(&hb(1, 7), t0 + ms(65)), Ok(Heard::Same));
        assert!(!l.alive(t0 + ms(65)));
        assert_eq!(l.heard(&hb(2, 7), t0 + ms(70)), Ok(Heard::New { pid: 7 }));
        assert_eq!(l.heard(&hb(0, 8), t0 + ms(71)), Ok(Heard::New { pid: 8 }));
        let other = Heartbeat::new(0, 9, NodeRole::Controller, NodeHealth::Running);
        assert_eq!(
            l.heard(&other, t0),
            Err(LivenessError::WrongRole(NodeRole::Controller))
        );
        let bad = Heartbeat {
            health: 9,
            ..hb(5, 8)
        };
        assert!(matches!(
            l.heard(&bad, t0),
            Err(LivenessError::Malformed(_))
        ));
        // A replaced peer's last heartbeat says nothing of the one followed now.
        let old = Heartbeat::new(3, 7, NodeRole::Simulator, NodeHealth::Stopping).started_at(7);
        assert_eq!(l.heard(&old, t0 + ms(72)), Ok(Heard::Same));
        assert!(l.alive(t0 + ms(72)));
        let stop = Heartbeat::new(1, 8, NodeRole::Simulator, NodeHealth::Stopping).started_at(8);
        assert_eq!(l.heard(&stop, t0 + ms(72)), Ok(Heard::Stopping));
        // Saying so is a loss at once, told once.
        assert!(l.just_lost(t0 + ms(73)) && !l.just_lost(t0 + ms(74)));
        assert_eq!(l.heard(&hb(2, 8), t0 + ms(75)), Ok(Heard::New { pid: 8 }));
    }

    #[test]
    fn a_stop_read_in_one_batch_with_its_successors_first_beat_is_still_a_loss() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let hb = |seq, pid: u32, health| {
            Heartbeat::new(seq, pid, NodeRole::Controller, health).started_at(u64::from(pid))
        };
        let mut l = Liveness::new(NodeRole::Controller, ms(500));
        assert_eq!(
            l.heard(&hb(0, 1, NodeHealth::Running), t0),
            Ok(Heard::New { pid: 1 })
        );
        assert_eq!(
            l.heard(&hb(1, 1, NodeHealth::Stopping), t0 + ms(10)),
            Ok(Heard::Stopping)
        );
        assert_eq!(
            l.heard(&hb(0, 2, NodeHealth::Running), t0 + ms(10)),
            Ok(Heard::New { pid: 2 })
        );
        assert!(l.just_lost(t0 + ms(11)) && !l.just_lost(t0 + ms(12)));
        // The successor, forgotten with the loss by a simulator, is found again.
        assert_eq!(
            l.heard(&hb(1, 2, NodeHealth::Running), t0 + ms(20)),
            Ok(Heard::New { pid: 2 })
        );
        assert!(l.alive(t0 + ms(21)) && !l.just_lost(t0 + ms(21)));
    }

    #[test]
    fn a_peer_restarted_under_its_old_pid_is_heard_at_once() {
        // A controller in its own pid namespace is pid 1 in every life: its restart, counting
        // from 0 again, was taken for stale beats of the one before until it passed the old
        // count (a minute of beats) or never, and the loop gave up.
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let hb = |seq, started| {
            Heartbeat::new(seq, 1, NodeRole::Controller, NodeHealth::Running).started_at(started)
        };
        let mut l = Liveness::new(NodeRole::Controller, ms(500));
        assert_eq!(l.heard(&hb(6_000, 100), t0), Ok(Heard::New { pid: 1 }));
        // Killed and restarted within the timeout, and after it.
        assert_eq!(
            l.heard(&hb(0, 200), t0 + ms(100)),
            Ok(Heard::New { pid: 1 })
        );
        assert!(l.alive(t0 + ms(550)) && l.just_lost(t0 + ms(601)));
        assert_eq!(
            l.heard(&hb(0, 300), t0 + ms(700)),
            Ok(Heard::New { pid: 1 })
        );
        assert_eq!(l.heard(&hb(1, 300), t0 + ms(710)), Ok(Heard::Same));
        assert!(l.alive(t0 + ms(710)));
    }

    #[test]
    fn an_older_process_beating_again_does_not_take_over_from_its_successor() {
        // A stalled, a supervisor started B, A woke: each beat switched between them (a
        // resume and a replan every tick).
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let hb = |seq, pid, started| {
            Heartbeat::new(seq, pid, NodeRole::Controller, NodeHealth::Running).started_at(started)
        };
        let mut l = Liveness::new(NodeRole::Controller, ms(500));
        assert_eq!(l.heard(&hb(0, 10, 100), t0), Ok(Heard::New { pid: 10 }));
        assert!(l.just_lost(t0 + ms(501)));
        assert_eq!(
            l.heard(&hb(0, 20, 200), t0 + ms(600)),
            Ok(Heard::New { pid: 20 })
        );
        for k in 1..20 {
            let now = t0 + ms(600 + 10 * k);
            assert_eq!(l.heard(&hb(k + 50, 10, 100), now), Ok(Heard::Same));
            assert_eq!(l.heard(&hb(k, 20, 200), now), Ok(Heard::Same));
        }
        assert_eq!(l.pid(), Some(20));
        // Once the newer one falls silent, the older one is the controller there is.
        assert!(l.just_lost(t0 + ms(1_300)));
        assert_eq!(
            l.heard(&hb(99, 10, 100), t0 + ms(1_310)),
            Ok(Heard::New { pid: 10 })
        );
    }
}
