//! The onboard controller of vnplv.
//!
//! This crate will own the part that runs on the vessel: `Controller::step(&Observation) ->
//! Command`, a pure function of its inputs and its fixed-capacity state. Each step validates
//! the observation, advances the rolling-wave plan over the waypoint table, places the shadow
//! goal inside the local view, builds the local-view tensor, runs the Q-network with a
//! fixed-size kernel, and picks the best action that does not enter land, falling back to an
//! explicit all-stop when anything is wrong. The core is `#![no_std]` without `alloc`; a `std`
//! feature will add the tract reference engine and the iceoryx2 node. Today it re-exports the
//! shared contracts it is built on.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub use vnplv_interfaces as interfaces;
