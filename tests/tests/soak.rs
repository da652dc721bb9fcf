//! The short soak CI runs: `vnplv soak` as a user runs it, every mission sailed, nothing lost,
//! both processes' memory sampled.

use serde_json::Value;
use vnplv_tests::vnplv;

#[test]
fn a_short_soak_sails_every_mission_and_loses_nothing() {
    let o = vnplv(&["soak", "--missions", "150", "--obstacles", "none", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(r["missions"], 150);
    assert_eq!(r["arrived"], 150);
    assert_eq!(r["crashes"], 0);
    let ipc = &r["ipc"];
    for k in [
        "lost_ticks",
        "deadline_misses",
        "controller_lost",
        "rejected",
    ] {
        assert_eq!(ipc[k], 0, "{k}");
    }
    assert_eq!(ipc["rtt_ns"]["samples"], ipc["ticks"]);
    for node in ["sim_rss", "controller_rss"] {
        let m = &r[node];
        let kib = |k: &str| m[k].as_i64().unwrap();
        // A process with a map loaded is megabytes; a baseline taken before it loaded is not.
        assert!(kib("warm_kib") > 4096, "{node}: {m}");
        assert!(
            kib("peak_kib") >= kib("end_kib").max(kib("warm_kib")),
            "{node}: {m}"
        );
        assert_eq!(
            kib("growth_kib"),
            kib("end_kib") - kib("warm_kib"),
            "{node}"
        );
    }
}

#[test]
fn a_soak_by_minutes_sails_until_its_time_is_up() {
    // It panicked at once: the simulator collected usize::MAX / 2 missions up front.
    let o = vnplv(&["soak", "--minutes", "0.05", "--obstacles", "none", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    let missions = r["missions"].as_u64().unwrap();
    assert!(missions >= 1 && r["arrived"] == missions, "{r}");
    assert!(r["wall_s"].as_f64().unwrap() >= 3.0, "{r}");
    assert_eq!(r["ipc"]["lost_ticks"], 0);
}

#[test]
fn a_soak_replays_an_ais_track_when_given_one() {
    // soak offered `--obstacles ais` but had no --ais to name the track.
    let Some(paper) = vnplv_tests::paper_data() else {
        eprintln!("skipped: ../shared/data/paper-halifax is not beside the workspace");
        return;
    };
    let ais = paper.join("ais_ferry_simple.csv");
    let args = ["soak", "--missions", "6", "--obstacles", "ais", "--json"];
    let o = vnplv(&[&args[..], &["--ais", ais.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(r["missions"], 6);
    assert_eq!(r["ipc"]["lost_ticks"], 0);
}

#[test]
fn a_soak_needs_a_length() {
    for args in [
        &["soak"][..],
        &["soak", "--missions", "0"],
        &["soak", "--minutes", "0"],
        &["soak", "--minutes=-1"],
        &["soak", "--minutes", "nan"],
        &["soak", "--minutes", "1e9"],
    ] {
        let o = vnplv(args);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--missions") || err.contains("--minutes"),
            "{err}"
        );
    }
}
