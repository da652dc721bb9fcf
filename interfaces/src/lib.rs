//! The contracts every vnplv crate shares, written for the vessel's onboard computer.
//!
//! `vnplv-interfaces` is `#![no_std]` and never allocates: the controller core links it on a
//! target without an operating system, and the offline tools, the simulator and the trainer
//! link the very same code, so a coordinate, an action or a map cell means one thing
//! everywhere. Everything here is either plain data or a view over borrowed bytes
//! (`&[u8]` in, typed values out), and every decoder returns a typed error instead of
//! panicking, whatever the input.
//!
//! | module | what it defines |
//! | --- | --- |
//! | [`frame`] | the local tangent frame: WGS84 lon/lat ⇄ metres about a reference point |
//! | [`action`] | the eight compass moves of the paper and their unit vectors |
//! | [`outcome`] | the five outcomes of a step and how an episode ends |
//! | [`checksum`] | the CRC-32 that guards every file read onboard |
//! | [`map_file`] | the `map.bin` format: header layout, encoder, one-page spec |
//! | [`land_grid`] | [`LandGrid`], the zero-copy view of a decoded `map.bin` |
//! | [`grid_walk`] | the exact list of cells a segment crosses, for land-safe lines |
//! | [`waypoint_file`] | the `waypoints.bin` format: the planner's next-hop table, one-page spec |
//! | [`rdp`] | Ramer–Douglas–Peucker that never cuts across land |
//! | [`route`] | the route query shared by the tools and the controller |
//! | [`messages`] | the fixed-size `Observation` and `Command` exchanged with the controller |
//! | [`mission_message`] | the mission order sent to the controller, at start and on resume |
//! | [`heartbeat`] | what each process of the closed loop says about itself at an interval |
//! | [`local_view`] | the network's input: the local view's channels, size and layout |
//! | [`weights_file`] | the weights blob the fixed-size kernel loads on a target without `std` |
//!
//! The `ipc` feature derives iceoryx2's `ZeroCopySend` on those messages (and only there is
//! `unsafe_code` allowed: the derive writes an `unsafe impl`, sound for `#[repr(C)]` plain data
//! of a fixed size without pointers; each type says why).
//!
//! ```
//! use vnplv_interfaces::{Action, LocalFrame, LonLat};
//!
//! let frame = LocalFrame::new(LonLat { lon: -63.59, lat: 44.655 }).unwrap();
//! let p = frame.to_local(LonLat { lon: -63.58, lat: 44.655 });
//! assert!((p.x - 792.9).abs() < 0.5 && p.y.abs() < 1.0); // 0.01° of longitude here ≈ 793 m
//! assert_eq!(Action::NE.unit(), (core::f32::consts::FRAC_1_SQRT_2, core::f32::consts::FRAC_1_SQRT_2));
//! ```
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

pub mod action;
pub mod checksum;
pub mod frame;
pub mod grid_walk;
pub mod heartbeat;
pub mod land_grid;
mod le_bytes;
pub mod local_view;
pub mod map_file;
pub mod messages;
pub mod mission_message;
pub mod outcome;
pub mod rdp;
pub mod route;
pub mod waypoint_file;
pub mod weights_file;

#[cfg(test)]
mod fixtures;

pub use action::{Action, InvalidAction};
pub use frame::{FrameError, Local, LocalFrame, LonLat};
pub use heartbeat::{Heartbeat, HeartbeatError, NodeHealth, NodeRole};
pub use land_grid::{Cell, LandGrid};
pub use map_file::{MapDecodeError, MapEncodeError, MapHeader, MapHeaderError};
pub use messages::{
    ALL_STOP, Command, CommandError, Contact, ControllerStatus, MAX_CONTACTS, MAX_COORD_M,
    MAX_RADIUS_M, MAX_SPEED_MPS, Observation, ObservationError, Order,
};
pub use mission_message::{MissionKind, MissionMessage, MissionMessageError};
pub use outcome::{EpisodeEnd, InvalidOutcome, Outcome};
pub use route::{RouteBuffers, RouteError, RoutePlanner, RouteSetupError, RouteSummary};
pub use waypoint_file::{
    NextHop, Node, NodeIndex, WaypointDecodeError, WaypointHeader, WaypointHeaderError,
    WaypointTable,
};
pub use weights_file::{
    TensorRef, TensorView, WeightsDecodeError, WeightsEncodeError, WeightsFile,
};
