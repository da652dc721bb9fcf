//! The vessel's autopilot: from a compass order to thrust and yaw torque.
//!
//! A decision orders one of the eight compass moves (or all-stop). The autopilot holds cruise
//! speed along the hull's heading with a speed loop (easing off in proportion to how far the
//! order lies off the bow), kills sideways slip with the keel's drag, and turns the hull toward
//! the ordered direction with a rate-limited heading loop. Every loop
//! is a force or a torque on rapier's dynamic body, so contacts act on a real momentum.

use vnplv_interfaces::Action;

use crate::config::SimConfig;

/// The vessel's motion the autopilot reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullState {
    /// Heading, radians counter-clockwise from east.
    pub heading: f32,
    /// Velocity, m/s.
    pub velocity: [f32; 2],
    /// Turn rate, rad/s.
    pub turn_rate: f32,
    /// Mass, kg.
    pub mass: f32,
    /// Moment of inertia, kg·m².
    pub inertia: f32,
}

/// Force (world frame, N) and torque (N·m) for one physics step.
pub fn control(cfg: &SimConfig, order: Option<Action>, s: HullState) -> ([f32; 2], f32) {
    let (hx, hy) = (s.heading.cos(), s.heading.sin());
    let forward = s.velocity[0] * hx + s.velocity[1] * hy;
    let lateral = -s.velocity[0] * hy + s.velocity[1] * hx;
    let (target_speed, target_heading) = match order {
        Some(a) => {
            let (ux, uy) = a.unit();
            (cfg.cruise_mps, uy.atan2(ux))
        }
        None => (0.0, s.heading),
    };
    let err = wrap_angle(target_heading - s.heading);
    // Way comes off for a sharp turn, as a helmsman does: full speed only on course, half at 45°
    // off, none while the order lies more than a right angle off the bow.
    let target_speed = target_speed * err.cos().max(0.0).powi(2);
    let accel =
        (cfg.speed_gain * (target_speed - forward)).clamp(-cfg.max_brake_mps2, cfg.max_accel_mps2);
    // Implicit in the step: the drag never reverses the slip within one step.
    let slip = -lateral * (cfg.lateral_drag * cfg.dt()).min(1.0) / cfg.dt();
    let force = [
        s.mass * (accel * hx - slip * hy),
        s.mass * (accel * hy + slip * hx),
    ];
    let wanted = (cfg.heading_gain * err).clamp(-cfg.max_turn_rate, cfg.max_turn_rate);
    let tau = cfg.yaw_time_constant_s.max(cfg.dt());
    let torque = s.inertia * (wanted - s.turn_rate) / tau;
    (force, torque)
}

/// An angle in (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let t = (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    if t <= -std::f32::consts::PI {
        t + std::f32::consts::TAU
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hull() -> HullState {
        HullState {
            heading: 0.0,
            velocity: [0.0; 2],
            turn_rate: 0.0,
            mass: 100.0,
            inertia: 1000.0,
        }
    }

    #[test]
    fn accelerates_along_the_heading_and_turns_toward_the_order() {
        let cfg = SimConfig::default();
        let (f, t) = control(&cfg, Some(Action::E), hull());
        assert!(f[0] > 0.0 && f[1].abs() < 1e-3);
        assert!(t.abs() < 1e-3);
        let (_, t) = control(&cfg, Some(Action::N), hull());
        assert!(t > 0.0, "north is counter-clockwise of east");
        let (_, t) = control(&cfg, Some(Action::S), hull());
        assert!(t < 0.0);
    }

    #[test]
    fn all_stop_brakes() {
        let cfg = SimConfig::default();
        let moving = HullState {
            velocity: [5.0, 0.0],
            ..hull()
        };
        let (f, t) = control(&cfg, None, moving);
        assert!(f[0] < 0.0 && t.abs() < 1e-3);
    }

    #[test]
    fn angles_wrap() {
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-6);
    }
}
