//! Policy files: what the writer makes loads in both engines; anything malformed or mismatched
//! is refused at load with an error that says what is wrong.

mod common;

use prost::Message;
use tract_onnx::pb;
use vnplv_controller::network::{Family, VNPLV_TENSORS_V1};
use vnplv_controller::onnx_writer::{random_tensors, write_onnx};
use vnplv_controller::policy::{Policy, PolicyError, load_policy};
use vnplv_controller::{QEngine, StaticQNet};

fn onnx(family: Family) -> Vec<u8> {
    write_onnx(family, &random_tensors(family, 3)).unwrap()
}

fn edit(family: Family, f: impl FnOnce(&mut pb::ModelProto)) -> Vec<u8> {
    let mut m = pb::ModelProto::decode(onnx(family).as_slice()).unwrap();
    f(&mut m);
    m.encode_to_vec()
}

fn graph(m: &mut pb::ModelProto) -> &mut pb::GraphProto {
    m.graph.as_mut().unwrap()
}

#[test]
fn written_policies_load_in_both_engines_and_as_a_blob() {
    for family in [Family::VNPLV_V1, Family::Vvn] {
        let p = Policy::from_onnx(onnx(family)).unwrap();
        assert_eq!(p.family(), family);
        let mut fast = p.static_engine().unwrap();
        let mut tract = p.tract_engine().unwrap();
        let mut blob = StaticQNet::from_blob(p.weights_blob()).unwrap();
        let x: Vec<f32> = (0..family.input_len())
            .map(|i| ((i * 37) % 11) as f32 / 10.0)
            .collect();
        let (mut a, mut b, mut c) = ([0.0; 8], [0.0; 8], [0.0; 8]);
        fast.q_values(&x, &mut a).unwrap();
        tract.q_values(&x, &mut b).unwrap();
        blob.q_values(&x, &mut c).unwrap();
        assert_eq!(a, c, "the blob is the same weights");
        for (u, v) in a.iter().zip(&b) {
            assert!((u - v).abs() <= 1e-4 * (1.0 + v.abs()), "{a:?} vs {b:?}");
        }
        assert!(
            a.iter().any(|v| *v != a[0]),
            "random weights give distinct values"
        );
    }
}

#[test]
fn untransposed_gemm_weights_are_accepted() {
    let mut tensors = random_tensors(Family::Vvn, 5);
    let reference = Policy::from_onnx(write_onnx(Family::Vvn, &tensors).unwrap()).unwrap();
    // fc1.w is [64, 4]; store it as [4, 64] with transB = 0.
    let w = tensors[0].clone();
    tensors[0] = (0..4)
        .flat_map(|i| (0..64).map(move |o| (i, o)))
        .map(|(i, o)| w[o * 4 + i])
        .collect();
    let bytes = write_onnx(Family::Vvn, &tensors).unwrap();
    let mut m = pb::ModelProto::decode(bytes.as_slice()).unwrap();
    let g = graph(&mut m);
    g.initializer[0].dims = vec![4, 64];
    for a in &mut g.node[0].attribute {
        if a.name == "transB" {
            a.i = 0;
        }
    }
    let p = Policy::from_onnx(m.encode_to_vec()).unwrap();
    let x = [0.3, -0.2, 0.9, 0.1];
    let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
    p.static_engine().unwrap().q_values(&x, &mut a).unwrap();
    reference
        .static_engine()
        .unwrap()
        .q_values(&x, &mut b)
        .unwrap();
    assert_eq!(a, b);
}

#[test]
fn not_onnx_is_refused() {
    for bytes in [
        Vec::new(),
        b"\x89PNG\r\n\x1a\n not a policy".to_vec(),
        vec![0xFF; 64],
        (0..4096u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect(),
    ] {
        let e = Policy::from_onnx(bytes).unwrap_err();
        assert!(
            matches!(e, PolicyError::NotOnnx(_) | PolicyError::Unsupported(_)),
            "{e}"
        );
    }
}

#[test]
fn truncated_files_are_refused() {
    let full = onnx(Family::VNPLV_V1);
    for cut in [
        1,
        10,
        100,
        full.len() / 3,
        full.len() / 2,
        full.len() - 100,
        full.len() - 1,
    ] {
        let e = Policy::from_onnx(full[..cut].to_vec()).unwrap_err();
        assert!(
            matches!(
                e,
                PolicyError::NotOnnx(_) | PolicyError::Unsupported(_) | PolicyError::Shape { .. }
            ),
            "cut at {cut}: {e}"
        );
    }
}

#[test]
fn mismatched_models_are_refused_with_what_differs() {
    let shape = |e: PolicyError, name: &str| match e {
        PolicyError::Shape { tensor, .. } => assert_eq!(tensor, name),
        e => panic!("expected a shape error for {name}, got {e}"),
    };
    let dim = |d: i64| pb::tensor_shape_proto::Dimension {
        denotation: String::new(),
        value: Some(pb::tensor_shape_proto::dimension::Value::DimValue(d)),
    };
    let set_shape = |v: &mut pb::ValueInfoProto, dims: &[i64]| {
        if let Some(pb::type_proto::Value::TensorType(t)) =
            v.r#type.as_mut().and_then(|t| t.value.as_mut())
        {
            t.shape.as_mut().unwrap().dim = dims.iter().map(|&d| dim(d)).collect();
        }
    };
    let e = Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
        set_shape(&mut graph(m).input[0], &[1, 1, 51, 51])
    }))
    .unwrap_err();
    shape(e, "view");
    let e = Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
        set_shape(&mut graph(m).input[0], &[1, 3, 64, 64])
    }))
    .unwrap_err();
    shape(e, "view");
    let e = Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
        set_shape(&mut graph(m).output[0], &[1, 4])
    }))
    .unwrap_err();
    shape(e, "q");
    let e = Policy::from_onnx(edit(Family::Vvn, |m| {
        set_shape(&mut graph(m).input[0], &[1, 6])
    }))
    .unwrap_err();
    shape(e, "state");
    // A weight of the wrong shape (and its data to match, so only the shape is wrong).
    let e = Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
        let t = &mut graph(m).initializer[6];
        t.dims = vec![32, 400];
        t.float_data.truncate(32 * 400);
    }))
    .unwrap_err();
    shape(e, VNPLV_TENSORS_V1[6].name);
    // Weight data that does not fill its shape.
    let e = Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
        graph(m).initializer[0]
            .float_data
            .pop()
            .map(|_| ())
            .unwrap()
    }))
    .unwrap_err();
    shape(e, "conv1.w");
    let unsupported = |e: PolicyError, needle: &str| match e {
        PolicyError::Unsupported(msg) => assert!(msg.contains(needle), "{msg:?} lacks {needle:?}"),
        e => panic!("expected unsupported ({needle}), got {e}"),
    };
    unsupported(
        Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
            graph(m).input[0].name = "image".into()
        }))
        .unwrap_err(),
        "input is named",
    );
    unsupported(
        Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
            graph(m).node[1].op_type = "Sigmoid".into()
        }))
        .unwrap_err(),
        "operators",
    );
    unsupported(
        Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
            for a in &mut graph(m).node[0].attribute {
                if a.name == "strides" {
                    a.ints = vec![1, 1];
                }
            }
        }))
        .unwrap_err(),
        "strides",
    );
    unsupported(
        Policy::from_onnx(edit(Family::VNPLV_V1, |m| {
            for a in &mut graph(m).node[2].attribute {
                if a.name == "pads" {
                    a.ints = vec![1, 1, 1, 1];
                }
            }
        }))
        .unwrap_err(),
        "unpadded",
    );
    unsupported(
        Policy::from_onnx(edit(Family::Vvn, |m| {
            graph(m).node[2].input[0] = "g1".into()
        }))
        .unwrap_err(),
        "previous node",
    );
    unsupported(
        Policy::from_onnx(edit(Family::Vvn, |m| {
            let t = &mut graph(m).initializer[1];
            t.float_data[0] = f32::NAN;
        }))
        .unwrap_err(),
        "NaN",
    );
    let e = Policy::from_onnx(edit(Family::VNPLV_V1, |m| m.graph = None)).unwrap_err();
    assert!(matches!(e, PolicyError::NotOnnx(_)), "{e}");
}

#[test]
fn an_initializer_given_twice_is_refused() {
    // The fixed-size kernel read the first `fc3.b` and tract the last: one accepted policy,
    // two engines choosing different actions (q 99.6 against -0.35).
    let e = Policy::from_onnx(edit(Family::Vvn, |m| {
        let g = graph(m);
        let mut twin = g
            .initializer
            .iter()
            .find(|t| t.name == "fc3.b")
            .unwrap()
            .clone();
        twin.float_data = vec![100.0; 8];
        twin.raw_data.clear();
        g.initializer.push(twin);
    }))
    .unwrap_err();
    assert!(
        matches!(&e, PolicyError::Unsupported(why) if why.contains("\"fc3.b\" is given twice")),
        "{e}"
    );
}

#[test]
fn a_missing_file_says_which() {
    let e = load_policy("/nonexistent/policy.onnx").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/policy.onnx"), "{e}");
    let dir = std::env::temp_dir().join(format!("vnplv-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("p.onnx");
    std::fs::write(&path, onnx(Family::Vvn)).unwrap();
    assert_eq!(load_policy(&path).unwrap().family(), Family::Vvn);
    std::fs::remove_dir_all(&dir).unwrap();
}
