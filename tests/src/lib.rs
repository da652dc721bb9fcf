//! Cross-crate and cross-process tests of vnplv.
//!
//! The tests under `tests/` drive the built binaries as a user would: `vnplv run`, `soak` and
//! `bench ipc`, the standalone `vnplv-sim` and `vnplv-controller`, both nodes with faults
//! injected (killed, stopped, signalled, sent malformed messages), and the onboard crates'
//! `no_std` dependency trees. (The map and planner commands are tested in `tools/tests/`.)
//! This library holds the helpers they share.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The workspace root, found from this crate's manifest directory.
pub fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.parent().map(PathBuf::from).unwrap_or(here)
}

/// The paper's reference data, `../shared/data/paper-halifax/` beside the workspace, if present.
pub fn paper_data() -> Option<PathBuf> {
    let p = workspace_root().join("../shared/data/paper-halifax");
    p.join("HalifaxBuffer50m2.shp").is_file().then_some(p)
}

/// A binary of the workspace, from the target folder this test runs from (`cargo test
/// --workspace` builds every package's binaries before running tests).
pub fn workspace_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .map(PathBuf::from)
        .unwrap_or_default();
    let bin = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    let build = match name {
        "vnplv-sim" => "cargo build -p vnplv-simulator --features ipc --bin vnplv-sim",
        "vnplv-controller" => {
            "cargo build -p vnplv-controller --features ipc --bin vnplv-controller"
        }
        _ => "cargo build -p vnplv-tools --bin vnplv",
    };
    assert!(
        bin.is_file(),
        "{} is missing: build it first with `{build}` (or run `cargo test --workspace`, which \
         builds every binary)",
        bin.display()
    );
    bin
}

/// `vnplv args…` run from the workspace root, to its end.
pub fn vnplv(args: &[&str]) -> Output {
    Command::new(workspace_bin("vnplv"))
        .current_dir(workspace_root())
        .args(args)
        .output()
        .expect("run vnplv")
}

/// The output of `child` (its pipes read once it has ended), which must end within `limit`:
/// past it the child is killed and the test fails, naming it `what`.
pub fn output_within(
    mut child: std::process::Child,
    limit: std::time::Duration,
    what: &str,
) -> Output {
    let until = std::time::Instant::now() + limit;
    while child.try_wait().ok().flatten().is_none() {
        if std::time::Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not end within {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child.wait_with_output().expect("read the child's output")
}
