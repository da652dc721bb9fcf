//! The paper's reward, in degrees as the paper counts them.
//!
//! −5 when the target vanishes or the vessel hits an obstacle or land, +5 on arrival, else
//! `ψ·Δd − φ·Δod − κ`: `Δd` is the distance gained toward the target this step and `Δod` the
//! distance lost to the nearest obstacle (how much closer it came), both in degrees. The paper
//! calls `Δod` "the distance to the nearest obstacle"; read literally, a larger distance
//! would be punished, so — like `Δd` — it is taken as the change over the step, which punishes
//! closing on another vessel. Nothing is sensed, nothing is lost: `Δod = 0`.

use vnplv_interfaces::Outcome;

use crate::config::RewardConfig;

/// The reward of one step.
///
/// ```
/// use vnplv_interfaces::Outcome;
/// use vnplv_simulator::config::RewardConfig;
/// use vnplv_simulator::reward::reward;
/// let r = RewardConfig::default();
/// // 0.001° closer to the target, no obstacle: 1000 × 0.001 − 0.01.
/// assert!((reward(&r, Outcome::Normal, 0.001, 0.0) - 0.99).abs() < 1e-6);
/// assert_eq!(reward(&r, Outcome::HitLand, 0.001, 0.0), -5.0);
/// ```
pub fn reward(
    cfg: &RewardConfig,
    outcome: Outcome,
    gained_deg: f32,
    closed_on_obstacle_deg: f32,
) -> f32 {
    match outcome {
        Outcome::Arrive => cfg.terminal,
        Outcome::HitLand | Outcome::HitObstacle | Outcome::Vanish => -cfg.terminal,
        Outcome::Normal => cfg.psi * gained_deg - cfg.phi * closed_on_obstacle_deg - cfg.kappa,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed against the paper's equation with ψ 1000, φ 20, κ 0.01.
    #[test]
    fn hand_computed_cases() {
        let r = RewardConfig::default();
        assert_eq!(reward(&r, Outcome::Arrive, -1.0, 9.0), 5.0);
        assert_eq!(reward(&r, Outcome::Vanish, 1.0, 0.0), -5.0);
        assert_eq!(reward(&r, Outcome::HitObstacle, 1.0, 0.0), -5.0);
        // Moved 0.0005° away: 1000 × −0.0005 − 0.01 = −0.51.
        assert!((reward(&r, Outcome::Normal, -0.0005, 0.0) + 0.51).abs() < 1e-6);
        // 0.001° closer to the target and 0.002° closer to an obstacle: 1 − 0.04 − 0.01.
        assert!((reward(&r, Outcome::Normal, 0.001, 0.002) - 0.95).abs() < 1e-6);
        // Moving away from an obstacle earns: −20 × −0.001 = +0.02.
        assert!((reward(&r, Outcome::Normal, 0.0, -0.001) - 0.01).abs() < 1e-6);
        let custom = RewardConfig {
            psi: 10.0,
            phi: 0.0,
            kappa: 0.0,
            terminal: 1.0,
        };
        assert!((reward(&custom, Outcome::Normal, 0.5, 3.0) - 5.0).abs() < 1e-6);
    }
}
