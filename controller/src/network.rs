//! The two Q-network families and their ONNX contract.
//!
//! A policy file is an ONNX model with one input and one output, built from the standard
//! operators `Conv`, `Relu`, `Flatten` and `Gemm` only, so that any exporter can write it and
//! both engines can run it:
//!
//! | family | input name | input shape | output name | output shape |
//! | --- | --- | --- | --- | --- |
//! | VNPLV ([`Family::Vnplv`]) | [`INPUT_VIEW`] `"view"` | `[1, 3, 51, 51]` f32, the [local view](crate::local_view) | [`OUTPUT_Q`] `"q"` | `[1, 8]` f32 |
//! | VVN ([`Family::Vvn`]) | [`INPUT_STATE`] `"state"` | `[1, 4]` f32, [`crate::vvn_input`] | [`OUTPUT_Q`] `"q"` | `[1, 8]` f32 |
//!
//! Output `i` is the Q-value of [`Action::ALL`](crate::interfaces::Action::ALL)`[i]`.
//!
//! **VNPLV** (the default, ~0.57 M multiply-adds): `Conv 8@5×5/2 → Relu → Conv 16@3×3/2 → Relu
//! → Conv 16@3×3/2 → Relu → Flatten → Gemm 64 → Relu → Gemm 8`; every `Conv` has no padding,
//! dilation 1, group 1 and a bias; every `Gemm` has `alpha = beta = 1`, `transA = 0`,
//! `transB = 1` (weights `[out, in]`) and a bias. Spatial sizes 51 → 24 → 11 → 5, so `Flatten`
//! gives 16 × 5 × 5 = 400 values in NCHW order.
//!
//! **VVN**: `Gemm 64 → Relu → Gemm 64 → Relu → Gemm 8` on the four inputs.
//!
//! The initialisers are named as in [`VNPLV_TENSORS`] and [`VVN_TENSORS`]; a weights blob
//! ([`crate::interfaces::weights_file`]) carries the same tensors under the same names and
//! layouts.

/// Q-values a network outputs: one per compass action.
pub const ACTIONS: usize = 8;
/// Input name of a VNPLV policy.
pub const INPUT_VIEW: &str = "view";
/// Input name of a VVN policy.
pub const INPUT_STATE: &str = "state";
/// Output name of every policy.
pub const OUTPUT_Q: &str = "q";
/// Inputs of a VVN network.
pub const VVN_INPUTS: usize = 4;
/// Hidden width of both families' fully connected layers.
pub const HIDDEN: usize = 64;

/// A network family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// The CNN over the local view.
    Vnplv,
    /// The MLP over four coordinates.
    Vvn,
}

impl Family {
    /// The family code of a weights blob.
    pub const fn blob_code(self) -> u32 {
        match self {
            Family::Vnplv => crate::interfaces::weights_file::FAMILY_VNPLV_CONV,
            Family::Vvn => crate::interfaces::weights_file::FAMILY_VVN_MLP,
        }
    }

    /// The input's name.
    pub const fn input_name(self) -> &'static str {
        match self {
            Family::Vnplv => INPUT_VIEW,
            Family::Vvn => INPUT_STATE,
        }
    }

    /// The input's shape.
    pub const fn input_shape(self) -> &'static [usize] {
        match self {
            Family::Vnplv => &[1, 3, 51, 51],
            Family::Vvn => &[1, VVN_INPUTS],
        }
    }

    /// Values of the input.
    pub const fn input_len(self) -> usize {
        match self {
            Family::Vnplv => crate::interfaces::local_view::VIEW_LEN,
            Family::Vvn => VVN_INPUTS,
        }
    }

    /// The named tensors, in graph order.
    pub const fn tensors(self) -> &'static [TensorSpec] {
        match self {
            Family::Vnplv => &VNPLV_TENSORS,
            Family::Vvn => &VVN_TENSORS,
        }
    }
}

/// One convolution of the VNPLV network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvSpec {
    /// Input channels.
    pub in_c: usize,
    /// Output channels.
    pub out_c: usize,
    /// Kernel side.
    pub k: usize,
    /// Stride.
    pub stride: usize,
    /// Input side.
    pub in_side: usize,
}

impl ConvSpec {
    /// Output side of a valid (unpadded) convolution.
    pub const fn out_side(&self) -> usize {
        (self.in_side - self.k) / self.stride + 1
    }

    /// Weights per output channel.
    pub const fn taps(&self) -> usize {
        self.in_c * self.k * self.k
    }
}

/// The first convolution: 3 → 8 channels, 5 × 5, stride 2, 51 → 24.
pub const CONV1: ConvSpec = ConvSpec {
    in_c: 3,
    out_c: 8,
    k: 5,
    stride: 2,
    in_side: 51,
};
/// The second: 8 → 16, 3 × 3, stride 2, 24 → 11.
pub const CONV2: ConvSpec = ConvSpec {
    in_c: 8,
    out_c: 16,
    k: 3,
    stride: 2,
    in_side: CONV1.out_side(),
};
/// The third: 16 → 16, 3 × 3, stride 2, 11 → 5.
pub const CONV3: ConvSpec = ConvSpec {
    in_c: 16,
    out_c: 16,
    k: 3,
    stride: 2,
    in_side: CONV2.out_side(),
};
/// Values after `Flatten`.
pub const FLAT: usize = CONV3.out_c * CONV3.out_side() * CONV3.out_side();

/// A named tensor of a family and its shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TensorSpec {
    /// Initialiser and blob name.
    pub name: &'static str,
    /// Shape, ONNX layout.
    pub dims: &'static [u32],
}

const fn t(name: &'static str, dims: &'static [u32]) -> TensorSpec {
    TensorSpec { name, dims }
}

/// The VNPLV tensors: conv weights `[out, in, k, k]`, Gemm weights `[out, in]`, biases `[out]`.
pub const VNPLV_TENSORS: [TensorSpec; 10] = [
    t("conv1.w", &[8, 3, 5, 5]),
    t("conv1.b", &[8]),
    t("conv2.w", &[16, 8, 3, 3]),
    t("conv2.b", &[16]),
    t("conv3.w", &[16, 16, 3, 3]),
    t("conv3.b", &[16]),
    t("fc1.w", &[64, 400]),
    t("fc1.b", &[64]),
    t("fc2.w", &[8, 64]),
    t("fc2.b", &[8]),
];

/// The VVN tensors.
pub const VVN_TENSORS: [TensorSpec; 6] = [
    t("fc1.w", &[64, 4]),
    t("fc1.b", &[64]),
    t("fc2.w", &[64, 64]),
    t("fc2.b", &[64]),
    t("fc3.w", &[8, 64]),
    t("fc3.b", &[8]),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_and_tensors_agree() {
        assert_eq!(
            (CONV1.out_side(), CONV2.out_side(), CONV3.out_side()),
            (24, 11, 5)
        );
        assert_eq!(FLAT, 400);
        let conv = |c: &ConvSpec| [c.out_c as u32, c.in_c as u32, c.k as u32, c.k as u32];
        assert_eq!(VNPLV_TENSORS[0].dims, conv(&CONV1));
        assert_eq!(VNPLV_TENSORS[2].dims, conv(&CONV2));
        assert_eq!(VNPLV_TENSORS[4].dims, conv(&CONV3));
        assert_eq!(VNPLV_TENSORS[6].dims, [HIDDEN as u32, FLAT as u32]);
        assert_eq!(Family::Vnplv.input_len(), 3 * 51 * 51);
        assert_eq!(
            Family::Vvn.input_shape().iter().product::<usize>(),
            Family::Vvn.input_len()
        );
    }
}
