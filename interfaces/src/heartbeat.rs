//! [`Heartbeat`]: what each process of the closed loop says about itself at a fixed interval,
//! so that its peer notices its death or silence within a bounded time even when no tick is
//! due (a controller waiting for a mission, a simulator waiting for a controller).
//!
//! # `Heartbeat` (24 bytes, align 8)
//!
//! | offset | field | type | meaning |
//! | ---: | --- | --- | --- |
//! | 0 | `seq` | `u64` | counts up from 0 in each process's life |
//! | 8 | `started_ns` | `u64` | when the sender started (its first heartbeat), ns since the Unix epoch |
//! | 16 | `pid` | `u32` | the sender's process id |
//! | 20 | `role` | `u8` | [`NodeRole`]: 0 simulator, 1 controller |
//! | 21 | `health` | `u8` | [`NodeHealth`]: 0 running, 1 its peer is lost, 2 stopping (its last) |
//! | 22 | `reserved` | `[u8; 2]` | 0 |
//!
//! A process is `pid` and `started_ns` together: a pid alone repeats when a process restarts
//! in its own pid namespace (a container's pid 1), and the restart then looked like stale
//! heartbeats of the process before it. Of two processes, the later `started_ns` is the newer.
//!
//! With the `ipc` feature it implements iceoryx2's `ZeroCopySend` as `vnplv.Heartbeat.v2`
//! (v1 had no `started_ns`).

#[cfg(feature = "ipc")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "ipc")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// Which process of the loop sent a heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum NodeRole {
    /// The simulator (or the vessel's sensor and actuator side).
    Simulator = 0,
    /// The controller.
    Controller = 1,
}

/// How the sender is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum NodeHealth {
    /// Working with its peer.
    Running = 0,
    /// Running, but its peer is silent: failsafe engaged.
    PeerLost = 1,
    /// Shutting down on request; its silence from now on is not a fault.
    Stopping = 2,
}

/// One heartbeat.
// SAFETY (`ZeroCopySend`, derived with the `ipc` feature): `#[repr(C)]` plain data of a fixed
// size without padding, pointer or handle, valid for every bit pattern (the enum bytes are
// checked by `validate` on receipt), so another process reading it in shared memory sees the
// same value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("vnplv.Heartbeat.v2"))]
#[cfg_attr(feature = "ipc", allow(unsafe_code))]
#[repr(C)]
pub struct Heartbeat {
    /// Counts up from 0 in each process's life.
    pub seq: u64,
    /// When the sender started (the clock at its first heartbeat), nanoseconds since the
    /// Unix epoch.
    pub started_ns: u64,
    /// The sender's process id.
    pub pid: u32,
    /// A [`NodeRole`].
    pub role: u8,
    /// A [`NodeHealth`].
    pub health: u8,
    /// Reserved, 0.
    pub reserved: [u8; 2],
}

/// Why a heartbeat cannot be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeartbeatError {
    /// The role byte names no [`NodeRole`].
    BadRole(u8),
    /// The health byte names no [`NodeHealth`].
    BadHealth(u8),
    /// A reserved byte is set.
    Reserved,
}

impl core::fmt::Display for HeartbeatError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BadRole(v) => write!(f, "heartbeat: {v} is not a node role"),
            Self::BadHealth(v) => write!(f, "heartbeat: {v} is not a node health"),
            Self::Reserved => f.write_str("heartbeat: reserved bytes are set"),
        }
    }
}

impl core::error::Error for HeartbeatError {}

impl Heartbeat {
    /// Heartbeat number `seq` of process `pid`, started at 0 ns (see [`Heartbeat::started_at`]).
    pub fn new(seq: u64, pid: u32, role: NodeRole, health: NodeHealth) -> Self {
        Self {
            seq,
            started_ns: 0,
            pid,
            role: role as u8,
            health: health as u8,
            reserved: [0; 2],
        }
    }

    /// The same heartbeat from a process started at `ns` since the Unix epoch.
    ///
    /// ```
    /// use vnplv_interfaces::heartbeat::{Heartbeat, NodeHealth, NodeRole};
    /// let h = Heartbeat::new(0, 1, NodeRole::Controller, NodeHealth::Running).started_at(5);
    /// assert_eq!((h.pid, h.started_ns), (1, 5));
    /// ```
    pub fn started_at(self, ns: u64) -> Self {
        Self {
            started_ns: ns,
            ..self
        }
    }

    /// Role and health, after checking every byte a sender could have got wrong.
    ///
    /// ```
    /// use vnplv_interfaces::heartbeat::{Heartbeat, NodeHealth, NodeRole};
    /// let h = Heartbeat::new(4, 1234, NodeRole::Controller, NodeHealth::Running);
    /// assert_eq!(h.validate(), Ok((NodeRole::Controller, NodeHealth::Running)));
    /// assert!(Heartbeat { health: 9, ..h }.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(NodeRole, NodeHealth), HeartbeatError> {
        if self.reserved != [0; 2] {
            return Err(HeartbeatError::Reserved);
        }
        let role = match self.role {
            0 => NodeRole::Simulator,
            1 => NodeRole::Controller,
            v => return Err(HeartbeatError::BadRole(v)),
        };
        let health = match self.health {
            0 => NodeHealth::Running,
            1 => NodeHealth::PeerLost,
            2 => NodeHealth::Stopping,
            v => return Err(HeartbeatError::BadHealth(v)),
        };
        Ok((role, health))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layout_is_the_spec() {
        assert_eq!(size_of::<Heartbeat>(), 24);
        assert_eq!(align_of::<Heartbeat>(), 8);
        assert_eq!(offset_of!(Heartbeat, started_ns), 8);
        assert_eq!(offset_of!(Heartbeat, pid), 16);
        assert_eq!(offset_of!(Heartbeat, role), 20);
        assert_eq!(offset_of!(Heartbeat, health), 21);
        assert_eq!(offset_of!(Heartbeat, reserved), 22);
    }

    #[test]
    fn every_byte_is_checked() {
        let ok = Heartbeat::new(0, 7, NodeRole::Simulator, NodeHealth::PeerLost);
        assert_eq!(
            ok.validate(),
            Ok((NodeRole::Simulator, NodeHealth::PeerLost))
        );
        for v in 2..=255u8 {
            assert_eq!(
                Heartbeat { role: v, ..ok }.validate(),
                Err(HeartbeatError::BadRole(v))
            );
        }
        for v in 3..=255u8 {
            assert_eq!(
                Heartbeat { health: v, ..ok }.validate(),
                Err(HeartbeatError::BadHealth(v))
            );
        }
        assert_eq!(
            Heartbeat {
                reserved: [1, 0],
                ..ok
            }
            .validate(),
            Err(HeartbeatError::Reserved)
        );
    }
}
