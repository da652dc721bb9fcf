//! A short training on the real map, end to end: it runs, logs, checkpoints, exports an ONNX
//! both controller engines reproduce, resumes, and does the same again for the same seed.

use std::path::{Path, PathBuf};

use vnplv_controller::network::Family;
use vnplv_controller::{QEngine, load_policy};
use vnplv_simulator::scene::MapData;
use vnplv_trainer::curves;
use vnplv_trainer::preset::Hyper;
use vnplv_trainer::train::{TrainError, TrainRequest, train};

fn map_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/halifax")
}

fn request(family: Family, out: PathBuf, steps: u64) -> TrainRequest {
    let mut hyper = Hyper::improved(family);
    hyper.warmup = 100;
    hyper.batch = 16;
    hyper.train_every = 4;
    hyper.target_every = 20;
    TrainRequest {
        family,
        preset: "improved".into(),
        hyper,
        steps,
        seed: 7,
        out,
        traffic: true,
        missions_per_bin: 5,
        log_every: 100,
        checkpoint_every: 200,
        resume: false,
        check_inputs: 1_000,
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vnplv-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_short_vnplv_training_exports_a_policy_both_engines_run() {
    let data = MapData::load(&map_dir()).unwrap();
    let scene = data.scene().unwrap();
    let out = scratch("vnplv");
    let summary = train(
        &scene,
        &request(Family::VNPLV_V1, out.clone(), 400),
        &|_, _, _| {},
    )
    .unwrap();
    assert_eq!(summary.steps, 400);
    assert!(summary.updates > 50, "{}", summary.updates);
    assert_eq!(summary.agreement.inputs, 1_000);
    assert!(summary.agreement.tract_max_rel <= 1e-4);
    assert!(summary.agreement.static_max_rel <= 1e-4);
    for f in [
        "policy.onnx",
        "train.csv",
        "curves.png",
        "summary.json",
        "checkpoint/state.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let rows = curves::read(&out.join("train.csv")).unwrap();
    assert_eq!(rows.len(), 4);
    assert!(rows.last().unwrap().loss.is_finite());

    // The exported file loads in the controller: tract and the fixed-size engine agree on it.
    let policy = load_policy(out.join("policy.onnx")).unwrap();
    assert_eq!(policy.family(), Family::VNPLV_V1);
    let mut tract = policy.tract_engine().unwrap();
    let mut fixed = policy.static_engine().unwrap();
    let x: Vec<f32> = (0..Family::VNPLV_V1.input_len())
        .map(|i| f32::from(u8::from(i % 7 == 0)))
        .collect();
    let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
    tract.q_values(&x, &mut a).unwrap();
    fixed.q_values(&x, &mut b).unwrap();
    for (u, v) in a.iter().zip(&b) {
        assert!((u - v).abs() <= 1e-4 * u.abs().max(1.0), "{a:?} vs {b:?}");
    }

    // A new run into the folder would throw this one away; resuming must be asked for, and
    // only by the same run (it silently overwrote, or continued under another seed).
    let again = train(
        &scene,
        &request(Family::VNPLV_V1, out.clone(), 400),
        &|_, _, _| {},
    );
    assert!(
        matches!(again, Err(TrainError::WouldOverwrite(_))),
        "{again:?}"
    );
    let mut other_seed = request(Family::VNPLV_V1, out.clone(), 600);
    (other_seed.resume, other_seed.seed) = (true, 8);
    let e = train(&scene, &other_seed, &|_, _, _| {}).unwrap_err();
    assert!(e.to_string().contains("--seed 7, not 8"), "{e}");
    let mut nothing = request(Family::VNPLV_V1, scratch("nothing"), 600);
    nothing.resume = true;
    let e = train(&scene, &nothing, &|_, _, _| {}).unwrap_err();
    assert!(matches!(e, TrainError::NothingToResume(_)), "{e}");
    let _ = std::fs::remove_dir_all(&nothing.out);

    // Nor with other settings: a resume with --batch 7 and no traffic exited 0, its summary
    // giving the last invocation's settings as the whole run's.
    let mut other = request(Family::VNPLV_V1, out.clone(), 600);
    (other.resume, other.hyper.batch, other.traffic) = (true, 7, false);
    let e = train(&scene, &other, &|_, _, _| {}).unwrap_err();
    assert!(
        e.to_string().contains("hyper.batch") && e.to_string().contains("traffic"),
        "{e}"
    );

    // Nor on another map: the checkpoint named none, and a resume went on on whichever map.
    let state_path = out.join("checkpoint").join("state.json");
    let state = std::fs::read(&state_path).unwrap();
    let mut elsewhere: serde_json::Value = serde_json::from_slice(&state).unwrap();
    assert!(elsewhere["map_checksum"].is_u64(), "{elsewhere}");
    elsewhere["map_checksum"] = 1.into();
    std::fs::write(&state_path, elsewhere.to_string()).unwrap();
    let mut on_another_map = request(Family::VNPLV_V1, out.clone(), 600);
    on_another_map.resume = true;
    let e = train(&scene, &on_another_map, &|_, _, _| {}).unwrap_err();
    assert!(
        e.to_string().contains("map with checksum 0x00000001"),
        "{e}"
    );
    std::fs::write(&state_path, state).unwrap();

    // A run killed while its checkpoint was being replaced leaves the one before it aside,
    // beside a set half written: the resume takes the complete one.
    let ckpt = out.join("checkpoint");
    for f in ["weights.onnx", "target.onnx", "optimizer.bin", "state.json"] {
        assert!(ckpt.join(f).is_file(), "the checkpoint holds no {f}");
    }
    std::fs::rename(&ckpt, out.join("checkpoint.prev")).unwrap();
    std::fs::create_dir_all(out.join("checkpoint.partial")).unwrap();
    std::fs::write(out.join("checkpoint.partial/weights.onnx"), b"half a file").unwrap();

    // Resuming continues from the checkpoint's step up to the new total.
    let mut more = request(Family::VNPLV_V1, out.clone(), 600);
    more.resume = true;
    let resumed = train(&scene, &more, &|_, _, _| {}).unwrap();
    assert_eq!(resumed.steps, 600);
    assert!(resumed.updates > summary.updates);
    assert_eq!(curves::read(&out.join("train.csv")).unwrap().len(), 6);
    assert!(ckpt.join("state.json").is_file());
    assert!(!out.join("checkpoint.prev").exists() && !out.join("checkpoint.partial").exists());

    // A resume of a finished run trained nothing, re-exported from an empty replay buffer and
    // replaced the run's summary with one of a few seconds, exiting 0.
    let summary_before = std::fs::read(out.join("summary.json")).unwrap();
    for steps in [600, 400] {
        let mut done = request(Family::VNPLV_V1, out.clone(), steps);
        done.resume = true;
        let e = train(&scene, &done, &|_, _, _| {}).unwrap_err();
        assert!(
            matches!(e, TrainError::NothingLeft { at: 600, steps: s } if s == steps),
            "{e}"
        );
    }
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        summary_before
    );
    // Stopped after its last checkpoint and before its summary (the one there is of an
    // earlier, shorter invocation, which made it look finished): the resume finishes it.
    let mut shorter: serde_json::Value = serde_json::from_slice(&summary_before).unwrap();
    shorter["steps"] = 400.into();
    std::fs::write(out.join("summary.json"), shorter.to_string()).unwrap();
    std::fs::remove_file(out.join("policy.onnx")).unwrap();
    let mut finish = request(Family::VNPLV_V1, out.clone(), 600);
    finish.resume = true;
    let finished = train(&scene, &finish, &|_, _, _| {}).unwrap();
    assert_eq!(finished.steps, 600);
    assert_eq!(
        finished.agreement.inputs, 1_000,
        "all random, from an empty buffer"
    );
    assert!(out.join("policy.onnx").is_file() && out.join("summary.json").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_same_seed_trains_the_same_vvn_policy() {
    let data = MapData::load(&map_dir()).unwrap();
    let scene = data.scene().unwrap();
    let runs: Vec<Vec<u8>> = (0..2)
        .map(|k| {
            let out = scratch(&format!("vvn{k}"));
            train(
                &scene,
                &request(Family::Vvn, out.clone(), 600),
                &|_, _, _| {},
            )
            .unwrap();
            let bytes = std::fs::read(out.join("policy.onnx")).unwrap();
            let _ = std::fs::remove_dir_all(&out);
            bytes
        })
        .collect();
    assert!(
        runs[0] == runs[1],
        "two runs of one seed trained different weights"
    );
}
