//! Export: the online network's weights as `policy.onnx`, written only after tract (the
//! controller's reference engine) and the fixed-size engine both reproduce burn's Q-values.

use std::path::Path;

use burn::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use vnplv_controller::interfaces::weights_file::{TensorRef, encode, encoded_len};
use vnplv_controller::network::{ACTIONS, Family};
use vnplv_controller::onnx_writer::write_onnx;
use vnplv_controller::{Policy, QEngine, StaticQNet};

use crate::qnet::QNetwork;

/// Why a network was not exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The ONNX writer refused the tensors.
    #[error("the ONNX writer refused the weights: {0}")]
    Write(String),
    /// The controller refused the ONNX it was given.
    #[error("the controller refused the exported policy: {0}")]
    Load(String),
    /// An engine disagreed with burn.
    #[error(
        "{engine} disagrees with burn on input {input}: max |ΔQ| {delta:e} (relative), argmax {argmax_equal}"
    )]
    Disagree {
        /// Which engine.
        engine: &'static str,
        /// Which input.
        input: usize,
        /// The relative difference.
        delta: f32,
        /// Whether the argmax agreed.
        argmax_equal: bool,
    },
    /// Writing the file failed.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: String,
        /// Why (not named `source`: as the error's source, `{e:#}` printed it twice).
        err: std::io::Error,
    },
}

/// The fixed-size engine over `tensors` (the actor's copy of the online network).
pub fn static_engine(family: Family, tensors: &[Vec<f32>]) -> Result<Box<StaticQNet>, ExportError> {
    let refs: Vec<TensorRef<'_>> = family
        .tensors()
        .iter()
        .zip(tensors)
        .map(|(s, d)| TensorRef {
            name: s.name,
            dims: s.dims,
            data: d,
        })
        .collect();
    let len = encoded_len(&refs).map_err(|e| ExportError::Write(format!("{e:?}")))?;
    let mut blob = vec![0u8; len];
    encode(
        family.blob_code(),
        family.blob_parameter(),
        &refs,
        &mut blob,
    )
    .map_err(|e| ExportError::Write(format!("{e:?}")))?;
    StaticQNet::from_blob(&blob)
        .map(Box::new)
        .map_err(|e| ExportError::Load(e.to_string()))
}

/// Largest relative difference of two Q rows (infinite if burn's row is not finite: `max`
/// would pass over a NaN), and whether their argmax agrees.
fn compare(a: &[f32; ACTIONS], b: &[f32]) -> (f32, bool) {
    if !a.iter().all(|v| v.is_finite()) {
        return (f32::INFINITY, false);
    }
    let scale = a.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
    let delta = a
        .iter()
        .zip(b)
        .fold(0.0f32, |m, (x, y)| m.max((x - y).abs() / scale));
    let argmax = |q: &[f32]| (0..ACTIONS).fold(0, |best, i| if q[i] > q[best] { i } else { best });
    (delta, argmax(a) == argmax(b))
}

/// Agreement of a check, for the report.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Agreement {
    /// Inputs compared.
    pub inputs: usize,
    /// Largest relative |ΔQ| of tract against burn.
    pub tract_max_rel: f32,
    /// Largest relative |ΔQ| of the fixed-size engine against burn.
    pub static_max_rel: f32,
}

/// Random inputs of `family`, with the views' binary channels (a third set) mixed with
/// `real` ones (views the actor saw).
pub fn check_inputs(family: Family, real: &[Vec<f32>], count: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut out: Vec<Vec<f32>> = real.iter().take(count / 2).cloned().collect();
    while out.len() < count {
        out.push(
            (0..family.input_len())
                .map(|_| match family {
                    Family::Vnplv(_) => f32::from(u8::from(rng.random_bool(0.3))),
                    Family::Vvn => rng.random_range(-1.0..1.0),
                })
                .collect(),
        );
    }
    out
}

/// Checks `net` through ONNX in both controller engines on `inputs` and returns the ONNX
/// bytes; `tolerance` is the largest relative |ΔQ| accepted.
pub fn export_checked<M: QNetwork>(
    net: &M,
    inputs: &[Vec<f32>],
    device: &Device,
    tolerance: f32,
) -> Result<(Vec<u8>, Agreement), ExportError> {
    let family = net.family();
    let onnx = write_onnx(family, &net.tensors()).map_err(|e| ExportError::Write(e.to_string()))?;
    let policy = Policy::from_onnx(onnx.clone()).map_err(|e| ExportError::Load(e.to_string()))?;
    let mut tract = policy
        .tract_engine()
        .map_err(|e| ExportError::Load(e.to_string()))?;
    let mut fixed = policy
        .static_engine()
        .map_err(|e| ExportError::Load(e.to_string()))?;
    let n = family.input_len();
    let mut agreement = Agreement {
        inputs: inputs.len(),
        tract_max_rel: 0.0,
        static_max_rel: 0.0,
    };
    for (chunk_no, chunk) in inputs.chunks(256).enumerate() {
        let flat: Vec<f32> = chunk.iter().flatten().copied().collect();
        let x = Tensor::<2>::from_data(TensorData::new(flat, [chunk.len(), n]), device);
        let burn_q = net
            .forward(x)
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .map_err(|e| ExportError::Load(format!("{e:?}")))?;
        for (k, input) in chunk.iter().enumerate() {
            let row = &burn_q[k * ACTIONS..(k + 1) * ACTIONS];
            let index = chunk_no * 256 + k;
            for (engine, which) in [("tract", 0), ("the fixed-size engine", 1)] {
                let mut q = [0.0; ACTIONS];
                let ok = if which == 0 {
                    tract.q_values(input, &mut q)
                } else {
                    fixed.q_values(input, &mut q)
                };
                ok.map_err(|e| ExportError::Load(e.to_string()))?;
                let (delta, argmax_equal) = compare(&q, row);
                // Near-ties may flip the argmax by rounding alone; the value check bounds it.
                let tie = {
                    let mut s = *row.first_chunk::<ACTIONS>().unwrap_or(&[0.0; ACTIONS]);
                    s.sort_by(|a, b| b.total_cmp(a));
                    (s[0] - s[1]).abs() <= tolerance * s[0].abs().max(1e-3)
                };
                if delta > tolerance || (!argmax_equal && !tie) {
                    return Err(ExportError::Disagree {
                        engine,
                        input: index,
                        delta,
                        argmax_equal,
                    });
                }
                if which == 0 {
                    agreement.tract_max_rel = agreement.tract_max_rel.max(delta);
                } else {
                    agreement.static_max_rel = agreement.static_max_rel.max(delta);
                }
            }
        }
    }
    Ok((onnx, agreement))
}

/// Writes `bytes` to `path` through a temporary file, so a crash never leaves half a policy.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    let io = |err| ExportError::Io {
        path: path.display().to_string(),
        err,
    };
    let tmp = path.with_extension("tmp");
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            std::io::Write::write_all(&mut f, bytes)?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        // Best effort: what is left is a stray .tmp beside the run's files.
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_in_burns_row_fails_the_comparison() {
        // `f32::max` passes over a NaN: the row compared as agreeing to 0.
        let mut burn = [1.0f32; ACTIONS];
        burn[3] = f32::NAN;
        let (delta, same_argmax) = compare(&burn, &[1.0; ACTIONS]);
        assert!(delta.is_infinite() && !same_argmax);
        let (delta, same_argmax) = compare(&[1.0; ACTIONS], &[1.0; ACTIONS]);
        assert!(delta == 0.0 && same_argmax);
    }
}
