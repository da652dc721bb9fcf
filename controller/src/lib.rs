//! The onboard controller of vnplv.
//!
//! [`Controller::step`] turns an [`Observation`](interfaces::Observation) into a
//! [`Command`](interfaces::Command): validate → advance the rolling-wave plan over the waypoint
//! table → shadow goal → local view → Q-values → masked argmax, falling back to an explicit
//! all-stop with a status code whenever anything is wrong.
//!
//! The design follows from where it runs. The core is `#![no_std]` without `alloc`: every
//! buffer (route, view, activations, weights) is a fixed-size array sized at compile time, so
//! the step's memory is known before the vessel sails and it cannot fail to allocate; it reads
//! no clock and draws no random number, so a recorded run replays bit for bit. The network runs
//! in a fixed-size kernel ([`ConvQNet`], [`MlpQNet`]) written for this one network family,
//! several times faster than a general engine, and checked against the general engine, tract,
//! which the `std` feature adds together with the ONNX reader and writer, policy loading and
//! the benchmark.
//!
//! | module | what it does |
//! | --- | --- |
//! | [`controller`] | [`Controller`]: the step and its failsafes |
//! | [`config`] | [`ControllerConfig`]: target radius, replanning distance, decision length, safety mask, traffic shield |
//! | [`rolling_plan`] | intermediary goals from the route query; advance and replan |
//! | [`mod@shadow_goal`] | the goal, or its shadow 3 cells inside the view |
//! | [`mod@local_view`] | the view builder the trainer and the evaluation reuse |
//! | [`vvn_input`] | the VVN baseline's four inputs |
//! | [`network`] | the two network families and their ONNX contract |
//! | [`q_engine`] | [`QEngine`], the trait every engine implements |
//! | [`conv_net`], [`mlp_net`], [`static_net`] | the fixed-size kernels, loaded from a weights blob |
//! | [`isa`] | which vector instructions the kernel uses |
//! | [`action_choice`] | safety mask and argmax |
//! | [`traffic_shield`] | which moves keep clear of other vessels |
//! | `onnx_writer`, `onnx_reader`, `tract_engine`, `policy`, `bench`, `alloc_count`, `synthetic_walk` | `std` only |
//! | `link_pilot` | feature `ipc`: the controller as the `vnplv-link` loop's pilot (the transport is the `vnplv-link` crate) |
//!
//! ```
//! use vnplv_controller::action_choice::choose;
//! use vnplv_controller::interfaces::Action;
//! let q = [0.1, 0.5, 0.2, 0.9, 0.0, 0.0, 0.0, 0.0];
//! let mut allowed = [true; 8];
//! assert_eq!(choose(&q, &allowed).unwrap().action, Action::W);
//! allowed[Action::W.index()] = false; // W would enter land
//! assert_eq!(choose(&q, &allowed).unwrap().action, Action::S);
//! ```
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[cfg(any(test, feature = "std"))]
extern crate std;

pub use vnplv_interfaces as interfaces;

pub mod action_choice;
pub mod config;
mod contact_marks;
pub mod controller;
pub mod conv_net;
pub mod isa;
pub mod local_view;
mod mac;
pub mod mlp_net;
pub mod network;
pub mod q_engine;
pub mod rolling_plan;
mod row_bits;
pub mod shadow_goal;
pub mod static_net;
pub mod traffic_shield;
pub mod vvn_input;
pub mod way_out;

#[cfg(feature = "std")]
pub mod alloc_count;
#[cfg(feature = "std")]
pub mod bench;
#[cfg(feature = "ipc")]
mod link_pilot;
#[cfg(feature = "std")]
pub mod onnx_reader;
#[cfg(feature = "std")]
pub mod onnx_writer;
#[cfg(feature = "std")]
pub mod policy;
#[cfg(feature = "std")]
pub mod synthetic_walk;
#[cfg(feature = "std")]
pub mod tract_engine;

pub use config::{ConfigError, ControllerConfig};
pub use controller::Controller;
pub use conv_net::ConvQNet;
pub use isa::Isa;
pub use local_view::{ViewBits, ViewError, build_local_view, build_view_bits};
pub use mlp_net::MlpQNet;
pub use network::Family;
pub use q_engine::{EngineError, QEngine};
pub use rolling_plan::{Progress, ROUTE_CAPACITY, RollingPlan};
pub use shadow_goal::{ShadowGoal, shadow_goal};
pub use static_net::{StaticQNet, WeightsError};

#[cfg(feature = "std")]
pub use policy::{Policy, PolicyError, load_policy};
#[cfg(feature = "std")]
pub use tract_engine::TractEngine;
