//! The controller's settings, with defaults in the paper's units converted once to metres.

use crate::interfaces::{LandGrid, LocalFrame};
use crate::traffic_shield::TrafficShield;

/// The paper's move and target radius, degrees.
pub const PAPER_STEP_DEG: f64 = 0.001;
/// Default distance from the route's leg past which the route is planned again, metres.
pub const DEFAULT_REPLAN_M: f32 = 300.0;
/// Seconds between decisions the defaults assume (the simulator's: 0.001° at 5 m/s).
pub const DECISION_S: f32 = 20.0;
/// Default own hull radius for the traffic shield, metres.
pub const DEFAULT_HULL_M: f32 = 10.0;
/// Default own speed the traffic shield predicts the vessel's track with, m/s: the
/// simulator's cruise (100 m a decision). Not the map's 0.001° a decision (≈ 4.7 m/s at
/// Halifax): `vnplv-controller` then kept clear of traffic otherwise than `vnplv run`.
pub const CRUISE_MPS: f32 = 5.0;
/// Default shield horizon, in decisions: a move is usually held for the next ones too
/// (measured like the margin: 1 decision left 28 collisions in 180 missions, 3 left 22).
pub const SHIELD_HORIZON_DECISIONS: f32 = 3.0;
/// Default clearance the shield asks for between hulls, metres. Measured with the shielded
/// greedy follower (`simulator/examples/collision_autopsy.rs`, 100 missions a bin, seed 7):
/// with the turn model below, 20, 25, 30 and 35 m all arrive 581–586 of 600; 50 m, 564.
pub const SHIELD_MARGIN_M: f32 = 30.0;
/// Default turn rate the shield assumes, radians per second (the simulator's autopilot: 20°/s,
/// to the bit).
pub const SHIELD_TURN_RATE: f32 = 20f32.to_radians();
/// Default look-ahead along a contact's course for land that will make it turn, in decisions.
/// Measured as the margin (at 40 m): 1.5 decisions left 38 collisions in 600 missions, 2 left
/// 6, 3 left 8 but 15 step limits (contacts kept at arm's length too often); no turn model, 68.
pub const SHIELD_TURN_LOOKAHEAD_DECISIONS: f32 = 2.0;
/// Default time a contact that may turn is kept clear of on every heading, in decisions
/// (measured at a 2-decision look-ahead: 0.75 left 15 collisions, 1 left 6, 1.5 left 5 but
/// 11 step limits).
pub const SHIELD_TURN_HORIZON_DECISIONS: f32 = 1.0;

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
    /// Whether, and how, moves toward other vessels are masked out (`None` reproduces the
    /// paper, whose network alone avoids them). Only with `safety_mask` on.
    pub traffic_shield: Option<TrafficShield>,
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
    /// A traffic-shield setting is out of range (see [`TrafficShield::is_valid`]).
    TrafficShield,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::TargetRadius => "target radius must be finite and positive",
            Self::ReplanDistance => "replanning distance must be finite and positive",
            Self::DecisionLength => "decision length must be finite and positive",
            Self::TrafficShield => {
                "traffic shield radius, speed, horizon and turn rate must be finite and positive, its margin, turn look-ahead and turn horizon finite and not negative"
            }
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
            traffic_shield: Some(TrafficShield {
                own_radius_m: DEFAULT_HULL_M,
                speed_mps: CRUISE_MPS,
                horizon_s: SHIELD_HORIZON_DECISIONS * DECISION_S,
                margin_m: SHIELD_MARGIN_M,
                turn_rate: SHIELD_TURN_RATE,
                turn_lookahead_s: SHIELD_TURN_LOOKAHEAD_DECISIONS * DECISION_S,
                turn_horizon_s: SHIELD_TURN_HORIZON_DECISIONS * DECISION_S,
            }),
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
        if self.traffic_shield.is_some_and(|s| !s.is_valid()) {
            return Err(ConfigError::TrafficShield);
        }
        Ok(())
    }
}
