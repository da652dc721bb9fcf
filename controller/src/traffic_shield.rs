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
//! A vessel does not hold its course into the shore: one whose course meets land within
//! [`TrafficShield::turn_lookahead_s`] will turn, and nothing in a snapshot says which way. For
//! such a contact ([`TrafficShield::may_turn`]) the shield also keeps clear of everywhere it
//! could be on any heading at its speed, a disc growing for [`TrafficShield::turn_horizon_s`].
//! Contacts turning where the constant-velocity model said all was clear were most of the
//! collisions that remained with the shield (see `simulator/examples/collision_autopsy.rs`).
//!
//! ```
//! use vnplv_controller::interfaces::{Action, Contact, MAX_CONTACTS, Observation};
//! use vnplv_controller::traffic_shield::TrafficShield;
//! let shield = TrafficShield {
//!     own_radius_m: 10.0, speed_mps: 5.0, horizon_s: 40.0, margin_m: 20.0, turn_rate: 0.35,
//!     turn_lookahead_s: 60.0, turn_horizon_s: 20.0,
//! };
//! // At rest, a vessel 150 m north of us steaming south at 2 m/s.
//! let mut obs = Observation::default();
//! obs.contacts[0] = Contact { position: [0.0, 150.0], velocity: [0.0, -2.0], radius: 20.0, id: 1 };
//! obs.contact_count = 1;
//! let holds = [false; MAX_CONTACTS];
//! assert!(shield.clearance(&obs, Action::N, &holds) < 0.0); // head-on
//! assert!(shield.clearance(&obs, Action::S, &holds) > 20.0); // it follows at 3 m/s slower
//! // Were it about to turn, it could be 40 m nearer in 20 s: sailing east crosses that disc.
//! let mut turning = holds;
//! turning[0] = true;
//! assert!(shield.clearance(&obs, Action::E, &turning) < shield.clearance(&obs, Action::E, &holds));
//! obs.contact_count = 0;
//! assert_eq!(shield.clearance(&obs, Action::N, &turning), f32::INFINITY);
//! ```

use crate::interfaces::{Action, Contact, LandGrid, MAX_CONTACTS, Observation};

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
    /// A contact whose course meets land within this many seconds may turn, seconds (0: every
    /// contact is trusted to hold its course).
    pub turn_lookahead_s: f32,
    /// How long a contact that may turn is kept clear of on every heading, seconds.
    pub turn_horizon_s: f32,
}

impl TrafficShield {
    /// Whether every setting can be used: radius, speed, horizon and turn rate finite and
    /// positive; margin, turn look-ahead and turn horizon finite and not negative.
    pub fn is_valid(&self) -> bool {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        let not_negative = |v: f32| v.is_finite() && v >= 0.0;
        [
            self.own_radius_m,
            self.speed_mps,
            self.horizon_s,
            self.turn_rate,
        ]
        .into_iter()
        .all(positive)
            && [self.margin_m, self.turn_lookahead_s, self.turn_horizon_s]
                .into_iter()
                .all(not_negative)
    }

    /// Which of `obs`'s contacts may turn: under way, with land on their course within
    /// [`TrafficShield::turn_lookahead_s`] in `grid`. Computed once a step, for
    /// [`TrafficShield::clearance`].
    pub fn may_turn(&self, grid: &LandGrid<'_>, obs: &Observation) -> [bool; MAX_CONTACTS] {
        let mut turning = [false; MAX_CONTACTS];
        if self.turn_lookahead_s <= 0.0 {
            return turning;
        }
        for (t, c) in turning.iter_mut().zip(obs.contacts()) {
            let (p, v, s) = (c.position, c.velocity, self.turn_lookahead_s);
            let under_way = libm::hypotf(v[0], v[1]) > MIN_UNDER_WAY_MPS;
            *t = under_way
                && !grid.segment_is_water((p[0], p[1]), (p[0] + v[0] * s, p[1] + v[1] * s));
        }
        turning
    }

    /// The smallest distance between the own hull, sailing `a` from where `obs` puts it, and
    /// any of its contacts within the horizon, hull edge to hull edge (negative: they touch);
    /// infinite with no contacts. A contact flagged in `turning` (see
    /// [`TrafficShield::may_turn`]) counts wherever it could be on any heading. A contact whose
    /// fields are not finite counts as touching, and so does every contact for a shield that
    /// is not [valid](TrafficShield::is_valid).
    pub fn clearance(&self, obs: &Observation, a: Action, turning: &[bool; MAX_CONTACTS]) -> f32 {
        if !self.is_valid() {
            // A negative or NaN horizon would also be an empty range for the closest approach.
            return if obs.contacts().is_empty() {
                f32::INFINITY
            } else {
                f32::NEG_INFINITY
            };
        }
        let (ux, uy) = a.unit();
        let new = [ux * self.speed_mps, uy * self.speed_mps];
        let v0 = obs.velocity;
        // Half the turn at the present velocity: the hull's path bends between the two lines.
        let speed0 = libm::hypotf(v0[0], v0[1]);
        let carry_s = if speed0 > MIN_UNDER_WAY_MPS && self.turn_rate > 0.0 {
            let cos = ((v0[0] * ux + v0[1] * uy) / speed0).clamp(-1.0, 1.0);
            (0.5 * libm::acosf(cos) / self.turn_rate).min(self.horizon_s)
        } else {
            0.0
        };
        let p = obs.position;
        let path = OwnPath {
            carry_s,
            v0,
            new,
            horizon_s: self.horizon_s,
        };
        obs.contacts()
            .iter()
            .zip(turning)
            .fold(f32::INFINITY, |least, (c, &may_turn)| {
                let mut closest = path.closest_approach(p, c);
                if may_turn {
                    let reach =
                        path.closest_to_reach(p, c, self.turn_horizon_s.min(self.horizon_s));
                    // Not min(): a NaN must carry through to the check below.
                    if reach.is_nan() || reach < closest {
                        closest = reach;
                    }
                }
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
    pub fn is_clear(&self, obs: &Observation, a: Action, turning: &[bool; MAX_CONTACTS]) -> bool {
        self.clearance(obs, a, turning) >= self.margin_m
    }
}

/// Slower than this a hull is not under way, metres per second.
const MIN_UNDER_WAY_MPS: f32 = 0.1;

/// The own hull's path for one candidate move: its present velocity for `carry_s`, then the
/// move's, until `horizon_s`.
struct OwnPath {
    carry_s: f32,
    v0: [f32; 2],
    new: [f32; 2],
    horizon_s: f32,
}

impl OwnPath {
    /// Centre to centre, the closest the hull comes to contact `c` holding its course.
    fn closest_approach(&self, p: [f32; 2], c: &Contact) -> f32 {
        let d = [c.position[0] - p[0], c.position[1] - p[1]];
        let w0 = [c.velocity[0] - self.v0[0], c.velocity[1] - self.v0[1]];
        let w1 = [c.velocity[0] - self.new[0], c.velocity[1] - self.new[1]];
        let d1 = [d[0] + w0[0] * self.carry_s, d[1] + w0[1] * self.carry_s];
        closest_approach(d, w0, self.carry_s).min(closest_approach(
            d1,
            w1,
            self.horizon_s - self.carry_s,
        ))
    }

    /// Centre to centre, the closest the hull comes within `reach_s` to anywhere contact `c`
    /// could be on any heading at its speed: the distance to its start less the way it made.
    fn closest_to_reach(&self, p: [f32; 2], c: &Contact, reach_s: f32) -> f32 {
        let s = libm::hypotf(c.velocity[0], c.velocity[1]);
        // The own position relative to the contact's start.
        let r0 = [p[0] - c.position[0], p[1] - c.position[1]];
        let carry = self.carry_s.min(reach_s);
        let r1 = [r0[0] + self.v0[0] * carry, r0[1] + self.v0[1] * carry];
        let first = least_gap_to_disc(r0, self.v0, s, 0.0, carry);
        let second = least_gap_to_disc(r1, self.new, s, carry, reach_s - carry);
        first.min(second)
    }
}

/// The least of `|r + u·t| − s·(t0 + t)` over `t` in `[0, len]`: a point moving at `u` from
/// `r`, against a disc about the origin whose radius grows at `s` and is `s·t0` at the start.
/// The function is convex in `t`, so its minimum is at the clamped stationary point.
fn least_gap_to_disc(r: [f32; 2], u: [f32; 2], s: f32, t0: f32, len: f32) -> f32 {
    let g = |t: f32| libm::hypotf(r[0] + u[0] * t, r[1] + u[1] * t) - s * (t0 + t);
    let w = libm::hypotf(u[0], u[1]);
    if len <= 0.0 {
        return g(0.0);
    }
    if w <= s {
        // The disc grows at least as fast as the point can leave it: the end is the closest.
        return g(len);
    }
    // Along and across the motion; the gap stops falling where the point's speed away from
    // the centre, w·cos, equals s.
    let along = (r[0] * u[0] + r[1] * u[1]) / w;
    let across = libm::fabsf(r[0] * u[1] - r[1] * u[0]) / w;
    let cos = s / w;
    let t = ((cos * across / libm::sqrtf(1.0 - cos * cos) - along) / w).clamp(0.0, len);
    g(t)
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
        turn_lookahead_s: 60.0,
        turn_horizon_s: 20.0,
    };

    /// No contact turns.
    const HOLD: [bool; MAX_CONTACTS] = [false; MAX_CONTACTS];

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
        assert!(!SHIELD.is_clear(&obs, Action::N, &HOLD));
        assert!(SHIELD.is_clear(&obs, Action::S, &HOLD));
        assert!(SHIELD.is_clear(&obs, Action::SW, &HOLD));
    }

    #[test]
    fn a_vessel_beyond_the_horizon_is_clear() {
        // Head-on but 1 km away: in 40 s we close 280 m of it.
        let obs = seen(&[contact([0.0, 1000.0], [0.0, -2.0])]);
        let gap = SHIELD.clearance(&obs, Action::N, &HOLD);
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
    fn a_shield_with_unusable_settings_finds_nothing_clear_and_does_not_panic() {
        // A negative or NaN horizon reached f32::clamp with min > max, which panics.
        let obs = seen(&[contact([100.0, 0.0], [1.0, 0.0])]);
        let mut turning = HOLD;
        turning[0] = true;
        let bad = [
            TrafficShield {
                horizon_s: -1.0,
                ..SHIELD
            },
            TrafficShield {
                horizon_s: f32::NAN,
                ..SHIELD
            },
            TrafficShield {
                turn_horizon_s: f32::NAN,
                ..SHIELD
            },
            TrafficShield {
                turn_rate: 0.0,
                ..SHIELD
            },
            TrafficShield {
                margin_m: -1.0,
                ..SHIELD
            },
        ];
        for shield in bad {
            assert!(!shield.is_valid(), "{shield:?}");
            for a in Action::ALL {
                for t in [&HOLD, &turning] {
                    assert_eq!(shield.clearance(&obs, a, t), f32::NEG_INFINITY);
                    assert!(!shield.is_clear(&obs, a, t));
                }
            }
            assert_eq!(
                shield.clearance(&seen(&[]), Action::N, &HOLD),
                f32::INFINITY
            );
        }
        assert!(SHIELD.is_valid());
    }

    #[test]
    fn a_corrupt_contact_is_never_clear() {
        let obs = seen(&[contact([f32::NAN, 0.0], [0.0, 0.0])]);
        assert_eq!(SHIELD.clearance(&obs, Action::N, &HOLD), f32::NEG_INFINITY);
        let mut turning = HOLD;
        turning[0] = true;
        for bad in [
            contact([f32::NAN, 0.0], [1.0, 0.0]),
            contact([0.0, 100.0], [f32::INFINITY, 0.0]),
        ] {
            let obs = seen(&[bad]);
            assert_eq!(
                SHIELD.clearance(&obs, Action::N, &turning),
                f32::NEG_INFINITY
            );
        }
    }

    #[test]
    fn a_hull_under_way_carries_its_way_into_the_turn() {
        // Steaming north at 5 m/s with a vessel at rest 60 m ahead: turning back south still
        // carries the hull toward it for half the turn (~4.5 s, ~22 m), so the gap shrinks
        // below what an instant turn would leave (30 m edge to edge).
        let mut obs = seen(&[contact([0.0, 60.0], [0.0, 0.0])]);
        obs.velocity = [0.0, 5.0];
        let gap = SHIELD.clearance(&obs, Action::S, &HOLD);
        assert!(gap < 10.0 && gap > 0.0, "{gap}");
        obs.velocity = [0.0, 0.0];
        assert!((SHIELD.clearance(&obs, Action::S, &HOLD) - 30.0).abs() < 1e-3);
    }

    #[test]
    fn the_gap_to_a_growing_disc_is_its_minimum_over_time() {
        let cases = [
            ([-300.0, 40.0], [5.0, 0.0], 3.0, 0.0, 60.0),
            ([-300.0, 40.0], [5.0, 0.0], 3.0, 4.0, 10.0),
            ([50.0, -80.0], [-3.0, 4.0], 4.0, 0.0, 20.0),
            ([0.0, 120.0], [0.0, -5.0], 1.0, 2.0, 40.0),
            ([10.0, 10.0], [2.0, 0.0], 4.0, 0.0, 20.0),
        ];
        for (r, u, s, t0, len) in cases {
            let exact = least_gap_to_disc(r, u, s, t0, len);
            let sampled = (0..=40_000)
                .map(|k| {
                    let t = len * k as f32 / 40_000.0;
                    libm::hypotf(r[0] + u[0] * t, r[1] + u[1] * t) - s * (t0 + t)
                })
                .fold(f32::INFINITY, f32::min);
            assert!((exact - sampled).abs() < 1e-2, "{exact} vs {sampled}");
        }
    }

    #[test]
    fn a_contact_that_may_turn_is_kept_clear_of_on_every_heading() {
        // 120 m east, steaming north at 3 m/s: holding its course it is 72 m north when we
        // pass under it, but it could as well turn and meet us.
        let obs = seen(&[contact([120.0, 0.0], [0.0, 3.0])]);
        let mut turning = HOLD;
        turning[0] = true;
        assert!(SHIELD.is_clear(&obs, Action::E, &HOLD));
        assert!(SHIELD.clearance(&obs, Action::E, &turning) < 0.0);
        // Sailing away at 5 m/s from a disc growing at 3 m/s stays clear whatever it does.
        assert!(SHIELD.is_clear(&obs, Action::W, &turning));
        // Only the flagged contact is doubted.
        let two = seen(&[
            contact([120.0, 0.0], [0.0, 3.0]),
            contact([0.0, 900.0], [0.0, 0.0]),
        ]);
        let mut second = HOLD;
        second[1] = true;
        assert!(SHIELD.is_clear(&two, Action::E, &second));
    }
}
