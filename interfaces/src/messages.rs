//! The fixed-size messages between the simulator (or the vessel's sensors) and the controller.
//!
//! Both are `#[repr(C)]` plain data with no implicit padding, so the same bytes mean the same
//! thing in every process that shares them (over iceoryx2 shared memory, zero-copy). A
//! receiver never trusts a message: [`Observation::validate`] and [`Command::validate`] check
//! every field a peer could have got wrong, and the controller turns a failed check into an
//! all-stop with a status code (a refused mission order, into [`ControllerStatus::OrderRefused`]
//! on that mission's commands).
//!
//! # `Observation` (440 bytes, align 8)
//!
//! | offset | field | type | meaning |
//! | ---: | --- | --- | --- |
//! | 0 | `tick` | `u64` | decision number; strictly increasing within a run |
//! | 8 | `mission` | `u32` | mission number, 0 for none |
//! | 12 | `contact_count` | `u32` | valid entries of `contacts`, ≤ [`MAX_CONTACTS`] |
//! | 16 | `position` | `[f32; 2]` | vessel, metres in the map's local frame (x east, y north) |
//! | 24 | `velocity` | `[f32; 2]` | vessel, m/s |
//! | 32 | `heading` | `f32` | radians, counter-clockwise from east |
//! | 36 | `flags` | `u32` | bit 0 [`Observation::NEW_ORDER`]: a [`crate::MissionMessage`] for this tick was sent just before it; other bits 0 |
//! | 40 | `origin` | `[f32; 2]` | the mission's origin, metres |
//! | 48 | `destination` | `[f32; 2]` | the mission's destination, metres |
//! | 56 | `contacts` | `[Contact; 16]` | other vessels in sensor range, nearest first |
//!
//! A [`Contact`] is 24 bytes: `position: [f32; 2]`, `velocity: [f32; 2]`, `radius: f32`,
//! `id: u32`.
//!
//! Every float is finite and within what a vessel can be: positions (own, origin,
//! destination, contacts') within [`MAX_COORD_M`] of the map's reference on each axis, each
//! velocity component within [`MAX_SPEED_MPS`], a hull radius in `0 ..=` [`MAX_RADIUS_M`].
//! Past those, f32 arithmetic in the step overflows (a head-on contact at 1e20 m/s read as
//! clear) instead of meaning anything.
//!
//! # `Command` (32 bytes, align 8)
//!
//! | offset | field | type | meaning |
//! | ---: | --- | --- | --- |
//! | 0 | `tick` | `u64` | the tick of the observation it answers |
//! | 8 | `mission` | `u32` | that observation's mission |
//! | 12 | `action` | `u8` | [`crate::Action`] index 0..=7 (N, S, E, W, NE, NW, SE, SW), or [`ALL_STOP`] (0xFF) |
//! | 13 | `status` | `u8` | [`ControllerStatus`] 0..=9: Ok, NoMission, InvalidObservation, StaleObservation, OffMap, NoRoute, NoSafeAction, Arrived, PeerLost, OrderRefused |
//! | 14 | `flags` | `u8` | bit 0 [`Command::SHIELD_OVERRODE`]: the traffic shield replaced the network's first choice (the best land-safe move) with this action (diagnostic); other bits 0 |
//! | 15 | `reserved` | `u8` | 0 |
//! | 16 | `goal` | `[f32; 2]` | the intermediary goal steered for, metres (diagnostic) |
//! | 24 | `q` | `f32` | the chosen action's Q-value, NaN for none (diagnostic) |
//! | 28 | `reserved2` | `u32` | 0 |
//!
//! A move's status is `Ok` or `OrderRefused`, the two that steer; every other status is a stop
//! and comes with [`ALL_STOP`]. A move told `OffMap`, say, is refused as contradicting itself.
//!
//! # Sharing across processes
//!
//! With the `ipc` feature both messages (and [`Contact`]) implement iceoryx2's `ZeroCopySend`,
//! under a versioned type name (`vnplv.Observation.v2`, `vnplv.Command.v2`) that iceoryx2
//! compares when a process opens a service: a peer built with another layout is refused at
//! connection, not misread.

#[cfg(feature = "ipc")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "ipc")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::{Action, InvalidAction};

/// Most contacts an observation carries.
pub const MAX_CONTACTS: usize = 16;
/// Farthest a position may lie from the map's reference on either axis, metres (10,000 km).
pub const MAX_COORD_M: f32 = 1.0e7;
/// Fastest a velocity component may be, m/s (about 200 knots).
pub const MAX_SPEED_MPS: f32 = 100.0;
/// Largest hull radius of a contact, metres.
pub const MAX_RADIUS_M: f32 = 10_000.0;
/// The `action` byte of an all-stop command.
pub const ALL_STOP: u8 = 0xFF;

// SAFETY (`ZeroCopySend`, derived with the `ipc` feature): `#[repr(C)]` plain data of a fixed
// size, with no pointer, reference or handle, and valid for every bit pattern a peer can write
// (floats and integers; enum-like bytes are checked by `validate` on receipt), so another
// process reading it in shared memory sees the same value.
/// Another vessel seen by the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("vnplv.Contact.v1"))]
#[cfg_attr(feature = "ipc", allow(unsafe_code))]
#[repr(C)]
pub struct Contact {
    /// Metres in the local frame.
    pub position: [f32; 2],
    /// Metres per second.
    pub velocity: [f32; 2],
    /// Hull radius, metres.
    pub radius: f32,
    /// Track identifier, stable while the contact is tracked.
    pub id: u32,
}

/// What the controller is told each tick.
// SAFETY: as for `Contact`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("vnplv.Observation.v2")
)]
#[cfg_attr(feature = "ipc", allow(unsafe_code))]
#[repr(C)]
pub struct Observation {
    /// Decision number, strictly increasing within a run.
    pub tick: u64,
    /// Mission number; 0 means no mission.
    pub mission: u32,
    /// Valid entries of `contacts`.
    pub contact_count: u32,
    /// Vessel position, metres.
    pub position: [f32; 2],
    /// Vessel velocity, metres per second.
    pub velocity: [f32; 2],
    /// Vessel heading, radians counter-clockwise from east.
    pub heading: f32,
    /// [`Observation::NEW_ORDER`] or 0.
    pub flags: u32,
    /// The mission's origin, metres.
    pub origin: [f32; 2],
    /// The mission's destination, metres.
    pub destination: [f32; 2],
    /// Other vessels in range, nearest first; entries past `contact_count` are ignored.
    pub contacts: [Contact; MAX_CONTACTS],
}

/// Why an observation cannot be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationError {
    /// A vessel field is NaN or infinite.
    NotFinite,
    /// A vessel field is finite but beyond what a vessel can be (see the module's bounds).
    OutOfRange,
    /// `contact_count` exceeds [`MAX_CONTACTS`].
    TooManyContacts(u32),
    /// A contact within `contact_count` has a field that is not finite or out of range.
    BadContact(u8),
    /// Flags other than [`Observation::NEW_ORDER`] are set.
    ReservedFlags(u32),
}

impl core::fmt::Display for ObservationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotFinite => f.write_str("observation has a NaN or infinite field"),
            Self::OutOfRange => f.write_str(
                "observation has a position or speed beyond any vessel's (see MAX_COORD_M, MAX_SPEED_MPS)",
            ),
            Self::TooManyContacts(n) => {
                write!(f, "{n} contacts exceed the maximum of {MAX_CONTACTS}")
            }
            Self::BadContact(i) => write!(
                f,
                "contact {i} has a field that is not finite or beyond any vessel's"
            ),
            Self::ReservedFlags(v) => write!(f, "reserved observation flags {v:#x} are set"),
        }
    }
}

impl core::error::Error for ObservationError {}

impl Observation {
    /// `flags` bit: a mission order ([`crate::MissionMessage`]) for this tick was published
    /// just before this observation, so the receiver takes it in before answering.
    ///
    /// A `Resume` of the mission under way, or a restarted simulator's first mission with the
    /// old one's number and destination, cannot be told from the observations alone; an order
    /// landing between the receiver's look for orders and the observation would leave that
    /// tick on the plan it replaces. The bit names the tick, so the receiver looks only then,
    /// not once every round trip.
    pub const NEW_ORDER: u32 = 1;

    /// Checks every field a sender could have got wrong.
    pub fn validate(&self) -> Result<(), ObservationError> {
        let finite = [
            self.position[0],
            self.position[1],
            self.velocity[0],
            self.velocity[1],
            self.heading,
            self.origin[0],
            self.origin[1],
            self.destination[0],
            self.destination[1],
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Err(ObservationError::NotFinite);
        }
        let coord = |p: [f32; 2]| p.iter().all(|v| v.abs() <= MAX_COORD_M);
        let speed = |v: [f32; 2]| v.iter().all(|v| v.abs() <= MAX_SPEED_MPS);
        if !(coord(self.position)
            && coord(self.origin)
            && coord(self.destination)
            && speed(self.velocity))
        {
            return Err(ObservationError::OutOfRange);
        }
        if self.flags & !Self::NEW_ORDER != 0 {
            return Err(ObservationError::ReservedFlags(self.flags));
        }
        if self.contact_count as usize > MAX_CONTACTS {
            return Err(ObservationError::TooManyContacts(self.contact_count));
        }
        for (i, c) in self.contacts().iter().enumerate() {
            let ok = [
                c.position[0],
                c.position[1],
                c.velocity[0],
                c.velocity[1],
                c.radius,
            ]
            .iter()
            .all(|v| v.is_finite())
                && (0.0..=MAX_RADIUS_M).contains(&c.radius)
                && coord(c.position)
                && speed(c.velocity);
            if !ok {
                return Err(ObservationError::BadContact(i as u8));
            }
        }
        Ok(())
    }

    /// The valid contacts (at most [`MAX_CONTACTS`], even if `contact_count` says more).
    pub fn contacts(&self) -> &[Contact] {
        let n = (self.contact_count as usize).min(MAX_CONTACTS);
        &self.contacts[..n]
    }
}

/// What the controller says about its own state, sent with every command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ControllerStatus {
    /// Steering toward the goal.
    Ok = 0,
    /// No mission: holding still.
    NoMission = 1,
    /// The observation failed validation.
    InvalidObservation = 2,
    /// The tick did not increase, or the observation is older than allowed.
    StaleObservation = 3,
    /// The vessel is off the map, or aground: in a land cell with land all around.
    OffMap = 4,
    /// No route joins the vessel to its destination.
    NoRoute = 5,
    /// Every action would enter land.
    NoSafeAction = 6,
    /// The destination is reached.
    Arrived = 7,
    /// The peer (simulator or sensors) has gone silent. Reserved: this controller sends
    /// nothing while its peer is silent (there is no observation to answer).
    PeerLost = 8,
    /// Steering toward the goal, planned from the observation alone: this mission's order was
    /// refused as malformed (see [`crate::MissionMessage::validate`]). A move, not a stop, as
    /// for a mission whose order never came; the status tells the sender what it got wrong.
    OrderRefused = 9,
}

/// A byte that names no status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InvalidStatus(pub u8);

impl core::fmt::Display for InvalidStatus {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} is not a controller status", self.0)
    }
}

impl core::error::Error for InvalidStatus {}

impl TryFrom<u8> for ControllerStatus {
    type Error = InvalidStatus;

    fn try_from(v: u8) -> Result<Self, Self::Error> {
        const ALL: [ControllerStatus; 10] = [
            ControllerStatus::Ok,
            ControllerStatus::NoMission,
            ControllerStatus::InvalidObservation,
            ControllerStatus::StaleObservation,
            ControllerStatus::OffMap,
            ControllerStatus::NoRoute,
            ControllerStatus::NoSafeAction,
            ControllerStatus::Arrived,
            ControllerStatus::PeerLost,
            ControllerStatus::OrderRefused,
        ];
        ALL.get(usize::from(v)).copied().ok_or(InvalidStatus(v))
    }
}

/// The controller's answer to one observation.
// SAFETY: as for `Contact`; `action` and `status` are raw bytes, checked by `validate`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("vnplv.Command.v2"))]
#[cfg_attr(feature = "ipc", allow(unsafe_code))]
#[repr(C)]
pub struct Command {
    /// The tick of the observation answered.
    pub tick: u64,
    /// That observation's mission.
    pub mission: u32,
    /// An [`Action`] index, or [`ALL_STOP`].
    pub action: u8,
    /// A [`ControllerStatus`].
    pub status: u8,
    /// Bit 0 [`Command::SHIELD_OVERRODE`]; other bits 0.
    pub flags: u8,
    /// Reserved, 0.
    pub reserved: u8,
    /// The intermediary goal steered for, metres (diagnostic).
    pub goal: [f32; 2],
    /// The chosen action's Q-value, NaN for none (diagnostic).
    pub q: f32,
    /// Reserved, 0.
    pub reserved2: u32,
}

/// Why a command cannot be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandError {
    /// The action byte is neither an action nor [`ALL_STOP`].
    BadAction(InvalidAction),
    /// The status byte names no status.
    BadStatus(InvalidStatus),
    /// A reserved byte, or a flag bit without a meaning, is set.
    Reserved,
    /// A move whose status is a stop (anything but `Ok` and `OrderRefused`).
    MoveWithStopStatus(ControllerStatus),
}

impl core::fmt::Display for CommandError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BadAction(e) => write!(f, "command: {e}"),
            Self::BadStatus(e) => write!(f, "command: {e}"),
            Self::Reserved => f.write_str("command: reserved bytes are set"),
            Self::MoveWithStopStatus(s) => {
                write!(f, "command: a move told {s:?}, which is a stop")
            }
        }
    }
}

impl core::error::Error for CommandError {}

/// A command's meaning once checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// Sail this compass move.
    Move(Action),
    /// Stop the vessel.
    AllStop,
}

impl Command {
    /// [`Command::flags`] bit: the traffic shield replaced the network's first choice.
    pub const SHIELD_OVERRODE: u8 = 1;

    /// Whether the traffic shield replaced the network's first choice.
    pub fn shield_overrode(&self) -> bool {
        self.flags & Self::SHIELD_OVERRODE != 0
    }

    /// An all-stop for the observation of `tick` and `mission`, with a reason.
    pub fn all_stop(tick: u64, mission: u32, status: ControllerStatus) -> Command {
        Command {
            tick,
            mission,
            action: ALL_STOP,
            status: status as u8,
            flags: 0,
            reserved: 0,
            goal: [f32::NAN; 2],
            q: f32::NAN,
            reserved2: 0,
        }
    }

    /// The order and status, after checking every byte a sender could have got wrong.
    ///
    /// ```
    /// use vnplv_interfaces::messages::{Command, ControllerStatus, Order};
    /// let c = Command::all_stop(7, 1, ControllerStatus::NoRoute);
    /// assert_eq!(c.validate(), Ok((Order::AllStop, ControllerStatus::NoRoute)));
    /// let bad = Command { action: 9, ..c };
    /// assert!(bad.validate().is_err());
    /// let moving_yet_off_map = Command { action: 0, ..Command::all_stop(7, 1, ControllerStatus::OffMap) };
    /// assert!(moving_yet_off_map.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(Order, ControllerStatus), CommandError> {
        if self.reserved != 0 || self.reserved2 != 0 || self.flags & !Self::SHIELD_OVERRODE != 0 {
            return Err(CommandError::Reserved);
        }
        let status = ControllerStatus::try_from(self.status).map_err(CommandError::BadStatus)?;
        let order = if self.action == ALL_STOP {
            Order::AllStop
        } else {
            Order::Move(Action::try_from(self.action).map_err(CommandError::BadAction)?)
        };
        let steers = matches!(
            status,
            ControllerStatus::Ok | ControllerStatus::OrderRefused
        );
        if matches!(order, Order::Move(_)) && !steers {
            return Err(CommandError::MoveWithStopStatus(status));
        }
        Ok((order, status))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layouts_are_the_spec() {
        assert_eq!(size_of::<Contact>(), 24);
        assert_eq!(size_of::<Observation>(), 440);
        assert_eq!(align_of::<Observation>(), 8);
        assert_eq!(offset_of!(Observation, mission), 8);
        assert_eq!(offset_of!(Observation, contact_count), 12);
        assert_eq!(offset_of!(Observation, position), 16);
        assert_eq!(offset_of!(Observation, velocity), 24);
        assert_eq!(offset_of!(Observation, heading), 32);
        assert_eq!(offset_of!(Observation, flags), 36);
        assert_eq!(offset_of!(Observation, origin), 40);
        assert_eq!(offset_of!(Observation, destination), 48);
        assert_eq!(offset_of!(Observation, contacts), 56);
        assert_eq!(size_of::<Command>(), 32);
        assert_eq!(offset_of!(Command, action), 12);
        assert_eq!(offset_of!(Command, status), 13);
        assert_eq!(offset_of!(Command, flags), 14);
        assert_eq!(offset_of!(Command, goal), 16);
        assert_eq!(offset_of!(Command, q), 24);
    }

    #[test]
    fn observations_are_checked() {
        let ok = Observation {
            contact_count: 1,
            ..Default::default()
        };
        assert_eq!(ok.validate(), Ok(()));
        assert_eq!(ok.contacts().len(), 1);
        let nan = Observation {
            heading: f32::NAN,
            ..ok
        };
        assert_eq!(nan.validate(), Err(ObservationError::NotFinite));
        let many = Observation {
            contact_count: 17,
            ..ok
        };
        assert_eq!(many.validate(), Err(ObservationError::TooManyContacts(17)));
        assert_eq!(many.contacts().len(), 16);
        let mut bad = ok;
        bad.contacts[0].radius = -1.0;
        assert_eq!(bad.validate(), Err(ObservationError::BadContact(0)));
        // Garbage past contact_count is ignored.
        let mut tail = ok;
        tail.contacts[5].position = [f32::NAN; 2];
        assert_eq!(tail.validate(), Ok(()));
        let fast = Observation {
            velocity: [0.0, -1.0e20],
            ..ok
        };
        assert_eq!(fast.validate(), Err(ObservationError::OutOfRange));
        let far = Observation {
            destination: [1.0e20, -1.0e20],
            ..ok
        };
        assert_eq!(far.validate(), Err(ObservationError::OutOfRange));
        for (i, c) in [
            Contact {
                velocity: [0.0, -1.0e20],
                ..ok.contacts[0]
            },
            Contact {
                radius: 1.0e6,
                ..ok.contacts[0]
            },
            Contact {
                position: [2.0e7, 0.0],
                ..ok.contacts[0]
            },
        ]
        .into_iter()
        .enumerate()
        {
            let mut o = ok;
            o.contacts[0] = c;
            assert_eq!(o.validate(), Err(ObservationError::BadContact(0)), "{i}");
        }
        let limits = Observation {
            position: [MAX_COORD_M, -MAX_COORD_M],
            velocity: [MAX_SPEED_MPS, -MAX_SPEED_MPS],
            ..ok
        };
        assert_eq!(limits.validate(), Ok(()));
        let flagged = Observation { flags: 4, ..ok };
        assert_eq!(flagged.validate(), Err(ObservationError::ReservedFlags(4)));
        let ordered = Observation {
            flags: Observation::NEW_ORDER,
            ..ok
        };
        assert_eq!(ordered.validate(), Ok(()));
    }

    #[test]
    fn commands_are_checked() {
        let mv = Command {
            action: Action::SE as u8,
            ..Command::all_stop(3, 2, ControllerStatus::Ok)
        };
        assert_eq!(
            mv.validate(),
            Ok((Order::Move(Action::SE), ControllerStatus::Ok))
        );
        for a in 8..=254u8 {
            assert!(Command { action: a, ..mv }.validate().is_err());
        }
        let stop = Command::all_stop(3, 2, ControllerStatus::Ok);
        for s in 0..=9u8 {
            let (_, status) = Command { status: s, ..stop }.validate().unwrap();
            assert_eq!(status as u8, s);
        }
        for s in 10..=255u8 {
            assert!(Command { status: s, ..mv }.validate().is_err());
            assert!(Command { status: s, ..stop }.validate().is_err());
        }
        let overrode = Command {
            flags: Command::SHIELD_OVERRODE,
            ..mv
        };
        assert!(overrode.validate().is_ok() && overrode.shield_overrode() && !mv.shield_overrode());
        for f in 2..=255u8 {
            assert_eq!(
                Command { flags: f, ..mv }.validate(),
                Err(CommandError::Reserved)
            );
        }
        assert_eq!(
            Command { reserved: 1, ..mv }.validate(),
            Err(CommandError::Reserved)
        );
    }

    #[test]
    fn a_move_told_a_stop_status_is_refused() {
        let mv = Command {
            action: Action::N as u8,
            ..Command::all_stop(3, 2, ControllerStatus::Ok)
        };
        for s in 0..=9u8 {
            let status = ControllerStatus::try_from(s).unwrap();
            let steers = matches!(
                status,
                ControllerStatus::Ok | ControllerStatus::OrderRefused
            );
            let got = Command { status: s, ..mv }.validate();
            if steers {
                assert_eq!(got, Ok((Order::Move(Action::N), status)));
            } else {
                assert_eq!(got, Err(CommandError::MoveWithStopStatus(status)));
            }
        }
        assert_eq!(
            Command { reserved: 1, ..mv }.validate(),
            Err(CommandError::Reserved)
        );
    }
}
