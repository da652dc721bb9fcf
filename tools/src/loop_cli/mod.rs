//! The closed-loop commands of `vnplv` (binary side: they report with `anyhow`): `run`,
//! `soak`, `bench ipc`, and the hidden `node` subcommands that `run` starts from this very
//! executable, so that `cargo run --bin vnplv -- run` needs no other binary.

pub mod bench_ipc;
pub mod node;
pub mod rss_track;
pub mod run;
pub mod soak;
pub mod stop_request;

use std::path::PathBuf;

use anyhow::{Result, bail};

/// The policy `vnplv run` sails with no `--policy`: the shipped trained policy.
pub const SHIPPED_POLICY: &str = "data/halifax/policies/vnplv.onnx";

/// `--policy` as given, or the shipped policy. Never another policy in its place: a greedy
/// run reported as the trained policy's would be a wrong result.
pub fn default_policy(given: Option<String>) -> Result<String> {
    if let Some(p) = given {
        return Ok(p);
    }
    if !PathBuf::from(SHIPPED_POLICY).is_file() {
        bail!(
            "no --policy given and the shipped {SHIPPED_POLICY} is not here: run from the repository root, or give --policy FILE|greedy|random"
        );
    }
    Ok(SHIPPED_POLICY.into())
}
