//! DQN training of the vnplv policies.
//!
//! This crate will own `vnplv-train`: a DQN (online and target networks, replay buffer,
//! exploration schedule) for the paper's two agents — VVN, fed only origin and destination, and
//! VNPLV, fed the controller's own local view with its shadow goal — stepping the simulator
//! in-process, and exporting `policy.onnx` checked by tract before it is written. Today it holds
//! no code of its own yet.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub use vnplv_interfaces as interfaces;
