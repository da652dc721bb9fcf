//! [`MissionMessage`]: the mission the simulator (or a ground station) gives the controller.
//!
//! It is sent when a mission starts and again whenever a controller (re)appears mid-mission, so
//! that a restarted controller plans from where the vessel is rather than from where it set out.
//!
//! # `MissionMessage` (32 bytes, align 8)
//!
//! | offset | field | type | meaning |
//! | ---: | --- | --- | --- |
//! | 0 | `mission` | `u32` | mission number, never 0 |
//! | 4 | `kind` | `u8` | [`MissionKind`]: 0 start, 1 resume |
//! | 5 | `reserved` | `[u8; 3]` | 0 |
//! | 8 | `tick` | `u64` | the first observation tick it applies to |
//! | 16 | `origin` | `[f32; 2]` | where to plan from, metres: the mission's origin on a start, the vessel on a resume |
//! | 24 | `destination` | `[f32; 2]` | the mission's destination, metres |
//!
//! The coordinates are finite and within [`crate::MAX_COORD_M`], as an observation's.
//!
//! With the `ipc` feature it implements iceoryx2's `ZeroCopySend` as `vnplv.MissionMessage.v1`.

#[cfg(feature = "ipc")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "ipc")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// Why a mission is sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum MissionKind {
    /// A new mission: plan from its origin.
    Start = 0,
    /// The same mission again, for a controller that joined late: plan from the vessel.
    Resume = 1,
}

/// A mission order.
// SAFETY (`ZeroCopySend`, derived with the `ipc` feature): `#[repr(C)]` plain data of a fixed
// size without padding, pointer or handle, valid for every bit pattern (the `kind` byte is
// checked by `validate` on receipt), so another process reading it in shared memory sees the
// same value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("vnplv.MissionMessage.v1")
)]
#[cfg_attr(feature = "ipc", allow(unsafe_code))]
#[repr(C)]
pub struct MissionMessage {
    /// Mission number, never 0.
    pub mission: u32,
    /// A [`MissionKind`].
    pub kind: u8,
    /// Reserved, 0.
    pub reserved: [u8; 3],
    /// The first observation tick it applies to.
    pub tick: u64,
    /// Where to plan from, metres.
    pub origin: [f32; 2],
    /// The destination, metres.
    pub destination: [f32; 2],
}

/// Why a mission message cannot be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionMessageError {
    /// Mission number 0.
    NoMission,
    /// The kind byte names no [`MissionKind`].
    BadKind(u8),
    /// A reserved byte is set.
    Reserved,
    /// A coordinate is NaN or infinite.
    NotFinite,
    /// A coordinate is farther than [`crate::MAX_COORD_M`] from the map's reference, as an
    /// observation's may not be.
    OutOfRange,
}

impl core::fmt::Display for MissionMessageError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NoMission => f.write_str("mission message: mission number 0"),
            Self::BadKind(k) => write!(f, "mission message: {k} is not a mission kind"),
            Self::Reserved => f.write_str("mission message: reserved bytes are set"),
            Self::NotFinite => f.write_str("mission message: a coordinate is not finite"),
            Self::OutOfRange => {
                f.write_str("mission message: a coordinate lies beyond any map (MAX_COORD_M)")
            }
        }
    }
}

impl core::error::Error for MissionMessageError {}

impl MissionMessage {
    /// A message of `kind` for `mission`, applying from `tick`.
    pub fn new(
        mission: u32,
        kind: MissionKind,
        tick: u64,
        origin: [f32; 2],
        destination: [f32; 2],
    ) -> Self {
        Self {
            mission,
            kind: kind as u8,
            reserved: [0; 3],
            tick,
            origin,
            destination,
        }
    }

    /// The kind, after checking every field a sender could have got wrong.
    ///
    /// ```
    /// use vnplv_interfaces::mission_message::{MissionKind, MissionMessage};
    /// let m = MissionMessage::new(3, MissionKind::Start, 0, [0.0, 0.0], [900.0, 10.0]);
    /// assert_eq!(m.validate(), Ok(MissionKind::Start));
    /// assert!(MissionMessage { kind: 7, ..m }.validate().is_err());
    /// assert!(MissionMessage { origin: [f32::NAN, 0.0], ..m }.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<MissionKind, MissionMessageError> {
        if self.reserved != [0; 3] {
            return Err(MissionMessageError::Reserved);
        }
        let kind = match self.kind {
            0 => MissionKind::Start,
            1 => MissionKind::Resume,
            k => return Err(MissionMessageError::BadKind(k)),
        };
        if self.mission == 0 {
            return Err(MissionMessageError::NoMission);
        }
        let finite = self
            .origin
            .iter()
            .chain(&self.destination)
            .all(|v| v.is_finite());
        if !finite {
            return Err(MissionMessageError::NotFinite);
        }
        let in_range = self
            .origin
            .iter()
            .chain(&self.destination)
            .all(|v| v.abs() <= crate::MAX_COORD_M);
        if !in_range {
            return Err(MissionMessageError::OutOfRange);
        }
        Ok(kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layout_is_the_spec() {
        assert_eq!(size_of::<MissionMessage>(), 32);
        assert_eq!(align_of::<MissionMessage>(), 8);
        assert_eq!(offset_of!(MissionMessage, kind), 4);
        assert_eq!(offset_of!(MissionMessage, tick), 8);
        assert_eq!(offset_of!(MissionMessage, origin), 16);
        assert_eq!(offset_of!(MissionMessage, destination), 24);
    }

    #[test]
    fn every_field_is_checked() {
        let ok = MissionMessage::new(1, MissionKind::Resume, 9, [1.0, 2.0], [3.0, 4.0]);
        assert_eq!(ok.validate(), Ok(MissionKind::Resume));
        assert_eq!(
            MissionMessage { mission: 0, ..ok }.validate(),
            Err(MissionMessageError::NoMission)
        );
        for k in 2..=255u8 {
            assert_eq!(
                MissionMessage { kind: k, ..ok }.validate(),
                Err(MissionMessageError::BadKind(k))
            );
        }
        assert_eq!(
            MissionMessage {
                reserved: [0, 0, 1],
                ..ok
            }
            .validate(),
            Err(MissionMessageError::Reserved)
        );
        assert_eq!(
            MissionMessage {
                destination: [0.0, f32::INFINITY],
                ..ok
            }
            .validate(),
            Err(MissionMessageError::NotFinite)
        );
        assert_eq!(
            MissionMessage {
                origin: [1.0e20, 0.0],
                ..ok
            }
            .validate(),
            Err(MissionMessageError::OutOfRange)
        );
    }
}
