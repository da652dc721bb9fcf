//! The fixed-size kernel of the VVN network (see [`crate::network`]): three dense layers over
//! four normalised coordinates, small enough that plain loops are all it needs.

use crate::interfaces::WeightsFile;
use crate::network::{ACTIONS, Family, HIDDEN, VVN_INPUTS, VVN_TENSORS};
use crate::static_net::{WeightsError, tensor};

/// The VVN Q-network, weights in fixed-size arrays.
#[derive(Debug, Clone)]
pub struct MlpQNet {
    /// Rows of `[out]` per input, for each layer.
    w1: [[f32; HIDDEN]; VVN_INPUTS],
    b1: [f32; HIDDEN],
    w2: [[f32; HIDDEN]; HIDDEN],
    b2: [f32; HIDDEN],
    w3: [[f32; ACTIONS]; HIDDEN],
    b3: [f32; ACTIONS],
}

impl MlpQNet {
    /// A network of zeros, to be loaded in place.
    pub const fn zeroed() -> Self {
        Self {
            w1: [[0.0; HIDDEN]; VVN_INPUTS],
            b1: [0.0; HIDDEN],
            w2: [[0.0; HIDDEN]; HIDDEN],
            b2: [0.0; HIDDEN],
            w3: [[0.0; ACTIONS]; HIDDEN],
            b3: [0.0; ACTIONS],
        }
    }

    /// Loads the tensors of a VVN weights blob. On error the network is left unchanged.
    pub fn load(&mut self, file: &WeightsFile<'_>) -> Result<(), WeightsError> {
        if file.family() != Family::Vvn.blob_code() {
            return Err(WeightsError::Family {
                expected: Family::Vvn.blob_code(),
                got: file.family(),
            });
        }
        let get = |i: usize| tensor(file, &VVN_TENSORS[i]).map(|t| t.values());
        let (w1, b1, w2, b2, w3, b3) = (get(0)?, get(1)?, get(2)?, get(3)?, get(4)?, get(5)?);
        transpose_into(&mut self.w1, w1);
        fill(&mut self.b1, b1);
        transpose_into(&mut self.w2, w2);
        fill(&mut self.b2, b2);
        transpose_into(&mut self.w3, w3);
        fill(&mut self.b3, b3);
        Ok(())
    }

    /// The eight Q-values of a VVN input.
    pub fn forward(&self, x: &[f32; VVN_INPUTS], q: &mut [f32; ACTIONS]) {
        let h1 = dense(&self.w1, &self.b1, x);
        let h2 = dense(&self.w2, &self.b2, &h1.map(relu));
        *q = dense(&self.w3, &self.b3, &h2.map(relu));
    }
}

impl Default for MlpQNet {
    fn default() -> Self {
        Self::zeroed()
    }
}

fn relu(v: f32) -> f32 {
    if v > 0.0 { v } else { 0.0 }
}

fn dense<const I: usize, const O: usize>(
    w: &[[f32; O]; I],
    b: &[f32; O],
    x: &[f32; I],
) -> [f32; O] {
    let mut acc = *b;
    for (row, &v) in w.iter().zip(x) {
        for (a, &wi) in acc.iter_mut().zip(row) {
            *a += v * wi;
        }
    }
    acc
}

/// ONNX Gemm weights `[out][in]` into rows of `[out]` per input.
fn transpose_into<const I: usize, const O: usize>(
    dst: &mut [[f32; O]; I],
    mut src: impl Iterator<Item = f32>,
) {
    for o in 0..O {
        for row in dst.iter_mut() {
            row[o] = src.next().unwrap_or(0.0);
        }
    }
}

fn fill<const N: usize>(dst: &mut [f32; N], mut src: impl Iterator<Item = f32>) {
    for d in dst {
        *d = src.next().unwrap_or(0.0);
    }
}
