//! The vnplv simulator.
//!
//! This crate will own the environment of the paper, made physical: a rapier2d world in metres
//! and seconds with static land colliders built from a map's buffered `land.geojson`, the vessel
//! as a dynamic body with thrust, drag and an autopilot, moving obstacles (random traffic near
//! the route, the paper's static scenario and AIS replay), missions sampled per distance bin,
//! the paper's five outcomes and reward, and RATD evaluation. It is used in-process by the
//! trainer and `vnplv eval`, and as the `vnplv-sim` process in the closed loop. Today it holds
//! no code of its own yet.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub use vnplv_interfaces as interfaces;
