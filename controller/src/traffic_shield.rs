//! The traffic shield: which moves keep clear of the other vessels over the next decisions.
//!
//! The land mask keeps the network from steering into the shore; the shield does the same for
//! other vessels, which a single north-up snapshot cannot show the network how to avoid (it
//! marks where a contact is, not where it is going). Each candidate move is sailed ahead for
//! [`TrafficShield::horizon_s`] while every contact keeps its course and speed: the hull first
//! carries its way (its present velocity) for half the time its turn onto the new course takes
//! at [`TrafficShield::turn_rate`], then sails the move at cruise speed. The move's
//! *clearance* is the smallest distance between hulls on the way (the closest point of
//! approach, negative when they would touch). The step asks for
//! [`TrafficShield::margin_m`] of clearance and, where no land-safe move has it, takes the
//! land-safe move with the most (never an all-stop: a stopped hull cannot get out of the way).
//!
//! The horizon is longer than one decision because a move chosen now is usually held for the
//! next one too: a shield of one decision steers into a crossing vessel's path and then finds
//! every move too late. Contacts are the sensor's (at most 16, nearest first), so the cost is
//! eight times sixteen closed-form approaches, under a microsecond.
//!
//! ```
//! use vnplv_controller::interfaces::{Action, Contact, Observation};
//! use vnplv_controller::traffic_shield::TrafficShield;
//! let shield = TrafficShield {
//!     own_radius_m: 10.0, speed_mps: 5.0, horizon_s: 40.0, margin_m: 20.0, turn_rate: 0.35,
//! };
//! // At rest, a vessel 150 m north of us steaming south at 2 m/s.
//! let mut obs = Observation::default();
//! obs.contacts[0] = Contact { position: [0.0, 150.0], velocity: [0.0, -2.0], radius: 20.0, id: 1 };
//! obs.contact_count = 1;
//! assert!(shield.clearance(&obs, Action::N) < 0.0); // head-on
//! assert!(shield.clearance(&obs, Action::S) > 20.0); // it follows at 3 m/s slower
//! obs.contact_count = 0;
//! assert_eq!(shield.clearance(&obs, Action::N), f32::INFINITY);
//! ```

use crate::interfaces::{Action, Observation};

/// How far ahead and how wide the shield looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficShield {
    /// The own hull's radius, metres.
    pub own_radius_m: f32,
    /// The own speed along a move, metres per second.
    pub speed_mps: f32,
    /// How long a move is sailed ahead, seconds.
    pub horizon_s: f32,
    /// Clearance asked for between hulls, metres.
    pub margin_m: f32,
    /// How fast the hull turns onto a new course, radians per second.
    pub turn_rate: f32,
}

impl TrafficShield {
    /// The smallest distance between the own hull, sailing `a` from where `obs` puts it, and
    /// any of its contacts within the horizon, hull edge to hull edge (negative: they touch);
    /// infinite with no contacts. A contact whose fields are not finite counts as touching.
    pub fn clearance(&self, obs: &Observation, a: Action) -> f32 {
        let (ux, uy) = a.unit();
        let new = [ux * self.speed_mps, uy * self.speed_mps];
        let v0 = obs.velocity;
        // Half the turn at the present velocity: the hull's path bends between the two lines.
        let speed0 = libm::hypotf(v0[0], v0[1]);
        let carry_s = if speed0 > 0.1 && self.turn_rate > 0.0 {
            let cos = ((v0[0] * ux + v0[1] * uy) / speed0).clamp(-1.0, 1.0);
            (0.5 * libm::acosf(cos) / self.turn_rate).min(self.horizon_s)
        } else {
            0.0
        };
        let p = obs.position;
        obs.contacts().iter().fold(f32::INFINITY, |least, c| {
            let d = [c.position[0] - p[0], c.position[1] - p[1]];
            let w0 = [c.velocity[0] - v0[0], c.velocity[1] - v0[1]];
            let w1 = [c.velocity[0] - new[0], c.velocity[1] - new[1]];
            let d1 = [d[0] + w0[0] * carry_s, d[1] + w0[1] * carry_s];
            let closest = closest_approach(d, w0, carry_s).min(closest_approach(
                d1,
                w1,
                self.horizon_s - carry_s,
            ));
            let gap = closest - self.own_radius_m - c.radius;
            // NaN (a corrupt contact) must never read as "clear": min() would drop it.
            if gap.is_nan() {
                f32::NEG_INFINITY
            } else {
                least.min(gap)
            }
        })
    }

    /// Whether `a` keeps the asked-for margin.
    pub fn is_clear(&self, obs: &Observation, a: Action) -> bool {
        self.clearance(obs, a) >= self.margin_m
    }
}

/// The least of `|d + w·t|` over `t` in `[0, horizon]`: a relative position `d` moving at the
/// relative velocity `w`.
fn closest_approach(d: [f32; 2], w: [f32; 2], horizon: f32) -> f32 {
    let ww = w[0] * w[0] + w[1] * w[1];
    let t = if ww > 0.0 {
        (-(d[0] * w[0] + d[1] * w[1]) / ww).clamp(0.0, horizon)
    } else {
        0.0
    };
    libm::hypotf(d[0] + w[0] * t, d[1] + w[1] * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::interfaces::Contact;

    const SHIELD: TrafficShield = TrafficShield {
        own_radius_m: 10.0,
        speed_mps: 5.0,
        horizon_s: 40.0,
        margin_m: 20.0,
        turn_rate: 0.35,
    };

    fn contact(position: [f32; 2], velocity: [f32; 2]) -> Contact {
        Contact {
            position,
            velocity,
            radius: 20.0,
            id: 7,
        }
    }

    /// At rest at the origin with `contacts` around.
    fn seen(contacts: &[Contact]) -> Observation {
        let mut obs = Observation::default();
        obs.contacts[..contacts.len()].copy_from_slice(contacts);
        obs.contact_count = contacts.len() as u32;
        obs
    }

    #[test]
    fn a_crossing_vessel_blocks_the_move_across_its_bow_only() {
        // 100 m east and 100 m north, steaming west at 2.5 m/s: sailing NE meets it (both at
        // the crossing point in ~28 s), sailing S or W never comes near.
        let obs = seen(&[contact([100.0, 100.0], [-2.5, 0.0])]);
        assert!(!SHIELD.is_clear(&obs, Action::N));
        assert!(SHIELD.is_clear(&obs, Action::S));
        assert!(SHIELD.is_clear(&obs, Action::SW));
    }

    #[test]
    fn a_vessel_beyond_the_horizon_is_clear() {
        // Head-on but 1 km away: in 40 s we close 280 m of it.
        let obs = seen(&[contact([0.0, 1000.0], [0.0, -2.0])]);
        let gap = SHIELD.clearance(&obs, Action::N);
        assert!((gap - (1000.0 - 280.0 - 30.0)).abs() < 1e-3, "{gap}");
    }

    #[test]
    fn the_closest_approach_is_the_minimum_over_the_horizon() {
        let (d, w) = ([-300.0, 40.0], [9.0, -1.0]);
        let exact = closest_approach(d, w, 60.0);
        let sampled = (0..=60_000)
            .map(|k| {
                let t = k as f32 * 1e-3;
                libm::hypotf(d[0] + w[0] * t, d[1] + w[1] * t)
            })
            .fold(f32::INFINITY, f32::min);
        assert!((exact - sampled).abs() < 1e-2, "{exact} vs {sampled}");
        // Moving apart: the closest is now.
        assert_eq!(closest_approach([3.0, 4.0], [1.0, 1.0], 60.0), 5.0);
    }

    #[test]
    fn a_corrupt_contact_is_never_clear() {
        let obs = seen(&[contact([f32::NAN, 0.0], [0.0, 0.0])]);
        assert_eq!(SHIELD.clearance(&obs, Action::N), f32::NEG_INFINITY);
    }

    #[test]
    fn a_hull_under_way_carries_its_way_into_the_turn() {
        // Steaming north at 5 m/s with a vessel at rest 60 m ahead: turning back south still
        // carries the hull toward it for half the turn (~4.5 s, ~22 m), so the gap shrinks
        // below what an instant turn would leave (30 m edge to edge).
        let mut obs = seen(&[contact([0.0, 60.0], [0.0, 0.0])]);
        obs.velocity = [0.0, 5.0];
        let gap = SHIELD.clearance(&obs, Action::S);
        assert!(gap < 10.0 && gap > 0.0, "{gap}");
        obs.velocity = [0.0, 0.0];
        assert!((SHIELD.clearance(&obs, Action::S) - 30.0).abs() < 1e-3);
    }
}
