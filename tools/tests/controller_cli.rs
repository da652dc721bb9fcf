//! `vnplv eval --policy FILE.onnx`, `vnplv bench controller` and `vnplv policy blob` with the
//! onboard controller.

mod common;

use common::{fails_with, ok_json, outcome_total, scratch, vnplv};
use vnplv_controller::Family;
use vnplv_controller::onnx_writer::{random_tensors, write_onnx};

fn random_policy(dir: &std::path::Path, seed: u64) -> std::path::PathBuf {
    let path = dir.join(format!("random-{seed}.onnx"));
    let onnx = write_onnx(Family::VNPLV_V1, &random_tensors(Family::VNPLV_V1, seed)).unwrap();
    std::fs::write(&path, onnx).unwrap();
    path
}

#[test]
fn eval_sails_an_onnx_policy_with_the_controller() {
    let dir = scratch("ctl-eval");
    let p = random_policy(&dir, 3);
    let args = [
        "eval",
        "--policy",
        p.to_str().unwrap(),
        "--missions-per-bin",
        "2",
        "--obstacles",
        "moving",
        "--json",
    ];
    let r = ok_json(&vnplv(&args));
    let bins = r["ratd_by_bin"].as_array().unwrap();
    assert_eq!(bins.len(), 6);
    assert_eq!(outcome_total(&r), 12);
    // Deterministic: the same seed sails the same voyages.
    assert_eq!(ok_json(&vnplv(&args)), r);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_policy_files_are_refused_with_their_name() {
    let dir = scratch("ctl-bad");
    let junk = dir.join("junk.onnx");
    std::fs::write(&junk, b"not a protobuf at all").unwrap();
    fails_with(&["eval", "--policy", junk.to_str().unwrap()], "junk.onnx");
    let good = std::fs::read(random_policy(&dir, 1)).unwrap();
    let cut = dir.join("cut.onnx");
    std::fs::write(&cut, &good[..good.len() / 2]).unwrap();
    fails_with(&["eval", "--policy", cut.to_str().unwrap()], "cut.onnx");
    fails_with(
        &["eval", "--policy", "/nonexistent/policy.onnx"],
        "policy.onnx",
    );
    fails_with(
        &["bench", "controller", "--policy", junk.to_str().unwrap()],
        "junk.onnx",
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn benches_refuse_to_time_nothing() {
    // They printed all-zero figures and "0.0x" with a zero exit.
    fails_with(&["bench", "controller", "--steps", "0"], "--steps");
    fails_with(&["bench", "sim", "--decisions", "0"], "--decisions");
    // A huge step count aborted on its allocation (or panicked on capacity overflow).
    fails_with(
        &["bench", "controller", "--steps", "18446744073709551615"],
        "--steps must be 1..=1000000",
    );
    fails_with(
        &["bench", "sim", "--obstacles", "100000"],
        "--obstacles must be",
    );
    fails_with(
        &["bench", "controller", "--policy", "greedy"],
        "an ONNX policy file, or random",
    );
}

#[test]
fn the_weights_blob_written_for_the_vessel_steers_as_the_onnx_does() {
    // DESIGN converts a policy offline into a weights blob for a target without std; no
    // command wrote one.
    use vnplv_controller::{QEngine, StaticQNet};
    let dir = scratch("blob");
    let onnx = random_policy(&dir, 4);
    let out = dir.join("policy.weights");
    let o = vnplv(&[
        "policy",
        "blob",
        "--policy",
        onnx.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut from_blob = StaticQNet::from_blob(&std::fs::read(&out).unwrap()).unwrap();
    let policy = vnplv_controller::load_policy(&onnx).unwrap();
    let mut from_onnx = policy.static_engine().unwrap();
    let x: Vec<f32> = (0..Family::VNPLV_V1.input_len())
        .map(|i| ((i * 7) % 2) as f32)
        .collect();
    let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
    from_blob.q_values(&x, &mut a).unwrap();
    from_onnx.q_values(&x, &mut b).unwrap();
    assert_eq!(a, b);
    fails_with(
        &[
            "policy",
            "blob",
            "--policy",
            "/nonexistent.onnx",
            "--out",
            out.to_str().unwrap(),
        ],
        "nonexistent.onnx",
    );
    // The policy itself was replaced by its blob, exiting 0.
    let before = std::fs::read(&onnx).unwrap();
    fails_with(
        &[
            "policy",
            "blob",
            "--policy",
            onnx.to_str().unwrap(),
            "--out",
            onnx.to_str().unwrap(),
        ],
        "is an input",
    );
    assert_eq!(std::fs::read(&onnx).unwrap(), before);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bench_controller_reports_both_engines_and_no_allocations() {
    let r = ok_json(&vnplv(&[
        "bench",
        "controller",
        "--steps",
        "3000",
        "--json",
    ]));
    for engine in ["static_ns", "tract_ns"] {
        let l = &r[engine];
        let (p50, p99, max) = (
            l["p50"].as_u64().unwrap(),
            l["p99"].as_u64().unwrap(),
            l["max"].as_u64().unwrap(),
        );
        assert!(0 < p50 && p50 <= p99 && p99 <= max, "{engine}: {l}");
    }
    assert!(r["speedup_p50"].as_f64().unwrap() > 1.0, "{r}");
    assert_eq!(r["allocs_per_step"].as_f64(), Some(0.0), "{r}");
    assert_eq!(r["command_mismatches"], 0, "{r}");
}
