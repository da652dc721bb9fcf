//! [`Liveness`]: a peer's heartbeats, and when its silence counts as loss.

// The crate is `no_std`; this module is `std` (feature `ipc`).
use std::prelude::rust_2024::*;

use std::time::{Duration, Instant};

use crate::interfaces::{Heartbeat, HeartbeatError, NodeHealth, NodeRole};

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
    pid: Option<u32>,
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
            pid: None,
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
        let same_process = self.pid == Some(h.pid);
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
        let new = self.lost || !same_process || self.last.is_none();
        self.last = Some(now);
        self.pid = Some(h.pid);
        self.seq = h.seq;
        self.lost = false;
        self.stopping = false;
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
        self.pid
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
        let hb = |seq, pid| Heartbeat::new(seq, pid, NodeRole::Simulator, NodeHealth::Running);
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
        let old = Heartbeat::new(3, 7, NodeRole::Simulator, NodeHealth::Stopping);
        assert_eq!(l.heard(&old, t0 + ms(72)), Ok(Heard::Same));
        assert!(l.alive(t0 + ms(72)));
        let stop = Heartbeat::new(1, 8, NodeRole::Simulator, NodeHealth::Stopping);
        assert_eq!(l.heard(&stop, t0 + ms(72)), Ok(Heard::Stopping));
        // Saying so is a loss at once, told once.
        assert!(l.just_lost(t0 + ms(73)) && !l.just_lost(t0 + ms(74)));
        assert_eq!(l.heard(&hb(2, 8), t0 + ms(75)), Ok(Heard::New { pid: 8 }));
    }
}
