//! `vnplv-train`'s refusals of bad input: one line, a non-zero exit, nothing written.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vnplv-train-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `vnplv-train` with `args` from the workspace root; the error it printed.
fn refused(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_vnplv-train"))
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn bad_input_is_refused_with_what_is_wrong() {
    let dir = scratch("bad");
    // A hundred thousand threads filled 31 GB of address space, and hung.
    let e = refused(&[
        "--algo",
        "vvn",
        "--threads",
        "100000",
        "--out",
        "/nonexistent",
    ]);
    assert!(e.contains("--threads 100000 is more than 1024"), "{e}");
    // A file as --out read "File exists (os error 17): File exists (os error 17)".
    let file = dir.join("report.json");
    std::fs::write(&file, "{}").unwrap();
    let e = refused(&[
        "--algo",
        "vvn",
        "--steps",
        "2100",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(
        e.contains("is a file") && e.matches("os error").count() == 0,
        "{e}"
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"{}");
    // An empty log drew a blank chart over the run's curves.
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("train.csv"), "").unwrap();
    let e = refused(&["--curves-only", "--out", run.to_str().unwrap()]);
    assert!(e.contains("train.csv"), "{e}");
    assert!(!run.join("curves.png").exists());
    std::fs::remove_dir_all(dir).unwrap();
}
