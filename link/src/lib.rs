//! The closed loop's transport over iceoryx2: what the simulator process and the controller
//! process share (run ids, services and their settings, ports, liveness, latency, the
//! controller's loop over any [`Pilot`]).
//!
//! It is its own crate so that the onboard crate, `vnplv-controller`, holds the step and
//! nothing of the transport: the controller's `ipc` feature only adds its [`Pilot`] impl and
//! its binary, and the simulator's node uses this crate directly.
//!
//! # Wire specification
//!
//! Enough for a peer in another language (iceoryx2's C, C++ or Python bindings) to take
//! either side of the loop.
//!
//! **iceoryx2** [`ICEORYX2_VERSION`] exactly (iceoryx2 refuses a service created by another
//! version), service type `ipc::Service` (shared memory between processes; not `local`), the
//! default configuration (no config file; the root path and prefixes as iceoryx2 ships them).
//!
//! **Services.** One run is a set of services named `vnplv/<run-id>/<suffix>` (a run id is 1
//! to [`MAX_RUN_ID_LEN`](run_id::MAX_RUN_ID_LEN) characters of `[A-Za-z0-9_-]`), so that
//! parallel runs and tests never meet. Payloads are `#[repr(C)]`, little-endian, specified
//! field by field in `vnplv-interfaces`; the type name is what iceoryx2 compares when a
//! service is opened, with size and alignment:
//!
//! | suffix | pattern | payload type name | size, align | user header | from → to |
//! | --- | --- | --- | --- | --- | --- |
//! | `observation` | publish-subscribe | `vnplv.Observation.v2` ([`Observation`](interfaces::Observation)) | 440, 8 | none | simulator → controller |
//! | `mission` | publish-subscribe | `vnplv.MissionMessage.v1` ([`MissionMessage`](interfaces::MissionMessage)) | 32, 8 | none | simulator → controller |
//! | `command` | publish-subscribe | `vnplv.Command.v2` ([`Command`](interfaces::Command)) | 32, 8 | [`COMMAND_HEADER_TYPE_NAME`] ([`CommandStamp`]: one `u64`, the controller's compute in ns), 8, 8 | controller → simulator |
//! | `heartbeat/simulator` | publish-subscribe | `vnplv.Heartbeat.v2` ([`Heartbeat`](interfaces::Heartbeat)) | 24, 8 | none | simulator → controller |
//! | `heartbeat/controller` | publish-subscribe | `vnplv.Heartbeat.v2` | 24, 8 | none | controller → simulator |
//! | `wake/controller` | event | — | — | — | simulator wakes the controller |
//! | `wake/simulator` | event | — | — | — | controller wakes the simulator |
//!
//! A service without a user header has iceoryx2's unit header (`()`).
//!
//! **Settings.** Whichever process comes first creates each service, so both open with
//! `open_or_create` and the same settings, which a peer must use too (iceoryx2 refuses to open
//! a service whose settings are incompatible with its own):
//!
//! | setting | value | constant |
//! | --- | --- | --- |
//! | publish-subscribe: safe overflow | on (a full buffer drops its oldest sample) | — |
//! | publish-subscribe: max publishers, max subscribers | 4 | [`MAX_PORTS`] |
//! | publish-subscribe: subscriber max buffer size; each subscriber's buffer | 4 | [`BUFFER`] |
//! | publish-subscribe: history size | 0 (a late subscriber gets nothing old) | [`HISTORY`] |
//! | event: max notifiers, max listeners | 4 | [`MAX_PORTS`] |
//! | every service: max nodes | 8 | [`MAX_NODES`] |
//!
//! Event notifications carry iceoryx2's default event id; only their arrival matters.
//!
//! **Start-up and hand-over.**
//! 1. Each process sends a [`Heartbeat`](interfaces::Heartbeat) (its role, pid, health, a
//!    sequence number) every 10 ms and watches the other's; a peer silent for 500 ms, or one
//!    whose heartbeat says `Stopping`, is lost.
//! 2. The simulator sends nothing but heartbeats until it hears a controller's heartbeat.
//! 3. Then, for each mission, it publishes the [`MissionMessage`](interfaces::MissionMessage)
//!    and right after it the mission's first observation, notifying `wake/controller` after
//!    each publish; every observation is answered by one command for its tick, after which the
//!    controller notifies `wake/simulator`.
//! 4. A controller that returns after a loss, or a new controller process heard in place of
//!    the one sailing, is sent the mission again (order `Resume`) before the next observation.
//! 5. When its missions are sailed the simulator sends a `Stopping` heartbeat; the controller
//!    then exits.
//!
//! Every message is validated on receipt and never trusted: a bad observation or mission
//! order is answered with a status on the command (`InvalidObservation`, `OrderRefused`), a
//! bad command or heartbeat is counted and dropped. Nobody spins: a process blocks on its
//! wake-up listener with a timeout no longer than its heartbeat interval, then drains its
//! subscribers ([`Waiting::BusyPoll`] exists for latency runs).
//!
//! # Modules
//!
//! | module | what it holds |
//! | --- | --- |
//! | [`run_id`] | the run's name and its service names |
//! | [`ports`] | the ports of one side, opened with the settings above, and dead-node clean-up |
//! | [`liveness`] | a peer's heartbeats, and when it counts as lost |
//! | [`latency`] | round-trip samples and their percentiles |
//! | [`millis`] | the bound on the nodes' millisecond options |
//! | [`pilot`] | what turns observations into commands inside the controller process |
//! | [`controller_node`] | the controller process's loop |
//! | `waiting_args` | feature `cli`: the nodes' `--busy-poll`, declared once for every binary |
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub use vnplv_interfaces as interfaces;

pub mod controller_node;
pub mod latency;
pub mod liveness;
pub mod millis;
pub mod pilot;
pub mod ports;
pub mod run_id;
#[cfg(feature = "cli")]
pub mod waiting_args;

pub use controller_node::{
    ControllerExit, ControllerNodeError, ControllerNodeOptions, ControllerStats, SimLostPolicy,
    run_controller_node,
};
pub use latency::{Latencies, LatencySummary};
pub use liveness::{Heard, Liveness, LivenessError, own_heartbeat};
pub use millis::{MAX_MS, MillisError, parse_millis};
pub use pilot::Pilot;
pub use ports::{
    BUFFER, COMMAND_HEADER_TYPE_NAME, CommandStamp, ControllerLink, HISTORY, ICEORYX2_VERSION,
    LinkError, MAX_NODES, MAX_PORTS, SimLink, Waiting, clean_dead_nodes,
};
pub use run_id::{RunId, RunIdError};
#[cfg(feature = "cli")]
pub use waiting_args::WaitingArgs;
