//! What the command-line tests share: running `vnplv` as a user would, and reading its answer.

#![allow(
    dead_code,
    reason = "each test binary uses its own subset of these helpers"
)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The embedded Halifax map folder.
pub fn halifax() -> PathBuf {
    root().join("data/halifax")
}

/// The paper's reference data beside the workspace, if it is there.
pub fn paper_data() -> Option<PathBuf> {
    let p = root().join("../shared/data/paper-halifax");
    p.join("HalifaxBuffer50m2.shp").is_file().then_some(p)
}

/// Runs `vnplv` from the workspace root.
pub fn vnplv(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vnplv"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("run vnplv")
}

/// An empty folder of this test's own.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vnplv-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The JSON a successful command printed.
pub fn ok_json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A failed command: non-zero exit, no panic, and exactly one error line (progress lines
/// aside), which is returned.
pub fn one_error_line(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
    let errors: Vec<&str> = err.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(errors.len(), 1, "expected one error line: {err}");
    errors[0].to_string()
}

/// A failed command whose one error line mentions `needle`.
pub fn fails_with(args: &[&str], needle: &str) {
    let line = one_error_line(&vnplv(args));
    assert!(
        line.contains(needle),
        "{args:?}: {line:?} does not mention {needle:?}"
    );
}

/// Missions counted in an eval report's outcomes, whatever their end.
pub fn outcome_total(report: &serde_json::Value) -> u64 {
    let o = &report["outcomes"];
    ["arrive", "land", "obstacle", "vanish", "step_limit"]
        .iter()
        .map(|k| o[k].as_u64().unwrap())
        .sum()
}
