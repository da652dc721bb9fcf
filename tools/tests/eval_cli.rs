//! `vnplv eval` and `vnplv bench sim` as a user runs them.

mod common;

use common::{fails_with as fails, ok_json, outcome_total, vnplv};

#[test]
fn eval_prints_ratd_by_bin_and_outcomes_and_draws() {
    let png = std::env::temp_dir().join(format!("vnplv-eval-{}.png", std::process::id()));
    let base = [
        "eval",
        "--map",
        "data/halifax",
        "--policy",
        "greedy",
        "--missions-per-bin",
        "3",
        "--seed",
        "4",
        "--obstacles",
        "moving",
        "--json",
    ];
    let r = ok_json(&vnplv(
        &[&base[..], &["--png", png.to_str().unwrap()]].concat(),
    ));
    assert_eq!(r["seed"], 4);
    let bins = r["ratd_by_bin"].as_array().unwrap();
    assert_eq!(bins.len(), 6);
    assert_eq!(bins[0]["bin_deg"], 0.01);
    for b in bins {
        assert_eq!(b["missions"], 3);
        let ratd = b["ratd"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&ratd));
        assert_eq!(ratd, 100.0 * b["arrived"].as_f64().unwrap() / 3.0);
    }
    assert_eq!(outcome_total(&r), 18);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    let _ = std::fs::remove_file(png);
    // The same seed gives the same report, on one worker or all.
    let again = ok_json(&vnplv(&[&base[..], &["--threads", "1"]].concat()));
    assert_eq!(again, r);
}

#[test]
fn eval_replays_the_papers_scenario_and_any_ais_file() {
    let Some(paper) = common::paper_data() else {
        eprintln!("skipped: ../shared/data/paper-halifax is not beside the workspace");
        return;
    };
    let r = ok_json(&vnplv(&[
        "eval",
        "--missions-per-bin",
        "2",
        "--obstacles",
        "paper",
        "--json",
    ]));
    assert_eq!(r["ratd_by_bin"].as_array().unwrap().len(), 6);
    let ais = paper.join("ais_ferry_simple.csv");
    let r = ok_json(&vnplv(&[
        "eval",
        "--missions-per-bin",
        "2",
        "--obstacles",
        "ais",
        "--ais",
        ais.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(r["ratd_by_bin"].as_array().unwrap().len(), 6);
}

#[test]
fn bench_sim_reports_decisions_per_second() {
    let r = ok_json(&vnplv(&["bench", "sim", "--decisions", "500", "--json"]));
    assert!(r["decisions_per_s"].as_f64().unwrap() > 0.0);
    assert_eq!(r["obstacles"], 20);
    assert_eq!(r["decisions"], 500);
}

#[test]
fn bad_input_gives_one_line_and_a_nonzero_exit() {
    fails(&["eval", "--map", "/nonexistent"], "map.bin");
    fails(&["eval", "--obstacles", "ais"], "--ais FILE");
    // An --ais with other obstacles was silently ignored.
    fails(
        &["eval", "--obstacles", "none", "--ais", "/some.csv"],
        "only read with --obstacles ais",
    );
    fails(
        &["eval", "--policy", "gredy"],
        "--policy takes greedy, random",
    );
    fails(&["eval", "--threads", "100000"], "more than 1024");
    // A billion missions a bin ran the machine out of memory drawing them.
    fails(
        &["eval", "--missions-per-bin", "1000000000"],
        "from 1 to 100000",
    );
    fails(&["run", "--missions-per-bin", "0"], "from 1 to 100000");
    // A picture that could not be written threw away every mission sailed, after them.
    for cmd in ["eval", "run"] {
        fails(
            &[cmd, "--policy", "greedy", "--png", "/nonexistent/x.png"],
            "--png /nonexistent/x.png: no folder /nonexistent",
        );
        fails(&[cmd, "--policy", "greedy", "--png", "/tmp"], "is a folder");
        // The map's own picture is what the tracks are drawn over: it was replaced by them.
        fails(
            &[cmd, "--policy", "greedy", "--png", "data/halifax/map.png"],
            "is an input",
        );
        // Flags for other settings were taken and ignored, exiting 0.
        fails(
            &[cmd, "--obstacles", "moving", "--paper-data", "/x"],
            "--paper-data is only read with --obstacles paper",
        );
    }
    fails(
        &["run", "--period-ms", "5"],
        "--period-ms is only read with --mode realtime",
    );
    // Taken and ignored: random has no shield.
    for cmd in ["eval", "run"] {
        fails(
            &[cmd, "--policy", "random", "--shield", "off"],
            "--shield is not read with --policy random",
        );
    }
    // The hint was eval's, naming greedy and random, which a blob cannot be made of.
    fails(
        &[
            "policy",
            "blob",
            "--policy",
            "random",
            "--out",
            "/tmp/x.blob",
        ],
        "policy blob takes an ONNX policy file",
    );
    // Read only by the simulator, once both processes had started ("the simulator process
    // failed … vnplv node: error: …").
    let line = common::one_error_line(&common::vnplv(&[
        "run",
        "--obstacles",
        "ais",
        "--ais",
        "/nonexistent.csv",
    ]));
    assert!(line.starts_with("vnplv: error: /nonexistent.csv"), "{line}");
    // `run` refused over a minute while the simulator it starts took up to an hour.
    for cmd in ["run", "soak"] {
        for p in ["0", "3600001"] {
            fails(
                &[cmd, "--mode", "realtime", "--period-ms", p],
                "1..=3600000",
            );
        }
    }
    let report = std::env::temp_dir().join(format!("vnplv-chart-in-{}.json", std::process::id()));
    std::fs::write(&report, "{}").unwrap();
    fails(
        &[
            "chart",
            report.to_str().unwrap(),
            "--png",
            report.to_str().unwrap(),
        ],
        "is an input",
    );
    assert_eq!(
        std::fs::read(&report).unwrap(),
        b"{}",
        "the report was replaced"
    );
    let _ = std::fs::remove_file(report);
    fails(
        &["eval", "--map", "data/halifax/map.bin"],
        "give the folder that holds map.bin",
    );
    let unplanned = common::scratch("unplanned");
    for f in ["map.bin", "land.geojson"] {
        std::fs::copy(common::halifax().join(f), unplanned.join(f)).unwrap();
    }
    fails(
        &["eval", "--map", unplanned.to_str().unwrap()],
        "run vnplv plan first",
    );
    std::fs::remove_dir_all(unplanned).unwrap();
    fails(
        &["eval", "--obstacles", "ais", "--ais", "/nonexistent.csv"],
        "nonexistent.csv",
    );
    fails(&["eval", "--missions-per-bin", "0"], "from 1 to 100000");
    fails(
        &[
            "eval",
            "--obstacles",
            "paper",
            "--paper-data",
            "/nonexistent",
        ],
        "static_vessels.csv",
    );
    let bad = std::env::temp_dir().join(format!("vnplv-bad-ais-{}.csv", std::process::id()));
    std::fs::write(
        &bad,
        "mmsi,event_time,x,y\n1,2019-03-07T14:04:56Z,-63.57,44.65\nnope\n",
    )
    .unwrap();
    fails(
        &["eval", "--obstacles", "ais", "--ais", bad.to_str().unwrap()],
        ":3:",
    );
    let _ = std::fs::remove_file(bad);
    for args in [
        &["eval", "--help"][..],
        &["bench", "--help"],
        &["bench", "sim", "--help"],
    ] {
        let o = vnplv(args);
        assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
}
