//! DQN training of the vnplv policies, on burn's pure-Rust CPU backend (`flex`).
//!
//! The paper's two agents: **VNPLV**, a CNN over the controller's own local view with its
//! shadow goal, sailing toward the planner's intermediary goals, and **VVN**, an MLP fed only
//! the vessel's and the destination's coordinates. Both train in the in-process simulator with
//! the controller's code (view builder, fixed-size engine, safety mask, traffic shield), so what
//! is evaluated is what was trained, and both export `policy.onnx` through the controller's
//! ONNX writer only after tract and the fixed-size engine reproduce burn's Q-values.
//!
//! | module | what it does |
//! | --- | --- |
//! | [`preset`] | the paper's settings and the improved ones |
//! | [`qnet`] | the two networks in burn, in the ONNX contract's layout |
//! | [`replay`] | the replay buffer, views stored as bits |
//! | [`symmetry`] | the eight symmetries of the square, on views and actions |
//! | [`dqn`] | the learner: online and target networks, (Double) DQN targets |
//! | [`rollout`] | the actor: ε-greedy missions in the simulator, n-step transitions |
//! | [`export`] | ONNX export checked by both controller engines |
//! | [`curves`] | `train.csv` and `curves.png` |
//! | [`checkpoint`] | a run's checkpoint, replaced as one set; resume checks |
//! | [`train`] | one run: log, checkpoints, resume, export |
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod checkpoint;
pub mod curves;
pub mod dqn;
pub mod export;
pub mod preset;
pub mod qnet;
pub mod replay;
pub mod rollout;
pub mod symmetry;
pub mod train;

pub use vnplv_interfaces as interfaces;
