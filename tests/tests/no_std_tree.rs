//! The onboard crates stay `no_std` without `alloc`: every crate in their normal dependency tree
//! is on an allow-list of `no_std` crates, none with a `std` or `alloc` feature turned on, and
//! the crates' own sources never link `std` or `alloc` outside their tests.

use std::collections::BTreeSet;
use std::process::Command;

use vnplv_tests::workspace_root;

/// Crates known to be `no_std` and allocation-free with the features the tree gives them.
const ALLOWED: &[&str] = &[
    "vnplv-interfaces",
    "vnplv-controller",
    "libm",
    "crc",
    "crc-catalog",
    "heapless",
    "hash32",
    "byteorder",
    "stable_deref_trait",
];

/// `(crate, features)` for every crate in `package`'s normal tree without default features.
fn tree(package: &str) -> Vec<(String, BTreeSet<String>)> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(workspace_root())
        .args([
            "tree",
            "--frozen",
            "-p",
            package,
            "--no-default-features",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--format",
            "{p}|{f}",
        ])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (p, f) = l.split_once('|').unwrap_or((l, ""));
            let name = p.split_whitespace().next().unwrap_or_default().to_string();
            let features = f
                .split(',')
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect();
            (name, features)
        })
        .collect()
}

fn assert_no_std_tree(package: &str) {
    let t = tree(package);
    assert!(
        t.iter().any(|(n, _)| n == package),
        "{package} missing from its own tree"
    );
    for (name, features) in t {
        assert!(
            ALLOWED.contains(&name.as_str()),
            "{package} depends on {name}, not known to be no_std"
        );
        for bad in ["std", "alloc"] {
            assert!(
                !features.contains(bad),
                "{name} is built with feature {bad} under {package}"
            );
        }
    }
}

/// Every `.rs` file under `dir`, binaries (`src/bin`, std by nature) aside.
fn sources(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "bin") {
                out.extend(sources(&path));
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out
}

fn assert_sources_stay_core(dir: &str) {
    let src = workspace_root().join(dir).join("src");
    for path in sources(&src) {
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let l = line.trim();
            if l.starts_with("extern crate alloc") {
                panic!("{}:{}: links alloc", path.display(), i + 1);
            }
            if l.starts_with("extern crate std") {
                // Tests link std; so may the `std` feature, which the core never turns on.
                let gate = if i > 0 { lines[i - 1].trim() } else { "" };
                let gated = [
                    "#[cfg(test)]",
                    "#[cfg(feature = \"std\")]",
                    "#[cfg(any(test, feature = \"std\"))]",
                ]
                .contains(&gate);
                assert!(
                    gated,
                    "{}:{}: links std outside tests and the std feature",
                    path.display(),
                    i + 1
                );
            }
        }
        if path.file_name().is_some_and(|n| n == "lib.rs") {
            assert!(
                text.contains("#![no_std]"),
                "{} is not #![no_std]",
                path.display()
            );
        }
    }
}

#[test]
fn interfaces_is_no_std_without_alloc() {
    assert_no_std_tree("vnplv-interfaces");
    assert_sources_stay_core("interfaces");
}

#[test]
fn controller_core_is_no_std_without_alloc() {
    assert_no_std_tree("vnplv-controller");
    assert_sources_stay_core("controller");
}
