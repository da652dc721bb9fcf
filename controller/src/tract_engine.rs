//! The reference engine: tract running the policy's ONNX as it is.
//!
//! It exists to check the fixed-size kernel (same weights, same inputs, same Q-values) and to
//! measure it; it allocates on every run and is never the onboard engine.

use std::string::ToString;
use std::sync::Arc;
use std::vec;
use std::vec::Vec;

use tract_onnx::prelude::*;

use crate::network::{ACTIONS, Family};
use crate::policy::PolicyError;
use crate::q_engine::{EngineError, QEngine};

/// tract's optimised plan of a policy.
#[derive(Debug, Clone)]
pub struct TractEngine {
    family: Family,
    shape: Vec<usize>,
    plan: Arc<TypedRunnableModel>,
}

impl TractEngine {
    /// Parses, type-checks and optimises ONNX bytes of `family`.
    pub fn from_onnx(bytes: &[u8], family: Family) -> Result<Self, PolicyError> {
        let shape = family.input_shape().to_vec();
        let tract = |e: TractError| PolicyError::Tract(std::format!("{e:#}"));
        let plan = tract_onnx::onnx()
            .model_for_read(&mut &bytes[..])
            .map_err(tract)?
            .with_input_fact(0, f32::fact(&shape).into())
            .map_err(tract)?
            .into_optimized()
            .map_err(tract)?
            .into_runnable()
            .map_err(tract)?;
        let out = plan.model().output_fact(0).map_err(tract)?;
        let want = [1usize, ACTIONS];
        let dims: Option<Vec<usize>> = out.shape.as_concrete().map(|d| d.to_vec());
        if dims.as_deref() != Some(&want[..]) || out.datum_type != f32::datum_type() {
            return Err(PolicyError::Shape {
                tensor: "q".to_string(),
                expected: want.iter().map(|&v| v as i64).collect(),
                got: dims.unwrap_or_default().iter().map(|&v| v as i64).collect(),
            });
        }
        Ok(Self {
            family,
            shape,
            plan,
        })
    }
}

impl QEngine for TractEngine {
    fn family(&self) -> Family {
        self.family
    }

    fn q_values(&mut self, input: &[f32], q: &mut [f32; ACTIONS]) -> Result<(), EngineError> {
        let expected = self.family.input_len();
        if input.len() != expected {
            return Err(EngineError::InputLength {
                expected,
                got: input.len(),
            });
        }
        let x = Tensor::from_shape(&self.shape, input).map_err(|_| EngineError::Backend)?;
        let out = self
            .plan
            .run(tvec!(x.into_tvalue()))
            .map_err(|_| EngineError::Backend)?;
        let v = out
            .first()
            .and_then(|t| t.to_plain_array_view::<f32>().ok())
            .ok_or(EngineError::Backend)?;
        if v.len() != ACTIONS {
            return Err(EngineError::Backend);
        }
        for (d, s) in q.iter_mut().zip(v.iter()) {
            *d = *s;
        }
        if q.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(EngineError::NotFinite)
        }
    }
}
