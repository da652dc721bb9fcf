//! Every parameter of the simulation, in one place, with the reasoning for its default.

use vnplv_interfaces::MAX_CONTACTS;

/// The reward of the paper's equation: −`terminal` for vanish, obstacle or land, +`terminal`
/// for arrival, otherwise `psi·Δd − phi·Δod − kappa` with distances in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardConfig {
    /// Magnitude of the terminal rewards (the paper's 5).
    pub terminal: f32,
    /// Weight of progress toward the goal, per degree (the paper's ψ = 1000).
    pub psi: f32,
    /// Weight of closing on the nearest obstacle, per degree (the paper's φ = 20).
    pub phi: f32,
    /// Cost of a step (the paper's κ = 0.01).
    pub kappa: f32,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            terminal: 5.0,
            psi: 1000.0,
            phi: 20.0,
            kappa: 0.01,
        }
    }
}

/// Random traffic near the route ahead of the vessel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficConfig {
    /// Vessels alive at once.
    pub count: usize,
    /// Their hull radius, metres (the paper's obstacle vessels are about 20 m).
    pub radius_m: f32,
    /// Slowest and fastest speed, m/s (harbour traffic: 2–8 knots).
    pub speed_mps: [f32; 2],
    /// How far ahead along the route they appear, metres.
    pub ahead_m: [f32; 2],
    /// How far to either side of the route they appear, metres.
    pub lateral_m: f32,
    /// Never closer than this to the vessel when they appear, metres.
    pub min_spawn_gap_m: f32,
    /// Vessels farther than this from ours are moved ahead again, metres.
    pub despawn_m: f32,
    /// How far ahead a vessel looks for land before turning, seconds of travel.
    pub lookahead_s: f32,
}

impl Default for TrafficConfig {
    fn default() -> Self {
        Self {
            count: 10,
            radius_m: 20.0,
            speed_mps: [1.0, 4.0],
            ahead_m: [250.0, 2500.0],
            lateral_m: 300.0,
            min_spawn_gap_m: 150.0,
            despawn_m: 3000.0,
            lookahead_s: 40.0,
        }
    }
}

/// The whole simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Seconds between decisions. With `cruise_mps` it sets the move: 20 s at 5 m/s is 100 m,
    /// about the paper's 0.001° (93.9 m at Halifax, the controller's move for its mask).
    pub decision_s: f32,
    /// Physics steps per decision. Ten 2 s steps keep the autopilot's loops (time constants
    /// of 2 s for yaw, 2.5 s for heading, 4 s for speed: none shorter than a step) stable and
    /// move the vessel 10 m a step, its own radius, while leaving the
    /// simulator fast enough for training (see `vnplv bench sim`).
    pub substeps: u32,
    /// Cruise speed through the water, m/s (about 10 knots).
    pub cruise_mps: f32,
    /// Forward acceleration limit, m/s² (cruise from rest in 10 s).
    pub max_accel_mps2: f32,
    /// Braking limit for all-stop, m/s².
    pub max_brake_mps2: f32,
    /// Gain of the speed loop, 1/s.
    pub speed_gain: f32,
    /// Sideways drag of the hull (the keel), 1/s: sideways slip decays with this rate; at one
    /// over a physics step the keel holds the hull to its heading like a rail.
    pub lateral_drag: f32,
    /// Heading gain of the autopilot, 1/s.
    pub heading_gain: f32,
    /// Turn-rate limit, rad/s (20°/s: a small unmanned craft turns on a 15 m circle at cruise,
    /// so a compass move is sailed close to the straight line the planner checked).
    pub max_turn_rate: f32,
    /// Time constant of the yaw loop, seconds (not below a physics step, or it overshoots).
    pub yaw_time_constant_s: f32,
    /// Hull radius for contacts with other vessels, metres (about the paper's 0.00009°, 8.5 m
    /// at Halifax, rounded up).
    pub vessel_radius_m: f32,
    /// Radius of the probe that touches land, metres. Land is the *buffered* land: the 50 m
    /// buffer is the safety margin, so, as in the paper's raster, the vessel hits land when its
    /// position (not its hull) enters it; the probe only gives rapier a solid to sweep.
    pub land_probe_radius_m: f32,
    /// Arrival radius around a goal, degrees (the paper's 0.001°).
    pub target_radius_deg: f64,
    /// Farther than this from the current goal the target has vanished, degrees (the paper's
    /// 0.04°, twice its largest new-target distance), or farther than twice the distance at
    /// which the episode began, for the planner's longer legs.
    pub vanish_deg: f64,
    /// Decisions allowed per episode, toward one goal (the paper's 100).
    pub max_steps_per_episode: u32,
    /// Sensor range for contacts, metres: the corner of a 51 × 51 view of 20 m cells is 721 m
    /// from its centre.
    pub sensor_range_m: f32,
    /// Contacts reported at most (nearest first).
    pub max_contacts: usize,
    /// Random traffic.
    pub traffic: TrafficConfig,
    /// Reward.
    pub reward: RewardConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            decision_s: 20.0,
            substeps: 10,
            cruise_mps: 5.0,
            max_accel_mps2: 0.5,
            max_brake_mps2: 0.5,
            speed_gain: 0.25,
            lateral_drag: 0.5,
            heading_gain: 0.4,
            max_turn_rate: 20f32.to_radians(),
            yaw_time_constant_s: 2.0,
            vessel_radius_m: 10.0,
            land_probe_radius_m: 1.0,
            target_radius_deg: 0.001,
            vanish_deg: 0.04,
            max_steps_per_episode: 100,
            sensor_range_m: 750.0,
            max_contacts: MAX_CONTACTS,
            traffic: TrafficConfig::default(),
            reward: RewardConfig::default(),
        }
    }
}

impl SimConfig {
    /// This configuration for direct missions (the destination as the only goal, how VVN is
    /// trained and judged): [`DIRECT_STEP_LIMIT`](crate::mission::DIRECT_STEP_LIMIT)
    /// decisions an episode.
    pub fn for_direct_missions(self) -> Self {
        Self {
            max_steps_per_episode: crate::mission::DIRECT_STEP_LIMIT,
            ..self
        }
    }

    /// Seconds of one physics step.
    pub fn dt(&self) -> f32 {
        self.decision_s / self.substeps.max(1) as f32
    }

    /// The controller's traffic shield sized for this vessel: its hull, cruise speed and turn
    /// rate, the controller's default horizon and margin.
    pub fn traffic_shield(&self) -> vnplv_controller::traffic_shield::TrafficShield {
        use vnplv_controller::config::{
            SHIELD_HORIZON_DECISIONS, SHIELD_MARGIN_M, SHIELD_TURN_HORIZON_DECISIONS,
            SHIELD_TURN_LOOKAHEAD_DECISIONS,
        };
        vnplv_controller::traffic_shield::TrafficShield {
            own_radius_m: self.vessel_radius_m,
            speed_mps: self.cruise_mps,
            horizon_s: SHIELD_HORIZON_DECISIONS * self.decision_s,
            margin_m: SHIELD_MARGIN_M,
            turn_rate: self.max_turn_rate,
            turn_lookahead_s: SHIELD_TURN_LOOKAHEAD_DECISIONS * self.decision_s,
            turn_horizon_s: SHIELD_TURN_HORIZON_DECISIONS * self.decision_s,
        }
    }
}
