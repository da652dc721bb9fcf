//! Writes policy files: an ONNX model of either network family from its named tensors.
//!
//! The writer builds tract-onnx's own protobuf types and encodes them with prost, so what it
//! writes is exactly what tract parses. Tests use it to make random-weight policies; the
//! trainer uses it to export what it learnt; [`random_tensors`] gives both a deterministic,
//! He-scaled initialisation.

use std::string::{String, ToString};
use std::vec;
use std::vec::Vec;

use prost::Message;
use tract_onnx::pb;

use crate::network::{CONV1, CONV2, CONV3, Family, META_VIEW, OUTPUT_Q, TensorSpec};

/// Why tensors cannot be written as a policy.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OnnxWriteError {
    /// Not the family's tensor count.
    TensorCount {
        /// Tensors the family has.
        expected: usize,
        /// Tensors given.
        got: usize,
    },
    /// A tensor's data does not fill its shape, or holds a NaN or infinity.
    BadTensor(&'static str),
}

impl core::fmt::Display for OnnxWriteError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TensorCount { expected, got } => {
                write!(f, "policy needs {expected} tensors, got {got}")
            }
            Self::BadTensor(n) => write!(f, "tensor {n} does not fill its shape or is not finite"),
        }
    }
}

impl std::error::Error for OnnxWriteError {}

/// The ONNX bytes of a `family` network with weights `data`, one vector per tensor of
/// [`Family::tensors`] in that order and layout.
pub fn write_onnx(family: Family, data: &[Vec<f32>]) -> Result<Vec<u8>, OnnxWriteError> {
    let specs = family.tensors();
    if data.len() != specs.len() {
        return Err(OnnxWriteError::TensorCount {
            expected: specs.len(),
            got: data.len(),
        });
    }
    let mut initializer = Vec::with_capacity(specs.len());
    for (spec, d) in specs.iter().zip(data) {
        let n: u32 = spec.dims.iter().product();
        if d.len() != n as usize || !d.iter().all(|v| v.is_finite()) {
            return Err(OnnxWriteError::BadTensor(spec.name));
        }
        initializer.push(pb::TensorProto {
            dims: spec.dims.iter().map(|&v| i64::from(v)).collect(),
            data_type: pb::tensor_proto::DataType::Float as i32,
            float_data: d.clone(),
            name: spec.name.to_string(),
            ..Default::default()
        });
    }
    let nodes = match family {
        Family::Vnplv(_) => vec![
            conv("conv1", family.input_name(), "c1", CONV1.k, CONV1.stride),
            relu("r1", "c1"),
            conv("conv2", "r1", "c2", CONV2.k, CONV2.stride),
            relu("r2", "c2"),
            conv("conv3", "r2", "c3", CONV3.k, CONV3.stride),
            relu("r3", "c3"),
            node("Flatten", "flat", &["r3"], "flat", vec![int("axis", 1)]),
            gemm("fc1", "flat", "g1"),
            relu("h1", "g1"),
            gemm("fc2", "h1", OUTPUT_Q),
        ],
        Family::Vvn => vec![
            gemm("fc1", family.input_name(), "g1"),
            relu("h1", "g1"),
            gemm("fc2", "h1", "g2"),
            relu("h2", "g2"),
            gemm("fc3", "h2", OUTPUT_Q),
        ],
    };
    let shape: Vec<i64> = family.input_shape().iter().map(|&v| v as i64).collect();
    let model = pb::ModelProto {
        ir_version: 7,
        opset_import: vec![pb::OperatorSetIdProto {
            domain: String::new(),
            version: 13,
        }],
        producer_name: "vnplv".to_string(),
        producer_version: env!("CARGO_PKG_VERSION").to_string(),
        // The contract v2 names its view; VVN's input has no layout.
        metadata_props: family
            .view_layout()
            .map(|l| pb::StringStringEntryProto {
                key: META_VIEW.to_string(),
                value: l.name().to_string(),
            })
            .into_iter()
            .collect(),
        graph: Some(pb::GraphProto {
            node: nodes,
            name: family.name().to_string(),
            initializer,
            input: vec![value_info(family.input_name(), &shape)],
            output: vec![value_info(OUTPUT_Q, &[1, crate::network::ACTIONS as i64])],
            ..Default::default()
        }),
        ..Default::default()
    };
    Ok(model.encode_to_vec())
}

/// Deterministic random weights for `family`: uniform in ±√(6 / fan-in) (He), biases 0.01,
/// from a SplitMix64 stream seeded with `seed`.
pub fn random_tensors(family: Family, seed: u64) -> Vec<Vec<f32>> {
    let mut state = seed;
    family
        .tensors()
        .iter()
        .map(|spec: &TensorSpec| {
            let n: u32 = spec.dims.iter().product();
            if spec.dims.len() == 1 {
                return vec![0.01; n as usize];
            }
            let fan_in: u32 = spec.dims[1..].iter().product();
            let bound = (6.0 / f64::from(fan_in)).sqrt();
            (0..n)
                .map(|_| ((unit(&mut state) * 2.0 - 1.0) * bound) as f32)
                .collect()
        })
        .collect()
}

/// SplitMix64, as a uniform f64 in [0, 1).
pub(crate) fn unit(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

fn value_info(name: &str, dims: &[i64]) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{Dimension, dimension};
    pb::ValueInfoProto {
        name: name.to_string(),
        r#type: Some(pb::TypeProto {
            denotation: String::new(),
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto {
                    dim: dims
                        .iter()
                        .map(|&d| Dimension {
                            denotation: String::new(),
                            value: Some(dimension::Value::DimValue(d)),
                        })
                        .collect(),
                }),
            })),
        }),
        doc_string: String::new(),
    }
}

fn node(
    op: &str,
    name: &str,
    inputs: &[&str],
    output: &str,
    attribute: Vec<pb::AttributeProto>,
) -> pb::NodeProto {
    pb::NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.to_string()],
        name: name.to_string(),
        op_type: op.to_string(),
        attribute,
        ..Default::default()
    }
}

fn int(name: &str, i: i64) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.to_string(),
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        i,
        ..Default::default()
    }
}

fn ints(name: &str, v: &[i64]) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.to_string(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: v.to_vec(),
        ..Default::default()
    }
}

fn float(name: &str, f: f32) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.to_string(),
        r#type: pb::attribute_proto::AttributeType::Float as i32,
        f,
        ..Default::default()
    }
}

fn conv(layer: &str, input: &str, output: &str, k: usize, stride: usize) -> pb::NodeProto {
    let (k, s) = (k as i64, stride as i64);
    let (w, b) = (std::format!("{layer}.w"), std::format!("{layer}.b"));
    node(
        "Conv",
        layer,
        &[input, &w, &b],
        output,
        vec![
            ints("kernel_shape", &[k, k]),
            ints("strides", &[s, s]),
            ints("pads", &[0, 0, 0, 0]),
            ints("dilations", &[1, 1]),
            int("group", 1),
        ],
    )
}

fn gemm(layer: &str, input: &str, output: &str) -> pb::NodeProto {
    let (w, b) = (std::format!("{layer}.w"), std::format!("{layer}.b"));
    node(
        "Gemm",
        layer,
        &[input, &w, &b],
        output,
        vec![
            float("alpha", 1.0),
            float("beta", 1.0),
            int("transA", 0),
            int("transB", 1),
        ],
    )
}

fn relu(output: &str, input: &str) -> pb::NodeProto {
    node("Relu", output, &[input], output, vec![])
}
