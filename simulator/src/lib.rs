//! The vnplv simulator: the paper's environment, made physical and fast.
//!
//! A rapier2d world in metres and seconds: the map's buffered land as a fixed polyline (the
//! same polygons the land raster was made from, so "hit land" in physics and "land" in the
//! controller's view agree), the vessel as a dynamic body driven by an autopilot toward the
//! ordered compass direction, and other vessels as kinematic bodies — random traffic near the
//! route ahead, or recorded traffic (the paper's scenario, AIS replay). Missions are sampled
//! per distance bin by water-path length; each step returns the paper's outcome and reward.
//!
//! | module | what it holds |
//! | --- | --- |
//! | [`config`] | every parameter, with its reason |
//! | [`scene`] | a map folder loaded once and shared by all environments |
//! | [`env`](mod@env) | one environment: `reset(mission, seed)`, `step(order)` |
//! | [`autopilot`] | compass order → thrust and yaw torque |
//! | [`traffic`] | other vessels: random, replayed, none |
//! | [`ais`] | AIS and static-vessel CSV files |
//! | [`sensor`] | contacts in range, nearest first |
//! | [`mission`] | missions per distance bin |
//! | [`reward`] | the paper's reward |
//! | [`policy`] | the policy trait, greedy and random |
//! | [`eval`] | RATD evaluation over many missions in parallel |
//! | [`bench`](mod@bench) | decisions per second, for `vnplv bench sim` |
//! | `ipc` | feature `ipc`: the simulator as an iceoryx2 process, the closed loop's other half |
//!
//! Everything is deterministic for a seed: each mission's environment is seeded from the
//! evaluation seed and the mission's number, so results do not depend on the thread count.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod ais;
pub mod autopilot;
pub mod bench;
pub mod config;
pub mod env;
pub mod eval;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod mission;
pub mod policy;
pub mod reward;
pub mod scene;
pub mod sensor;
pub mod traffic;

pub use vnplv_interfaces as interfaces;
