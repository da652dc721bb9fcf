//! Policy files: load an ONNX policy once, refuse anything that is not exactly one of the two
//! network families, and hand out both engines over the same weights.

use std::boxed::Box;
use std::path::{Path, PathBuf};
use std::string::String;
use std::vec;
use std::vec::Vec;

use crate::interfaces::weights_file::{TensorRef, encode, encoded_len};
use crate::network::Family;
use crate::onnx_reader::read_onnx;
use crate::static_net::{StaticQNet, WeightsError};
use crate::tract_engine::TractEngine;

/// Why a policy cannot be used.
#[derive(Debug)]
pub enum PolicyError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The bytes are not an ONNX model (protobuf does not decode, or there is no graph).
    NotOnnx(String),
    /// A valid ONNX model, but not one of the two policy families.
    Unsupported(String),
    /// A tensor, input or output has the wrong shape.
    Shape {
        /// Its name.
        tensor: String,
        /// The shape the contract needs.
        expected: Vec<i64>,
        /// The shape the file has.
        got: Vec<i64>,
    },
    /// tract refused the model.
    Tract(String),
    /// The weights did not convert to the fixed-size kernel.
    Weights(WeightsError),
}

impl core::fmt::Display for PolicyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Io { path, source } => {
                write!(f, "cannot read policy {}: {source}", path.display())
            }
            Self::NotOnnx(why) => write!(f, "policy is not an ONNX model: {why}"),
            Self::Unsupported(why) => write!(f, "policy is not a vnplv network: {why}"),
            Self::Shape {
                tensor,
                expected,
                got,
            } => write!(
                f,
                "policy tensor {tensor:?} has shape {got:?}, expected {expected:?}"
            ),
            Self::Tract(why) => write!(f, "tract cannot run the policy: {why}"),
            Self::Weights(e) => write!(f, "policy weights: {e}"),
        }
    }
}

// The message already carries the cause (`Display` above); a `source` as well printed it twice
// in an error chain ("cannot read policy p: No such file …: No such file …").
impl std::error::Error for PolicyError {}

/// A checked policy: its ONNX, its family and the same weights as a blob.
#[derive(Debug, Clone)]
pub struct Policy {
    family: Family,
    onnx: Vec<u8>,
    blob: Vec<u8>,
}

/// Reads and checks a policy file.
pub fn load_policy(path: impl AsRef<Path>) -> Result<Policy, PolicyError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| PolicyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Policy::from_onnx(bytes)
}

impl Policy {
    /// Checks ONNX bytes: the structure against the family (see [`crate::onnx_reader`]), then
    /// tract's own parse and type check, so both engines are known to load.
    pub fn from_onnx(onnx: Vec<u8>) -> Result<Self, PolicyError> {
        let w = read_onnx(&onnx)?;
        TractEngine::from_onnx(&onnx, w.family)?;
        let refs: Vec<TensorRef<'_>> = w
            .family
            .tensors()
            .iter()
            .zip(&w.tensors)
            .map(|(s, d)| TensorRef {
                name: s.name,
                dims: s.dims,
                data: d,
            })
            .collect();
        let len = encoded_len(&refs).map_err(|_| PolicyError::Unsupported("bad tensors".into()))?;
        let mut blob = vec![0u8; len];
        encode(
            w.family.blob_code(),
            w.family.blob_parameter(),
            &refs,
            &mut blob,
        )
        .map_err(|_| PolicyError::Unsupported("bad tensors".into()))?;
        StaticQNet::from_blob(&blob).map_err(PolicyError::Weights)?;
        Ok(Self {
            family: w.family,
            onnx,
            blob,
        })
    }

    /// The family.
    pub fn family(&self) -> Family {
        self.family
    }

    /// The ONNX bytes.
    pub fn onnx(&self) -> &[u8] {
        &self.onnx
    }

    /// The weights as a blob for a target without std ([`crate::interfaces::weights_file`]).
    pub fn weights_blob(&self) -> &[u8] {
        &self.blob
    }

    /// The fixed-size kernel, boxed (it is ~160 KiB).
    pub fn static_engine(&self) -> Result<Box<StaticQNet>, PolicyError> {
        StaticQNet::from_blob(&self.blob)
            .map(Box::new)
            .map_err(PolicyError::Weights)
    }

    /// The tract reference engine.
    pub fn tract_engine(&self) -> Result<TractEngine, PolicyError> {
        TractEngine::from_onnx(&self.onnx, self.family)
    }
}
