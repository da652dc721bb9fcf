//! The closed loop over iceoryx2: the transport both processes share, and the controller's
//! side of it (feature `ipc`).
//!
//! One run is a set of services under the prefix `vnplv/<run-id>/`, so that parallel runs and
//! tests never meet:
//!
//! | service | pattern | payload | from → to |
//! | --- | --- | --- | --- |
//! | `observation` | publish-subscribe | [`Observation`](crate::interfaces::Observation) | simulator → controller |
//! | `mission` | publish-subscribe (sent again on resume) | [`MissionMessage`](crate::interfaces::MissionMessage) | simulator → controller |
//! | `command` | publish-subscribe, header [`CommandStamp`] | [`Command`](crate::interfaces::Command) | controller → simulator |
//! | `heartbeat/simulator`, `heartbeat/controller` | publish-subscribe | [`Heartbeat`](crate::interfaces::Heartbeat) | each → the other |
//! | `wake/controller`, `wake/simulator` | event | — | the sender wakes its peer after publishing |
//!
//! Nobody spins: a process blocks on its wake-up listener with a timeout no longer than its
//! heartbeat interval, then drains its subscribers ([`Waiting::BusyPoll`] exists for latency
//! runs). Every message is validated on receipt and never trusted: a bad observation or mission
//! order is answered with a status on the command (`InvalidObservation`, `OrderRefused`), a
//! bad command or heartbeat is counted and dropped.
//!
//! | module | what it holds |
//! | --- | --- |
//! | [`run_id`] | the run's name and its service names |
//! | [`link`] | the ports of one side, opened with the same settings on both |
//! | [`liveness`] | a peer's heartbeats, and when it counts as lost |
//! | [`latency`] | round-trip samples and their percentiles |
//! | [`mod@millis_arg`] | the bound on the nodes' millisecond options |
//! | [`pilot`] | what turns observations into commands inside the node |
//! | [`controller_node`] | the controller process's loop |

pub mod controller_node;
pub mod latency;
pub mod link;
pub mod liveness;
pub mod millis_arg;
pub mod pilot;
pub mod run_id;

pub use controller_node::{
    ControllerExit, ControllerNodeError, ControllerNodeOptions, SimLostPolicy, run_controller_node,
};
pub use latency::{Latencies, LatencySummary};
pub use link::{CommandStamp, ControllerLink, LinkError, SimLink, Waiting, clean_dead_nodes};
pub use liveness::{Liveness, own_heartbeat};
pub use millis_arg::{MAX_MS, millis_arg};
pub use pilot::Pilot;
pub use run_id::{RunId, RunIdError};
