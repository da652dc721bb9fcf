//! The onboard engine: the fixed-size kernels of both families behind [`QEngine`], loaded from
//! a weights blob without a heap.

use crate::conv_net::ConvQNet;
use crate::interfaces::weights_file::{TensorView, WeightsDecodeError, WeightsFile};
use crate::local_view::ViewBits;
use crate::mlp_net::MlpQNet;
use crate::network::{ACTIONS, Family, TensorSpec, VVN_INPUTS};
use crate::q_engine::{EngineError, QEngine};

/// Why a weights blob cannot be loaded into a network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightsError {
    /// The bytes are not a valid blob.
    Decode(WeightsDecodeError),
    /// The blob is for another family.
    Family {
        /// The family code the network needs.
        expected: u32,
        /// The blob's.
        got: u32,
    },
    /// A tensor the family needs is missing.
    Missing(&'static str),
    /// A tensor has the wrong shape.
    Shape(&'static str),
}

impl core::fmt::Display for WeightsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Decode(e) => write!(f, "{e}"),
            Self::Family { expected, got } => {
                write!(
                    f,
                    "weights are for network family {got}, expected {expected}"
                )
            }
            Self::Missing(n) => write!(f, "weights lack tensor {n}"),
            Self::Shape(n) => write!(f, "weights tensor {n} has the wrong shape"),
        }
    }
}

impl core::error::Error for WeightsError {}

impl From<WeightsDecodeError> for WeightsError {
    fn from(e: WeightsDecodeError) -> Self {
        Self::Decode(e)
    }
}

/// The tensor `spec` names, checked against its shape.
pub(crate) fn tensor<'a>(
    file: &WeightsFile<'a>,
    spec: &TensorSpec,
) -> Result<TensorView<'a>, WeightsError> {
    let t = file
        .tensor(spec.name)
        .ok_or(WeightsError::Missing(spec.name))?;
    if t.dims() != spec.dims {
        return Err(WeightsError::Shape(spec.name));
    }
    Ok(t)
}

/// Either family's fixed-size kernel.
///
/// The variants differ in size (the CNN is ~160 KiB, the MLP ~20 KiB); both live in fixed
/// storage chosen once, so the difference costs memory, never an allocation.
#[derive(Debug, Clone)]
#[allow(
    clippy::large_enum_variant,
    reason = "boxing the CNN would allocate; the enum is made once and lives in fixed storage"
)]
pub enum StaticQNet {
    /// The VNPLV CNN.
    Vnplv(ConvQNet),
    /// The VVN MLP.
    Vvn(MlpQNet),
}

impl StaticQNet {
    /// Decodes a weights blob and loads it into the kernel of its family.
    ///
    /// ```
    /// use vnplv_controller::interfaces::weights_file::{encode, TensorRef};
    /// use vnplv_controller::{network::VVN_TENSORS, QEngine, StaticQNet};
    /// let data: Vec<Vec<f32>> = VVN_TENSORS.iter()
    ///     .map(|t| vec![0.01; t.dims.iter().product::<u32>() as usize]).collect();
    /// let refs: Vec<TensorRef> = VVN_TENSORS.iter().zip(&data)
    ///     .map(|(t, d)| TensorRef { name: t.name, dims: t.dims, data: d }).collect();
    /// let mut blob = vec![0u8; 64 * 1024];
    /// let n = encode(2, 0, &refs, &mut blob).unwrap();
    /// let mut net = StaticQNet::from_blob(&blob[..n]).unwrap();
    /// let mut q = [0.0; 8];
    /// net.q_values(&[0.1, 0.2, 0.3, 0.4], &mut q).unwrap();
    /// assert!(q.iter().all(|v| v.is_finite() && *v > 0.0));
    /// assert!(StaticQNet::from_blob(&blob[..n - 1]).is_err());
    /// ```
    pub fn from_blob(bytes: &[u8]) -> Result<Self, WeightsError> {
        let file = WeightsFile::from_bytes(bytes)?;
        if file.family() == Family::Vvn.blob_code() {
            let mut net = MlpQNet::zeroed();
            net.load(&file)?;
            Ok(Self::Vvn(net))
        } else {
            let mut net = ConvQNet::zeroed();
            net.load(&file)?;
            Ok(Self::Vnplv(net))
        }
    }
}

impl QEngine for StaticQNet {
    fn family(&self) -> Family {
        match self {
            Self::Vnplv(net) => net.family(),
            Self::Vvn(_) => Family::Vvn,
        }
    }

    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError> {
        match self {
            Self::Vnplv(net) => net.q_values(input, q),
            Self::Vvn(net) => net.q_values(input, q),
        }
    }

    fn q_values_of_view(
        &mut self,
        view: &ViewBits,
        q: &mut [f32; ACTIONS],
    ) -> Result<(), EngineError> {
        match self {
            Self::Vnplv(net) => net.q_values_of_view(view, q),
            Self::Vvn(net) => net.q_values_of_view(view, q),
        }
    }
}

impl QEngine for ConvQNet {
    fn family(&self) -> Family {
        Family::Vnplv(self.layout())
    }

    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError> {
        self.forward(input, q).ok_or(EngineError::InputLength {
            expected: self.layout().len(),
            got: input.len(),
        })?;
        finite(q)
    }

    fn q_values_of_view(
        &mut self,
        view: &ViewBits,
        q: &mut [f32; ACTIONS],
    ) -> Result<(), EngineError> {
        self.forward_bits(view, q).ok_or(EngineError::Layout {
            expected: self.layout(),
            got: view.layout(),
        })?;
        finite(q)
    }
}

impl QEngine for MlpQNet {
    fn family(&self) -> Family {
        Family::Vvn
    }

    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError> {
        let x: &[f32; VVN_INPUTS] = input.try_into().map_err(|_| EngineError::InputLength {
            expected: VVN_INPUTS,
            got: input.len(),
        })?;
        self.forward(x, q);
        finite(q)
    }

    fn q_values_of_view(
        &mut self,
        _view: &ViewBits,
        _q: &mut [f32; ACTIONS],
    ) -> Result<(), EngineError> {
        // Without expanding the view to be refused: the MLP takes four values.
        Err(EngineError::InputLength {
            expected: VVN_INPUTS,
            got: _view.layout().len(),
        })
    }
}

fn finite(q: &[f32; ACTIONS]) -> Result<(), EngineError> {
    if q.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(EngineError::NotFinite)
    }
}
