//! One trait over every way of computing Q-values, so the controller, the trainer and the
//! benchmarks run the fixed-size kernel and the tract reference through the same code path.

use crate::interfaces::local_view::{MAX_VIEW_LEN, ViewLayout};
use crate::local_view::ViewBits;
use crate::network::{ACTIONS, Family};

/// Why an engine produced no Q-values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineError {
    /// The input does not have the family's length.
    InputLength {
        /// Values the family takes.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The view is of another layout than the network reads.
    Layout {
        /// The network's.
        expected: ViewLayout,
        /// The view's.
        got: ViewLayout,
    },
    /// The engine has no weights loaded.
    NotLoaded,
    /// The backend failed (tract only; its message is not kept, to stay allocation-free).
    Backend,
    /// A Q-value came out NaN or infinite.
    NotFinite,
}

impl core::fmt::Display for EngineError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::InputLength { expected, got } => {
                write!(f, "network input has {got} values, expected {expected}")
            }
            Self::Layout { expected, got } => write!(
                f,
                "network reads the {} view, was given the {} view",
                expected.name(),
                got.name()
            ),
            Self::NotLoaded => f.write_str("network has no weights loaded"),
            Self::Backend => f.write_str("inference backend failed"),
            Self::NotFinite => f.write_str("network produced a NaN or infinite Q-value"),
        }
    }
}

impl core::error::Error for EngineError {}

/// Computes the eight Q-values of one input.
pub trait QEngine {
    /// The family, which says what input the engine takes.
    fn family(&self) -> Family;

    /// Q-values of `input` ([`Family::input_len`] values, the family's layout) into `q`,
    /// `q[i]` for [`Action::ALL`](crate::interfaces::Action::ALL)`[i]`.
    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError>;

    /// Q-values of a local view given as bits (VNPLV), what the controller's step calls.
    ///
    /// The default expands the view into its tensor on the stack (up to 61 KiB) and calls
    /// [`QEngine::q_values`]; the fixed-size kernel reads the bits directly.
    fn q_values_of_view(
        &mut self,
        view: &ViewBits,
        q: &mut [f32; ACTIONS],
    ) -> Result<(), EngineError> {
        let mut x = [0.0f32; MAX_VIEW_LEN];
        let n = view.layout().len();
        // A view's layout never holds more than the largest one's values.
        if view.to_tensor(&mut x).is_err() {
            return Err(EngineError::InputLength {
                expected: MAX_VIEW_LEN,
                got: n,
            });
        }
        self.q_values(x.get(..n).unwrap_or(&[]), q)
    }
}

impl<E: QEngine + ?Sized> QEngine for &mut E {
    fn family(&self) -> Family {
        (**self).family()
    }

    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError> {
        (**self).q_values(input, q)
    }

    fn q_values_of_view(
        &mut self,
        view: &ViewBits,
        q: &mut [f32; ACTIONS],
    ) -> Result<(), EngineError> {
        (**self).q_values_of_view(view, q)
    }
}

#[cfg(feature = "std")]
impl<E: QEngine + ?Sized> QEngine for std::boxed::Box<E> {
    fn family(&self) -> Family {
        (**self).family()
    }

    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError> {
        (**self).q_values(input, q)
    }

    fn q_values_of_view(
        &mut self,
        view: &ViewBits,
        q: &mut [f32; ACTIONS],
    ) -> Result<(), EngineError> {
        (**self).q_values_of_view(view, q)
    }
}
