//! The closed loop over iceoryx2 as a user runs it: `vnplv run` in lockstep sails exactly what
//! `vnplv eval` sails in-process (blocking, busy polling, pinned), two runs at once do not
//! meet, and `vnplv bench ipc` measures it.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use vnplv_tests::{output_within, vnplv, workspace_bin, workspace_root};

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

fn assert_same_report(run: &Value, eval: &Value) {
    for k in [
        "seed",
        "ratd_by_bin",
        "outcomes",
        "shield_overrides",
        "bins_short",
        "digest",
    ] {
        assert_eq!(run[k], eval[k], "{k} differs");
    }
}

const COMMON: [&str; 8] = [
    "--missions-per-bin",
    "1",
    "--seed",
    "5",
    "--obstacles",
    "moving",
    "--policy",
    "greedy",
];

#[test]
fn lockstep_run_sails_the_evaluations_trajectories() {
    let eval = json(&vnplv(&[&["eval", "--json"][..], &COMMON].concat()));
    let run = json(&vnplv(
        &[&["run", "--mode", "lockstep", "--json"][..], &COMMON].concat(),
    ));
    assert_same_report(&run, &eval);
    let ipc = &run["ipc"];
    assert_eq!(ipc["lost_ticks"], 0);
    assert_eq!(ipc["controller_lost"], 0);
    assert_eq!(ipc["rejected"], 0);
    assert!(ipc["ticks"].as_u64().unwrap() > 0);
    assert!(ipc["rtt_ns"]["p99"].as_u64().unwrap() > 0);
    assert_eq!(run["policy"], "greedy");
}

#[test]
fn a_realtime_run_keeps_a_two_millisecond_period_instead_of_overrunning_it() {
    // The simulator waited out each period with iceoryx2's timed wait, whose timeout the
    // kernel keeps in jiffies: a period of 2 ms took 8 ms or more, every tick after an
    // overrun was published with its deadline gone, and three in four were missed (the
    // controller "lost" hundreds of times a minute while answering in 50 µs). The bound is
    // loose: the fixed loop misses under 1% here, the broken one 75%.
    let run = json(&vnplv(&[
        "run",
        "--mode",
        "realtime",
        "--period-ms",
        "2",
        "--missions-per-bin",
        "1",
        "--obstacles",
        "none",
        "--policy",
        "greedy",
        "--json",
    ]));
    let ipc = &run["ipc"];
    let (ticks, misses) = (
        ipc["ticks"].as_u64().unwrap(),
        ipc["deadline_misses"].as_u64().unwrap(),
    );
    assert!(ticks > 100, "{ipc}");
    assert!(
        misses * 10 < ticks,
        "{misses} of {ticks} ticks missed: {ipc}"
    );
    // Sailing took about a period a tick, not the 8 ms or more the jiffy-kept wait took. The
    // bound is twice the period, half the broken loop's: 1.5 periods failed once (3.2 ms a
    // tick) with seven CPU-bound processes on two cores, where the simulator's own physics
    // overran its period.
    let sailing_ms = ipc["sailing_ns"].as_u64().unwrap() / 1_000_000;
    assert!(
        sailing_ms < ticks * 2 * 2,
        "{sailing_ms} ms for {ticks} ticks"
    );
}

#[test]
fn a_run_without_the_shipped_policy_at_hand_refuses_instead_of_sailing_greedy() {
    // It sailed the greedy follower with a note, and its report named no policy: greedy
    // results could pass for the trained policy's.
    let elsewhere = std::env::temp_dir();
    let map = workspace_root().join("data/halifax");
    let o = std::process::Command::new(vnplv_tests::workspace_bin("vnplv"))
        .current_dir(&elsewhere)
        .args([
            "run",
            "--missions-per-bin",
            "1",
            "--map",
            map.to_str().unwrap(),
        ])
        .output()
        .expect("run vnplv");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--policy") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn a_run_sweeps_the_scratch_folders_of_runs_that_are_gone() {
    // A killed or failed run left /tmp/vnplv-run-<id>/ (logs, a record) for ever.
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let stale = std::env::temp_dir().join(format!("vnplv-run-{pid}-dead"));
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join("sim.log"), "old").unwrap();
    std::fs::write(stale.join("owner"), format!("{pid} 1")).unwrap();
    // A folder without an owner stamp (made by hand, or by another tool) is not judged.
    let chosen = std::env::temp_dir().join(format!("vnplv-run-{pid}-mine"));
    std::fs::create_dir_all(&chosen).unwrap();
    let o = vnplv(&[&["run", "--json"][..], &COMMON].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!stale.exists(), "the gone run's folder is still there");
    assert!(
        chosen.exists(),
        "a folder of a run id a user chose was removed"
    );
    std::fs::remove_dir_all(chosen).unwrap();
}

/// The first CPU this process may run on, from `/proc/self/status` (CI may hand out any).
fn a_cpu() -> String {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let list = status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .unwrap();
    list.trim().split([',', '-']).next().unwrap().to_string()
}

#[test]
fn lockstep_run_with_both_nodes_on_one_cpu_sails_the_evaluations_trajectories() {
    let cpu = a_cpu();
    let eval = json(&vnplv(&[&["eval", "--json"][..], &COMMON].concat()));
    let run = json(&vnplv(
        &[&["run", "--cpus", &cpu, "--json"][..], &COMMON].concat(),
    ));
    assert_same_report(&run, &eval);
    assert_eq!(run["ipc"]["lost_ticks"], 0);
    let o = vnplv(&["run", "--cpus", "100000", "--missions-per-bin", "1"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--cpus") && err.contains("CPU 100000"),
        "{err}"
    );
    let o = vnplv(&["run", "--cpus", "0,x"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a CPU"));
}

#[test]
fn lockstep_run_busy_polling_sails_the_evaluations_trajectories() {
    let eval = json(&vnplv(&[&["eval", "--json"][..], &COMMON].concat()));
    let run = json(&vnplv(
        &[&["run", "--busy-poll", "--json"][..], &COMMON].concat(),
    ));
    assert_same_report(&run, &eval);
    assert_eq!(run["ipc"]["lost_ticks"], 0);
    let o = vnplv(&["run", "--busy-poll", "--cpus", &a_cpu()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("two CPUs"));
}

#[test]
fn lockstep_run_equals_eval_with_the_onboard_controller() {
    let dir = std::env::temp_dir().join(format!("vnplv-loop-onnx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("random.onnx");
    let family = vnplv_controller::Family::VNPLV_V1;
    let onnx = vnplv_controller::onnx_writer::write_onnx(
        family,
        &vnplv_controller::onnx_writer::random_tensors(family, 3),
    )
    .unwrap();
    std::fs::write(&file, onnx).unwrap();
    lockstep_run_equals_eval_with(file.to_str().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `vnplv run` and `vnplv eval` of `policy`, one mission a bin, give the same report.
fn lockstep_run_equals_eval_with(policy: &str) {
    let args = [
        "--missions-per-bin",
        "1",
        "--seed",
        "2",
        "--obstacles",
        "none",
        "--policy",
        policy,
    ];
    let eval = json(&vnplv(&[&["eval", "--json"][..], &args].concat()));
    let run = json(&vnplv(&[&["run", "--json"][..], &args].concat()));
    assert_same_report(&run, &eval);
}

#[test]
fn lockstep_run_judges_a_vvn_policy_on_direct_missions_as_eval_does() {
    // The loop judged VVN on the planner's route (100-step goals) where eval gives it the
    // destination as its only goal: the shipped VVN 'vanished' 5 times in the loop, 0 in eval.
    lockstep_run_equals_eval_with("data/halifax/policies/vvn.onnx");
}

#[test]
fn two_runs_at_once_do_not_meet() {
    let start = |id: &str| {
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .args([&["run", "--json", "--run-id", id][..], &COMMON].concat())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("start vnplv run")
    };
    let id = std::process::id();
    let (a, b) = (start(&format!("par-a-{id}")), start(&format!("par-b-{id}")));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let (a, b) = (json(&a), json(&b));
    assert_same_report(&a, &b);
    for r in [&a, &b] {
        assert_eq!(r["ipc"]["lost_ticks"], 0);
        assert_eq!(r["ipc"]["rejected"], 0);
    }
}

#[test]
fn a_run_id_in_use_is_refused_not_shared() {
    // Two runs of one id met on the same services and scratch folder: one sailed a wrong
    // report (612 commands rejected) with a zero exit, the other failed with its logs deleted
    // by the first one's clean-up.
    let id = format!("in-use-{}", std::process::id());
    let owner = std::env::temp_dir()
        .join(format!("vnplv-run-{id}"))
        .join("owner");
    // Real time, so that it still sails (seconds) when the second one starts.
    let slow = [
        "run",
        "--json",
        "--mode",
        "realtime",
        "--period-ms",
        "5",
        "--run-id",
        &id,
    ];
    let first = Command::new(workspace_bin("vnplv"))
        .current_dir(workspace_root())
        .args([&slow[..], &COMMON].concat())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start vnplv run");
    let until = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::read_to_string(&owner)
        .unwrap_or_default()
        .is_empty()
    {
        assert!(
            std::time::Instant::now() < until,
            "the first run never claimed {id}"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = vnplv(&[&["run", "--json", "--run-id", &id][..], &COMMON].concat());
    let pid = first.id();
    let first = first.wait_with_output().unwrap();
    assert!(!second.status.success());
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains(&format!("run id {id}: in use by vnplv process {pid}")),
        "{err}"
    );
    let r = json(&first);
    assert_eq!(r["ipc"]["rejected"], 0, "{}", r["ipc"]);
}

#[test]
fn bad_input_is_one_clear_line() {
    let o = vnplv(&["run", "--missions-per-bin", "0"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--missions-per-bin"), "{err}");
    // A huge wait overflowed the simulator's deadline (Instant + Duration panics).
    let o = vnplv(&["run", "--controller-wait-s", "18446744073709551615"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--controller-wait-s must be"));
    let o = vnplv(&["run", "--policy", "/nonexistent.onnx"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nonexistent"));
    assert!(Path::new(&workspace_root()).join("data/halifax").is_dir());
}

#[test]
fn bench_ipc_measures_the_loop_between_two_ping_pongs_of_the_same_payloads() {
    let r = json(&vnplv(&[
        "bench",
        "ipc",
        "--round-trips",
        "300",
        "--missions-per-bin",
        "1",
        "--hiccup-ms",
        "20",
        "--json",
    ]));
    for k in ["bare_rtt_ns", "paced_bare_rtt_ns"] {
        assert_eq!(r[k]["samples"], 300, "{k}");
        assert!(r[k]["p50"].as_u64().unwrap() > 0, "{k}");
    }
    let loop_rtt = &r["loop_rtt_ns"];
    assert!(loop_rtt["samples"].as_u64().unwrap() > 0);
    assert!(loop_rtt["p50"].as_u64().unwrap() <= loop_rtt["p99"].as_u64().unwrap());
    // Unpaced by the user, the ping-pong copies the loop's tick interval.
    assert!(r["loop_tick_ns"].as_u64().unwrap() > 0);
    assert_eq!(r["pace_ns"], r["loop_tick_ns"]);
    let p99 = |k: &str| r[k]["p99"].as_f64().unwrap();
    let ratio = r["ratio_p99"].as_f64().unwrap();
    assert!((ratio - p99("loop_rtt_ns") / p99("bare_rtt_ns")).abs() < 1e-9);
    let paced = r["ratio_p99_paced"].as_f64().unwrap();
    assert!((paced - p99("loop_rtt_ns") / p99("paced_bare_rtt_ns")).abs() < 1e-9);
    let m = &r["machine"];
    assert!(m["threads"].as_u64().unwrap() >= 1);
    assert!(m["seconds"].as_f64().unwrap() >= 0.02);
    assert!((0.0..=1.0).contains(&m["lost_share"].as_f64().unwrap()));
    let alone = m["alone_over_2us_per_s"].as_f64();
    let threads = m["threads"].as_u64().unwrap();
    assert_eq!(alone.is_some(), threads >= 2, "{m}");
    assert!(
        alone.unwrap_or(0.0) <= m["over_2us_per_s"].as_f64().unwrap(),
        "{m}"
    );
}

/// `vnplv bench ipc` on a short loop and short ping-pongs, without the hiccup measure, plus
/// `extra`.
fn short_bench_ipc(extra: &[&str]) -> Value {
    let base = [
        "bench",
        "ipc",
        "--round-trips",
        "50",
        "--missions-per-bin",
        "1",
        "--hiccup-ms",
        "0",
        "--json",
    ];
    json(&vnplv(&[&base[..], extra].concat()))
}

#[test]
fn bench_ipc_paces_and_pins_as_told_and_refuses_nothing_to_measure() {
    let r = short_bench_ipc(&["--pace-us", "200"]);
    assert_eq!(r["pace_ns"], 200_000);
    assert!(r["machine"].is_null());
    let cpu = a_cpu();
    let r = short_bench_ipc(&["--cpus", &cpu]);
    let cpu: u64 = cpu.parse().unwrap();
    assert_eq!(r["cpus"], serde_json::json!([cpu, cpu]));
    assert_eq!(r["paced_bare_rtt_ns"]["samples"], 50);
    // Past the bounds, an hour or more of measuring went by with nothing shown.
    for bad in [
        &["--round-trips", "0"][..],
        &["--missions-per-bin", "0"],
        &["--hiccup-ms", "60001"],
        &["--pace-us", "1000000", "--round-trips", "3601"],
    ] {
        let o = vnplv(&[&["bench", "ipc"][..], bad].concat());
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(bad[0]), "{err}");
    }
}

#[test]
fn the_standalone_binaries_close_the_loop_and_the_controller_refuses_bad_input() {
    // `vnplv-sim` and `vnplv-controller`, as a user starts them by hand: the controller runs
    // the shipped policy on the fixed-size kernel and exits when the simulator finishes, and
    // among traffic they sail what `vnplv eval` measures (the onboard controller's shield
    // assumed another speed than the evaluated one's).
    let run = format!("standalone-{}", std::process::id());
    let dir = std::env::temp_dir().join(format!("vnplv-{run}"));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("record.json");
    let controller = Command::new(workspace_bin("vnplv-controller"))
        .current_dir(workspace_root())
        .args([
            "--run-id",
            &run,
            "--policy",
            "data/halifax/policies/vnplv.onnx",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start vnplv-controller");
    let sim = Command::new(workspace_bin("vnplv-sim"))
        .current_dir(workspace_root())
        .args(["--run-id", &run, "--missions-per-bin", "1"])
        .args(["--obstacles", "moving", "--record", rec.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start vnplv-sim");
    let limit = std::time::Duration::from_secs(120);
    let sim = output_within(sim, limit, "vnplv-sim");
    let controller = output_within(controller, limit, "vnplv-controller");
    let ctl_err = String::from_utf8_lossy(&controller.stderr);
    assert!(
        sim.status.success(),
        "{}\nthe controller said: {ctl_err}",
        String::from_utf8_lossy(&sim.stderr)
    );
    assert!(controller.status.success(), "{ctl_err}");
    assert!(ctl_err.contains("sim_finished"), "{ctl_err}");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&rec).unwrap()).unwrap();
    assert!(!r["missions"].as_array().unwrap().is_empty());
    assert_eq!(r["ipc"]["lost_ticks"], 0, "{}", r["ipc"]);
    assert_eq!(r["ipc"]["rejected"], 0, "{}", r["ipc"]);
    let eval = json(&vnplv(&[
        "eval",
        "--policy",
        "data/halifax/policies/vnplv.onnx",
        "--missions-per-bin",
        "1",
        "--obstacles",
        "moving",
        "--json",
    ]));
    assert_same_report(&r["report"], &eval);
    let _ = std::fs::remove_dir_all(&dir);
    // A heartbeat due `now + u64::MAX ms` panicked; the cause of a missing policy was told twice.
    let ctl = |args: &[&str]| {
        Command::new(workspace_bin("vnplv-controller"))
            .current_dir(workspace_root())
            .args([&["--run-id", "bad-input"][..], args].concat())
            .output()
            .unwrap()
    };
    let o = ctl(&[
        "--policy",
        "p.onnx",
        "--heartbeat-ms",
        "18446744073709551615",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--heartbeat-ms"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let o = ctl(&["--policy", "/nonexistent/p.onnx"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}
