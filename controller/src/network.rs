//! The two Q-network families and their ONNX contract.
//!
//! A policy file is an ONNX model with one input and one output, built from the standard
//! operators `Conv`, `Relu`, `Flatten` and `Gemm` only, so that any exporter can write it and
//! both engines can run it:
//!
//! | family | input name | input shape | output name | output shape |
//! | --- | --- | --- | --- | --- |
//! | VNPLV ([`Family::Vnplv`]) | [`INPUT_VIEW`] `"view"` | `[1, C, 51, 51]` f32, the [local view](crate::local_view) of `C` channels | [`OUTPUT_Q`] `"q"` | `[1, 8]` f32 |
//! | VVN ([`Family::Vvn`]) | [`INPUT_STATE`] `"state"` | `[1, 4]` f32, [`crate::vvn_input`] | [`OUTPUT_Q`] `"q"` | `[1, 8]` f32 |
//!
//! Output `i` is the Q-value of [`Action::ALL`](crate::interfaces::Action::ALL)`[i]`.
//!
//! # Contract versions
//!
//! | contract | VNPLV input | how a file says so |
//! | --- | --- | --- |
//! | v1 | local view v1: `C = 3` (land, obstacles, goal) | no `vnplv.view` metadata |
//! | v2 | local view v2: the base channels and the motion channels of a [`ViewLayout`], `C` = [`ViewLayout::channels`] | model metadata (`metadata_props`) key [`META_VIEW`] `"vnplv.view"` = [`ViewLayout::name`], e.g. `"zone"` |
//!
//! A reader runs each policy under the contract it names: a v1 file is the v2 layout
//! `"snapshot"`. A file naming a layout this reader does not know, or whose input's channels
//! are not its layout's, is refused with both. VVN's input is the same in both.
//!
//! **VNPLV** (~0.57 M multiply-adds for 3 channels, 0.12 M more a motion channel): `Conv 8@5×5/2 → Relu → Conv 16@3×3/2 → Relu
//! → Conv 16@3×3/2 → Relu → Flatten → Gemm 64 → Relu → Gemm 8`; every `Conv` has no padding,
//! dilation 1, group 1 and a bias; every `Gemm` has `alpha = beta = 1`, `transA = 0`,
//! `transB = 1` (weights `[out, in]`) and a bias. Spatial sizes 51 → 24 → 11 → 5, so `Flatten`
//! gives 16 × 5 × 5 = 400 values in NCHW order.
//!
//! **VVN**: `Gemm 64 → Relu → Gemm 64 → Relu → Gemm 8` on the four inputs.
//!
//! The initialisers are named as in [`VNPLV_TENSORS_V1`] (a view of `C` channels:
//! [`Family::tensors`]) and [`VVN_TENSORS`]; a weights blob ([`crate::interfaces::weights_file`])
//! carries the same tensors under the same names and layouts.

use crate::interfaces::local_view::{BASE_CHANNELS, MAX_CHANNELS, VIEW_SIZE, ViewLayout};

/// Q-values a network outputs: one per compass action.
pub const ACTIONS: usize = 8;
/// Input name of a VNPLV policy.
pub const INPUT_VIEW: &str = "view";
/// Input name of a VVN policy.
pub const INPUT_STATE: &str = "state";
/// Output name of every policy.
pub const OUTPUT_Q: &str = "q";
/// Model metadata key naming a v2 policy's view layout.
pub const META_VIEW: &str = "vnplv.view";
/// Inputs of a VVN network.
pub const VVN_INPUTS: usize = 4;
/// Hidden width of both families' fully connected layers.
pub const HIDDEN: usize = 64;

/// A network family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// The CNN over the local view of a layout.
    Vnplv(ViewLayout),
    /// The MLP over four coordinates.
    Vvn,
}

impl Family {
    /// The family code of a weights blob.
    pub const fn blob_code(self) -> u32 {
        match self {
            Family::Vnplv(_) => crate::interfaces::weights_file::FAMILY_VNPLV_CONV,
            Family::Vvn => crate::interfaces::weights_file::FAMILY_VVN_MLP,
        }
    }

    /// The blob's family parameter: a VNPLV network's view layout bits, 0 for VVN.
    pub const fn blob_parameter(self) -> u32 {
        match self {
            Family::Vnplv(layout) => layout.bits() as u32,
            Family::Vvn => 0,
        }
    }

    /// The family of a weights blob's family code and parameter, `None` for codes and
    /// parameters that name none.
    pub const fn from_blob(code: u32, parameter: u32) -> Option<Family> {
        use crate::interfaces::weights_file::{FAMILY_VNPLV_CONV, FAMILY_VVN_MLP};
        match (code, parameter) {
            (FAMILY_VVN_MLP, 0) => Some(Family::Vvn),
            (FAMILY_VNPLV_CONV, p) if p <= ViewLayout::ALL_BITS as u32 => {
                match ViewLayout::from_bits(p as u8) {
                    Some(l) => Some(Family::Vnplv(l)),
                    None => None,
                }
            }
            _ => None,
        }
    }

    /// The VNPLV family of the v1 contract (the snapshot view).
    pub const VNPLV_V1: Family = Family::Vnplv(ViewLayout::SNAPSHOT);

    /// The input's name.
    pub const fn input_name(self) -> &'static str {
        match self {
            Family::Vnplv(_) => INPUT_VIEW,
            Family::Vvn => INPUT_STATE,
        }
    }

    /// The input's shape.
    pub const fn input_shape(self) -> &'static [usize] {
        match self {
            Family::Vnplv(layout) => &VIEW_SHAPES[layout.channels() - BASE_CHANNELS],
            Family::Vvn => &[1, VVN_INPUTS],
        }
    }

    /// Values of the input.
    pub const fn input_len(self) -> usize {
        match self {
            Family::Vnplv(layout) => layout.len(),
            Family::Vvn => VVN_INPUTS,
        }
    }

    /// The view layout of a VNPLV network, `None` for VVN.
    pub const fn view_layout(self) -> Option<ViewLayout> {
        match self {
            Family::Vnplv(layout) => Some(layout),
            Family::Vvn => None,
        }
    }

    /// The named tensors, in graph order.
    pub const fn tensors(self) -> &'static [TensorSpec] {
        match self {
            Family::Vnplv(layout) => &VNPLV_TENSORS[layout.channels() - BASE_CHANNELS],
            Family::Vvn => &VVN_TENSORS,
        }
    }

    /// The family's name on the command line and in reports: `vnplv` or `vvn`.
    pub const fn name(self) -> &'static str {
        match self {
            Family::Vnplv(_) => "vnplv",
            Family::Vvn => "vvn",
        }
    }
}

/// The VNPLV input shape for each channel count from [`BASE_CHANNELS`] to [`MAX_CHANNELS`].
const VIEW_SHAPES: [[usize; 4]; MAX_CHANNELS - BASE_CHANNELS + 1] = {
    let mut s = [[0; 4]; MAX_CHANNELS - BASE_CHANNELS + 1];
    let mut k = 0;
    while k < s.len() {
        s[k] = [1, BASE_CHANNELS + k, VIEW_SIZE, VIEW_SIZE];
        k += 1;
    }
    s
};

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

/// The first convolution of a v1 (3-channel) view: 3 → 8 channels, 5 × 5, stride 2, 51 → 24;
/// a v2 view's has [`ViewLayout::channels`] inputs ([`conv1_of`]).
pub const CONV1: ConvSpec = ConvSpec {
    in_c: BASE_CHANNELS,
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
/// The first convolution of a view of `layout`.
pub const fn conv1_of(layout: ViewLayout) -> ConvSpec {
    ConvSpec {
        in_c: layout.channels(),
        ..CONV1
    }
}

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

/// The VNPLV tensors of a v1 (3-channel) view: conv weights `[out, in, k, k]`, Gemm weights
/// `[out, in]`, biases `[out]`. A view of `C` channels has `conv1.w` `[8, C, 5, 5]`
/// ([`Family::tensors`]).
pub const VNPLV_TENSORS_V1: [TensorSpec; 10] = vnplv_tensors(&CONV1_DIMS[0]);

/// `conv1.w`'s shape for each channel count from [`BASE_CHANNELS`] to [`MAX_CHANNELS`].
const CONV1_DIMS: [[u32; 4]; MAX_CHANNELS - BASE_CHANNELS + 1] = {
    let mut s = [[0; 4]; MAX_CHANNELS - BASE_CHANNELS + 1];
    let mut k = 0;
    while k < s.len() {
        s[k] = [CONV1.out_c as u32, (BASE_CHANNELS + k) as u32, 5, 5];
        k += 1;
    }
    s
};

/// The VNPLV tensors for each channel count from [`BASE_CHANNELS`] to [`MAX_CHANNELS`].
const VNPLV_TENSORS: [[TensorSpec; 10]; MAX_CHANNELS - BASE_CHANNELS + 1] = {
    let mut s = [vnplv_tensors(&CONV1_DIMS[0]); MAX_CHANNELS - BASE_CHANNELS + 1];
    let mut k = 0;
    while k < s.len() {
        s[k] = vnplv_tensors(&CONV1_DIMS[k]);
        k += 1;
    }
    s
};

const fn vnplv_tensors(conv1: &'static [u32; 4]) -> [TensorSpec; 10] {
    [
        t("conv1.w", conv1),
        t("conv1.b", &[8]),
        t("conv2.w", &[16, 8, 3, 3]),
        t("conv2.b", &[16]),
        t("conv3.w", &[16, 16, 3, 3]),
        t("conv3.b", &[16]),
        t("fc1.w", &[64, 400]),
        t("fc1.b", &[64]),
        t("fc2.w", &[8, 64]),
        t("fc2.b", &[8]),
    ]
}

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
        assert_eq!(VNPLV_TENSORS_V1[0].dims, conv(&CONV1));
        assert_eq!(VNPLV_TENSORS_V1[2].dims, conv(&CONV2));
        assert_eq!(VNPLV_TENSORS_V1[4].dims, conv(&CONV3));
        assert_eq!(VNPLV_TENSORS_V1[6].dims, [HIDDEN as u32, FLAT as u32]);
        assert_eq!(Family::VNPLV_V1.input_len(), 3 * 51 * 51);
        for bits in 0..=ViewLayout::ALL_BITS {
            let layout = ViewLayout::from_bits(bits).unwrap();
            let f = Family::Vnplv(layout);
            assert_eq!(f.tensors()[0].dims, conv(&conv1_of(layout)));
            assert_eq!(f.input_shape(), [1, layout.channels(), 51, 51]);
            assert_eq!(f.input_shape().iter().product::<usize>(), f.input_len());
            assert_eq!(
                Family::from_blob(f.blob_code(), f.blob_parameter()),
                Some(f)
            );
        }
        assert_eq!(
            Family::Vvn.input_shape().iter().product::<usize>(),
            Family::Vvn.input_len()
        );
    }
}
