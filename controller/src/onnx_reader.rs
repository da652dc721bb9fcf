//! Reads a policy file: checks that an ONNX model is exactly one of the two network families
//! of [`crate::network`], under the contract it names (v1, or v2 with its view layout), and
//! takes its weights out, for the fixed-size kernel.
//!
//! The check is structural (the operator sequence, how nodes chain, every attribute, every
//! shape) so that a model which merely looks similar is refused at load with a message saying
//! what differs, instead of computing something else on the vessel. `Gemm` weights stored
//! untransposed (`transB = 0`, `[in, out]`) are accepted and transposed.

use std::vec::Vec;
use std::{format, vec};

use prost::Message;
use tract_onnx::pb;

use crate::interfaces::local_view::{BASE_CHANNELS, ViewLayout};
use crate::network::{CONV2, CONV3, ConvSpec, Family, META_VIEW, OUTPUT_Q, conv1_of};
use crate::policy::PolicyError;

/// A policy's family and its tensors, in [`Family::tensors`] order and layout.
#[derive(Debug, Clone, PartialEq)]
pub struct OnnxWeights {
    /// The family.
    pub family: Family,
    /// One vector per tensor.
    pub tensors: Vec<Vec<f32>>,
}

/// Parses and checks ONNX bytes.
pub fn read_onnx(bytes: &[u8]) -> Result<OnnxWeights, PolicyError> {
    let model = pb::ModelProto::decode(bytes)
        .map_err(|e| PolicyError::NotOnnx(format!("protobuf does not decode: {e}")))?;
    let graph = model
        .graph
        .as_ref()
        .ok_or_else(|| PolicyError::NotOnnx("model has no graph".into()))?;
    if graph.node.is_empty() {
        return Err(PolicyError::NotOnnx("graph has no nodes".into()));
    }
    // A name given twice means two sets of weights: tract keeps the last (a map), the lookup
    // below the first, and the two engines of one accepted policy disagreed.
    let mut names: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(PolicyError::Unsupported(format!(
            "initializer {:?} is given twice",
            w[0]
        )));
    }
    let init = |name: &str| graph.initializer.iter().find(|t| t.name == name);
    let inputs: Vec<&pb::ValueInfoProto> = graph
        .input
        .iter()
        .filter(|v| init(&v.name).is_none())
        .collect();
    let [input] = inputs.as_slice() else {
        return Err(PolicyError::Unsupported(format!(
            "graph has {} inputs, a policy has one",
            inputs.len()
        )));
    };
    let family = match input.name.as_str() {
        n if n == Family::VNPLV_V1.input_name() => Family::Vnplv(view_layout(&model, input)?),
        n if n == Family::Vvn.input_name() => Family::Vvn,
        n => {
            return Err(PolicyError::Unsupported(format!(
                "input is named {n:?}; a policy's input is \"view\" (VNPLV) or \"state\" (VVN)"
            )));
        }
    };
    let want: Vec<i64> = family.input_shape().iter().map(|&v| v as i64).collect();
    check_value(input, &want)?;
    let [output] = graph.output.as_slice() else {
        return Err(PolicyError::Unsupported(format!(
            "graph has {} outputs, a policy has one",
            graph.output.len()
        )));
    };
    if output.name != OUTPUT_Q {
        return Err(PolicyError::Unsupported(format!(
            "output is named {:?}, expected \"q\"",
            output.name
        )));
    }
    check_value(output, &[1, crate::network::ACTIONS as i64])?;

    let ops: &[&str] = match family {
        Family::Vnplv(_) => &[
            "Conv", "Relu", "Conv", "Relu", "Conv", "Relu", "Flatten", "Gemm", "Relu", "Gemm",
        ],
        Family::Vvn => &["Gemm", "Relu", "Gemm", "Relu", "Gemm"],
    };
    let got: Vec<&str> = graph.node.iter().map(|n| n.op_type.as_str()).collect();
    if got != ops {
        return Err(PolicyError::Unsupported(format!(
            "operators {got:?}, the {family:?} family is {ops:?}"
        )));
    }
    let mut specs = family.tensors().iter();
    let mut tensors = Vec::new();
    let mut flowing = input.name.clone();
    let convs = [
        conv1_of(family.view_layout().unwrap_or_default()),
        CONV2,
        CONV3,
    ];
    let mut conv_i = 0;
    for n in &graph.node {
        if !n.domain.is_empty() && n.domain != "ai.onnx" {
            return Err(PolicyError::Unsupported(format!(
                "node {:?} is in domain {:?}",
                n.name, n.domain
            )));
        }
        if n.input.first() != Some(&flowing) || n.output.len() != 1 {
            return Err(PolicyError::Unsupported(format!(
                "node {:?} does not take the previous node's output",
                n.name
            )));
        }
        let params = match n.op_type.as_str() {
            "Relu" => 1,
            "Flatten" => {
                if attr_int(n, "axis").unwrap_or(1) != 1 {
                    return Err(unsupported(n, "Flatten axis must be 1"));
                }
                1
            }
            _ => 3,
        };
        if n.input.len() != params {
            return Err(unsupported(n, "has the wrong number of inputs"));
        }
        if n.op_type == "Conv" {
            let c = convs
                .get(conv_i)
                .copied()
                .ok_or_else(|| unsupported(n, "extra Conv"))?;
            conv_i += 1;
            check_conv(n, &c)?;
        }
        let mut trans_b = true;
        if n.op_type == "Gemm" {
            trans_b = check_gemm(n)?;
        }
        for (k, name) in n.input.iter().enumerate().skip(1) {
            let spec = specs
                .next()
                .ok_or_else(|| unsupported(n, "has more weights than the family"))?;
            let t = init(name).ok_or_else(|| {
                PolicyError::Unsupported(format!(
                    "weight {name:?} of node {:?} is not an initializer",
                    n.name
                ))
            })?;
            let want: Vec<i64> = spec.dims.iter().map(|&d| i64::from(d)).collect();
            let transposed = n.op_type == "Gemm" && k == 1 && !trans_b;
            let want_stored = if transposed {
                vec![want[1], want[0]]
            } else {
                want.clone()
            };
            if t.dims != want_stored {
                return Err(PolicyError::Shape {
                    tensor: name.clone(),
                    expected: want_stored,
                    got: t.dims.clone(),
                });
            }
            let mut data = floats(t)?;
            if transposed {
                let (rows, cols) = (want[1] as usize, want[0] as usize);
                data = (0..cols)
                    .flat_map(|o| (0..rows).map(move |i| (i, o)))
                    .map(|(i, o)| data[i * cols + o])
                    .collect();
            }
            tensors.push(data);
        }
        flowing = n.output[0].clone();
    }
    if flowing != OUTPUT_Q {
        return Err(PolicyError::Unsupported(
            "the last node does not write \"q\"".into(),
        ));
    }
    if tensors.len() != family.tensors().len() {
        return Err(PolicyError::Unsupported("weights are missing".into()));
    }
    Ok(OnnxWeights { family, tensors })
}

/// The view layout a VNPLV model names in its metadata ([`META_VIEW`]): the v2 contract; none
/// named is the v1 contract, the snapshot view of three channels.
fn view_layout(
    model: &pb::ModelProto,
    input: &pb::ValueInfoProto,
) -> Result<ViewLayout, PolicyError> {
    let named: Vec<&str> = model
        .metadata_props
        .iter()
        .filter(|p| p.key == META_VIEW)
        .map(|p| p.value.as_str())
        .collect();
    let channels = input_dims(input).and_then(|d| d.get(1).copied());
    match named.as_slice() {
        [] => match channels {
            Some(c) if c != BASE_CHANNELS as i64 => Err(PolicyError::Unsupported(format!(
                "its view has {c} channels but names no layout ({META_VIEW}): a contract v1 policy reads the {BASE_CHANNELS}-channel view, a v2 policy names its layout; this reader runs v1 and v2"
            ))),
            _ => Ok(ViewLayout::SNAPSHOT),
        },
        [name] => ViewLayout::parse(name).ok_or_else(|| {
            PolicyError::Unsupported(format!(
                "its view layout {name:?} is not one of local view v2's (snapshot, next, swept, zone, or several joined by +); this reader runs contract v1 and v2"
            ))
        }),
        _ => Err(PolicyError::Unsupported(format!(
            "{META_VIEW} is given {} times",
            named.len()
        ))),
    }
}

/// The dimensions of a value's tensor type, where they are all fixed.
fn input_dims(v: &pb::ValueInfoProto) -> Option<Vec<i64>> {
    use pb::tensor_shape_proto::dimension::Value;
    use pb::type_proto::Value as TypeValue;
    let Some(TypeValue::TensorType(t)) = v.r#type.as_ref()?.value.as_ref() else {
        return None;
    };
    t.shape
        .as_ref()?
        .dim
        .iter()
        .map(|d| match d.value {
            Some(Value::DimValue(n)) => Some(n),
            _ => None,
        })
        .collect()
}

fn unsupported(n: &pb::NodeProto, what: &str) -> PolicyError {
    PolicyError::Unsupported(format!("{} node {:?} {what}", n.op_type, n.name))
}

fn attr<'a>(n: &'a pb::NodeProto, name: &str) -> Option<&'a pb::AttributeProto> {
    n.attribute.iter().find(|a| a.name == name)
}

fn attr_int(n: &pb::NodeProto, name: &str) -> Option<i64> {
    attr(n, name).map(|a| a.i)
}

fn attr_ints(n: &pb::NodeProto, name: &str) -> Option<Vec<i64>> {
    attr(n, name).map(|a| a.ints.clone())
}

fn check_conv(n: &pb::NodeProto, c: &ConvSpec) -> Result<(), PolicyError> {
    let (k, s) = (c.k as i64, c.stride as i64);
    let ok = |name: &str, want: &[i64]| attr_ints(n, name).is_none_or(|v| v == want);
    if attr_ints(n, "strides").as_deref() != Some(&[s, s][..]) {
        return Err(unsupported(n, &format!("must have strides [{s}, {s}]")));
    }
    if !ok("kernel_shape", &[k, k]) || !ok("pads", &[0, 0, 0, 0]) || !ok("dilations", &[1, 1]) {
        return Err(unsupported(
            n,
            &format!("must be {k}×{k}, unpadded, dilation 1"),
        ));
    }
    if attr_int(n, "group").is_some_and(|g| g != 1) {
        return Err(unsupported(n, "must have group 1"));
    }
    if attr(n, "auto_pad").is_some_and(|a| !a.s.is_empty() && a.s != b"NOTSET" && a.s != b"VALID") {
        return Err(unsupported(n, "must not pad"));
    }
    Ok(())
}

/// Checks a Gemm's attributes; returns `transB`.
fn check_gemm(n: &pb::NodeProto) -> Result<bool, PolicyError> {
    let f = |name: &str| attr(n, name).map_or(1.0, |a| a.f);
    if f("alpha") != 1.0 || f("beta") != 1.0 || attr_int(n, "transA").unwrap_or(0) != 0 {
        return Err(unsupported(n, "must have alpha 1, beta 1, transA 0"));
    }
    Ok(attr_int(n, "transB").unwrap_or(0) != 0)
}

fn check_value(v: &pb::ValueInfoProto, want: &[i64]) -> Result<(), PolicyError> {
    use pb::tensor_shape_proto::dimension::Value;
    let Some(pb::type_proto::Value::TensorType(t)) =
        v.r#type.as_ref().and_then(|t| t.value.as_ref())
    else {
        return Err(PolicyError::Unsupported(format!(
            "{:?} is not a tensor",
            v.name
        )));
    };
    if t.elem_type != pb::tensor_proto::DataType::Float as i32 {
        return Err(PolicyError::Unsupported(format!("{:?} is not f32", v.name)));
    }
    let got: Vec<i64> = t
        .shape
        .as_ref()
        .map(|s| {
            s.dim
                .iter()
                .map(|d| match d.value {
                    Some(Value::DimValue(x)) => x,
                    // A symbolic batch is run as batch 1.
                    Some(Value::DimParam(_)) | None => -1,
                })
                .collect()
        })
        .unwrap_or_default();
    let fits = got.len() == want.len()
        && got
            .iter()
            .zip(want)
            .enumerate()
            .all(|(i, (&g, &w))| g == w || (i == 0 && g == -1));
    if !fits {
        return Err(PolicyError::Shape {
            tensor: v.name.clone(),
            expected: want.to_vec(),
            got,
        });
    }
    Ok(())
}

fn floats(t: &pb::TensorProto) -> Result<Vec<f32>, PolicyError> {
    if t.data_type != pb::tensor_proto::DataType::Float as i32 {
        return Err(PolicyError::Unsupported(format!(
            "weight {:?} is not f32",
            t.name
        )));
    }
    if t.data_location == Some(pb::tensor_proto::DataLocation::External as i32) {
        return Err(PolicyError::Unsupported(format!(
            "weight {:?} is stored outside the file",
            t.name
        )));
    }
    let n: i64 = t.dims.iter().product();
    let data: Vec<f32> = if !t.raw_data.is_empty() {
        t.raw_data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    } else {
        t.float_data.clone()
    };
    if data.len() as i64 != n || (!t.raw_data.is_empty() && !t.raw_data.len().is_multiple_of(4)) {
        return Err(PolicyError::Shape {
            tensor: t.name.clone(),
            expected: t.dims.clone(),
            got: vec![data.len() as i64],
        });
    }
    if !data.iter().all(|v| v.is_finite()) {
        return Err(PolicyError::Unsupported(format!(
            "weight {:?} holds a NaN or infinity",
            t.name
        )));
    }
    Ok(data)
}
