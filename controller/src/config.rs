//! The controller's settings, with defaults in the paper's units converted once to metres.

use crate::interfaces::{LandGrid, LocalFrame};

/// The paper's move and target radius, degrees.
pub const PAPER_STEP_DEG: f64 = 0.001;
/// Default distance from the route's leg past which the route is planned again, metres.
pub const DEFAULT_REPLAN_M: f32 = 300.0;

/// How the controller steers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// An intermediary goal this close is reached, metres (default 0.001°, ≈ 94 m at Halifax).
    pub target_radius_m: f32,
    /// Farther than this from the current leg, the route is planned again, metres.
    pub replan_distance_m: f32,
    /// Length of one decision's move, for the safety mask, metres (default 0.001°).
    pub decision_m: f32,
    /// Whether moves whose next segment touches land are masked out (off reproduces the paper).
    pub safety_mask: bool,
}

/// A setting that cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigError {
    /// The target radius is not finite and positive.
    TargetRadius,
    /// The replanning distance is not finite and positive.
    ReplanDistance,
    /// The decision length is not finite and positive.
    DecisionLength,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::TargetRadius => "target radius must be finite and positive",
            Self::ReplanDistance => "replanning distance must be finite and positive",
            Self::DecisionLength => "decision length must be finite and positive",
        })
    }
}

impl core::error::Error for ConfigError {}

impl ControllerConfig {
    /// The defaults for a map: the paper's 0.001° in that map's metres per degree.
    pub fn for_map(grid: &LandGrid<'_>) -> Self {
        // A decoded map.bin has a valid reference, so the frame exists; 1° ≈ 111 km otherwise.
        let mpd =
            LocalFrame::new(grid.header().reference).map_or(111_000.0, |f| f.metres_per_degree());
        let step = (PAPER_STEP_DEG * mpd) as f32;
        Self {
            target_radius_m: step,
            replan_distance_m: DEFAULT_REPLAN_M,
            decision_m: step,
            safety_mask: true,
        }
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let ok = |v: f32| v.is_finite() && v > 0.0;
        if !ok(self.target_radius_m) {
            return Err(ConfigError::TargetRadius);
        }
        if !ok(self.replan_distance_m) {
            return Err(ConfigError::ReplanDistance);
        }
        if !ok(self.decision_m) {
            return Err(ConfigError::DecisionLength);
        }
        Ok(())
    }
}
