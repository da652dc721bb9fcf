//! The closed-loop commands of `vnplv` (binary side: they report with `anyhow`): `run`,
//! `soak`, `bench ipc`, and the hidden `node` subcommands that `run` starts from this very
//! executable, so that `cargo run --bin vnplv -- run` needs no other binary.

pub mod bench_ipc;
pub mod node;
pub mod run;
pub mod soak;

use std::path::PathBuf;

/// The policy `vnplv run` sails with no `--policy`: the shipped trained policy, else greedy.
pub const SHIPPED_POLICY: &str = "data/halifax/policies/vnplv.onnx";

/// `--policy` as given, or the shipped policy, or greedy with a note.
pub fn default_policy(given: Option<String>) -> String {
    if let Some(p) = given {
        return p;
    }
    if PathBuf::from(SHIPPED_POLICY).is_file() {
        return SHIPPED_POLICY.into();
    }
    eprintln!("note: {SHIPPED_POLICY} is not shipped yet; sailing the greedy route follower");
    "greedy".into()
}
