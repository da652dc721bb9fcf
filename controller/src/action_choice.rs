//! From Q-values to one action: a masked argmax with a fixed tie-break.
//!
//! The safety mask removes every move whose next decision (one segment of the decision length
//! along the action's unit vector) would touch a land cell of the raster: the network is
//! trusted to choose among safe moves, never to be the only thing between the vessel and the
//! shore. A hull does not sail a compass move as a ruled line — it carries its way and drifts a
//! few metres while it settles on a new heading — so the mask first asks for a corridor of a
//! whole cell of water either side ahead of the hull, then half, then a quarter, and only where
//! no move has any room the bare segment. Ties go to the lowest action index so the choice is a
//! function of the values alone.

use crate::interfaces::{Action, LandGrid, Observation};
use crate::network::ACTIONS;
use crate::traffic_shield::TrafficShield;

/// The action chosen and its Q-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The move.
    pub action: Action,
    /// Its Q-value.
    pub q: f32,
}

/// Room asked for either side of a move, in map cells, most first. The whole cell was added
/// when the traffic shield began to send the vessel along the shore more often: on 300
/// missions a bin (seed 7), VNPLV's land touches fell from 28 to 5 and its step limits from 38
/// to 9 (arrivals 1,690 → 1,747 of 1,800); the greedy follower's land touches from 11 to 2
/// (seed 11). A cell and a half did worse (1,718).
pub const MARGINS_CELLS: [f32; 4] = [1.0, 0.5, 0.25, 0.0];

/// Whether the move `a` from `position` (length `decision_m`) has `margin_m` of water either
/// side ahead of the hull.
///
/// The room is judged ahead of the hull, not around where it already is, so a vessel hugging a
/// shore may always sail away from it; a hull already in a cell the raster counts as land (its
/// edge grazes the buffer) is judged from where the move first reaches a water cell, through
/// at most one more land cell (a way out by a corner, see [`crate::way_out`]), so that it may
/// leave. (Judged from a cell length on, its path's start was skipped, and its room ahead was
/// still looked for inside the land cell: no move at the narrower margins ever passed, and a
/// hull there had no safe action.)
pub fn move_is_safe(
    grid: &LandGrid<'_>,
    position: [f32; 2],
    a: Action,
    decision_m: f32,
    margin_m: f32,
) -> bool {
    let (ux, uy) = a.unit();
    let at = |t: f32| (position[0] + ux * t, position[1] + uy * t);
    let to = at(decision_m);
    let start = if grid.is_land(position[0], position[1]) {
        match reaches_water_after(grid, position, (ux, uy)) {
            Some(t) => t,
            None => return false,
        }
    } else {
        0.0
    };
    grid.segment_is_water(at(start), to)
        && grid.corridor_is_water(at(start + margin_m), to, margin_m)
}

/// How far along unit direction `u` a ray from `position` first reaches a water cell (a
/// centimetre into it), crossing at most one land cell after its own; `None` if it does not,
/// or leaves the grid first.
fn reaches_water_after(grid: &LandGrid<'_>, position: [f32; 2], u: (f32, f32)) -> Option<f32> {
    let half = grid.cell_m() / 2.0;
    let to_edge = |p: f32, centre: f32, d: f32| {
        if d > 0.0 {
            (centre + half - p) / d
        } else if d < 0.0 {
            (centre - half - p) / d
        } else {
            f32::INFINITY
        }
    };
    let mut t = 0.0f32;
    for _ in 0..3 {
        let p = (position[0] + u.0 * t, position[1] + u.1 * t);
        let c = grid.cell_at(p.0, p.1)?;
        if !grid.is_land_cell(i64::from(c.col), i64::from(c.row)) {
            return Some(t);
        }
        let (cx, cy) = grid.cell_centre(c);
        t += to_edge(p.0, cx, u.0).min(to_edge(p.1, cy, u.1)).max(0.0) + 0.01;
    }
    None
}

/// Which actions keep the next decision from `position` (length `decision_m`) in water, with
/// as much room either side as any move has (see the module docs).
pub fn safe_actions(grid: &LandGrid<'_>, position: [f32; 2], decision_m: f32) -> [bool; ACTIONS] {
    let cell = grid.cell_m();
    for m in MARGINS_CELLS {
        let allowed = Action::ALL.map(|a| move_is_safe(grid, position, a, decision_m, m * cell));
        if allowed.iter().any(|&ok| ok) {
            return allowed;
        }
    }
    [false; ACTIONS]
}

/// The masked argmax, computed lazily: at each margin, most room first, the actions are tried
/// in order of value (lowest index on ties; NaN values never) and the first safe one wins, so
/// the mask is usually checked for one move instead of eight. Without `traffic` it equals
/// `choose` over the actions safe at the largest margin where an action with a value is safe
/// (a test compares them).
///
/// With `traffic` (the [shield](crate::traffic_shield) and the observed contacts) a move must
/// also keep clear of the other vessels; where no land-safe move does, the land-safe move with
/// the most clearance is taken (most room from land first, then value order on ties).
pub fn choose_safe(
    q: &[f32; ACTIONS],
    grid: &LandGrid<'_>,
    position: [f32; 2],
    decision_m: f32,
    traffic: Option<(&TrafficShield, &Observation)>,
) -> Option<Choice> {
    // Highest value first, lowest index on ties, NaN never: the order `choose` ranks by.
    let mut order: [usize; ACTIONS] = core::array::from_fn(|i| i);
    order.sort_unstable_by(|&i, &j| match q[j].partial_cmp(&q[i]) {
        Some(o) => o.then(i.cmp(&j)),
        None => q[i].is_nan().cmp(&q[j].is_nan()).then(i.cmp(&j)),
    });
    let ranked = || order.iter().copied().filter(|&i| !q[i].is_nan());
    let cell = grid.cell_m();
    let land_safe =
        |i: usize, m: f32| move_is_safe(grid, position, Action::ALL[i], decision_m, m * cell);
    let pick = |i: usize| Choice {
        action: Action::ALL[i],
        q: q[i],
    };
    let turning = traffic
        .map(|(s, o)| s.may_turn(grid, o))
        .unwrap_or_default();
    // Each move's clearance is worked out once, when first asked: a crowded step may ask for
    // it at every margin and again in the fallback.
    let mut gaps = [None; ACTIONS];
    let mut clearance = |i: usize, shield: &TrafficShield, obs: &Observation| {
        *gaps[i].get_or_insert_with(|| shield.clearance(obs, Action::ALL[i], &turning))
    };
    for m in MARGINS_CELLS {
        for i in ranked() {
            let clear = traffic.is_none_or(|(s, o)| clearance(i, s, o) >= s.margin_m);
            if clear && land_safe(i, m) {
                return Some(pick(i));
            }
        }
    }
    let (shield, obs) = traffic?;
    MARGINS_CELLS.iter().find_map(|&m| {
        ranked()
            .filter(|&i| land_safe(i, m))
            .map(|i| (clearance(i, shield, obs), i))
            .fold(None, |best: Option<(f32, usize)>, x| match best {
                Some(b) if b.0 >= x.0 => Some(b),
                _ => Some(x),
            })
            .map(|(_, i)| pick(i))
    })
}

/// The moves [`choose_safe`] chooses among: those land-safe at the largest margin where some
/// land-safe move is also clear of traffic, else (no move is clear) those of most clearance
/// among the moves land-safe at the largest margin where any is, which the choice takes
/// whatever their values (the values only break a tie). For the learner, whose targets and
/// exploration must respect the rule the vessel sails by: with every land-safe move allowed
/// there, a target bootstrapped from the best value among moves the vessel would not take.
pub fn allowed_actions(
    grid: &LandGrid<'_>,
    position: [f32; 2],
    decision_m: f32,
    traffic: Option<(&TrafficShield, &Observation)>,
) -> [bool; ACTIONS] {
    let cell = grid.cell_m();
    let turning = traffic
        .map(|(s, o)| s.may_turn(grid, o))
        .unwrap_or_default();
    let clear = Action::ALL.map(|a| traffic.is_none_or(|(s, o)| s.is_clear(o, a, &turning)));
    for m in MARGINS_CELLS {
        let allowed = Action::ALL
            .map(|a| clear[a.index()] && move_is_safe(grid, position, a, decision_m, m * cell));
        if allowed.iter().any(|&ok| ok) {
            return allowed;
        }
    }
    let safe = safe_actions(grid, position, decision_m);
    let Some((shield, obs)) = traffic else {
        return safe;
    };
    let gap = Action::ALL.map(|a| {
        if safe[a.index()] {
            shield.clearance(obs, a, &turning)
        } else {
            f32::NEG_INFINITY
        }
    });
    let most = gap.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let roomiest: [bool; ACTIONS] = core::array::from_fn(|i| safe[i] && gap[i] == most);
    if roomiest.iter().any(|&ok| ok) {
        roomiest
    } else {
        safe
    }
}

/// The allowed action of highest Q-value, lowest index on ties; NaN values are never chosen.
/// `None` when nothing is allowed.
///
/// ```
/// use vnplv_controller::action_choice::choose;
/// use vnplv_controller::interfaces::Action;
/// let q = [1.0, 3.0, 3.0, f32::NAN, 0.0, 0.0, 0.0, 9.0];
/// let mut allowed = [true; 8];
/// allowed[7] = false;
/// assert_eq!(choose(&q, &allowed).unwrap().action, Action::S); // S and E tie: lowest index
/// assert!(choose(&q, &[false; 8]).is_none());
/// ```
pub fn choose(q: &[f32; ACTIONS], allowed: &[bool; ACTIONS]) -> Option<Choice> {
    let mut best: Option<Choice> = None;
    for ((&a, &v), &ok) in Action::ALL.iter().zip(q).zip(allowed) {
        if ok && !v.is_nan() && best.is_none_or(|b| v > b.q) {
            best = Some(Choice { action: a, q: v });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 30 × 30 map of 20 m cells with a land block in its north-east quarter.
    fn map() -> std::vec::Vec<u8> {
        use crate::interfaces::{LonLat, MapHeader};
        let header = MapHeader {
            reference: LonLat { lon: 0.0, lat: 0.0 },
            bbox: [-0.01, -0.01, 0.01, 0.01],
            origin: [0.0, 0.0],
            cell_m: 20.0,
            width: 30,
            height: 30,
        };
        let mut payload = std::vec![0u8; header.payload_len()];
        for r in 15..30 {
            for c in 15..30 {
                payload[r * header.row_stride() + c / 8] |= 1 << (c % 8);
            }
        }
        let mut f = header.encode(&payload).unwrap().to_vec();
        f.extend_from_slice(&payload);
        f
    }

    /// A shield that assumes every contact holds its course (no turn modelled).
    fn straight_shield() -> TrafficShield {
        TrafficShield {
            own_radius_m: 10.0,
            speed_mps: 5.0,
            horizon_s: 40.0,
            margin_m: 20.0,
            turn_rate: 0.35,
            turn_lookahead_s: 0.0,
            turn_horizon_s: 0.0,
        }
    }

    /// A seeded xorshift64 stream, for scenes drawn the same way every run.
    fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    #[test]
    fn a_hull_in_a_land_cell_is_given_its_room_from_where_it_reaches_water() {
        // The room ahead was looked for from inside the land cell, so a hull there could only
        // leave at no margin at all, hugging whatever land lay beside its way out.
        let f = map();
        let grid = LandGrid::from_bytes(&f).unwrap();
        // In the block's west column, a quarter cell in from open water.
        let hull = [305.0, 410.0];
        assert!(grid.is_land(hull[0], hull[1]));
        assert!(move_is_safe(&grid, hull, Action::W, 94.0, 20.0));
        assert!(!move_is_safe(&grid, hull, Action::E, 94.0, 0.0));
        // By a corner: the block's south-west cell, off its diagonal, leaves south-west only
        // through its west neighbour; the neighbour there is water, so it may.
        assert!(move_is_safe(&grid, [304.0, 306.0], Action::SW, 94.0, 0.0));
        assert!(safe_actions(&grid, hull, 94.0)[Action::W as usize]);
    }

    #[test]
    fn lazy_choice_equals_masked_argmax() {
        let f = map();
        let grid = LandGrid::from_bytes(&f).unwrap();
        let mut rnd = xorshift(0x2545_F491_4F6C_DD1D);
        for _ in 0..5_000 {
            let p = [(rnd() % 600) as f32, (rnd() % 600) as f32];
            let mut q: [f32; ACTIONS] = core::array::from_fn(|_| (rnd() % 7) as f32 - 3.0);
            if rnd().is_multiple_of(10) {
                q[(rnd() % 8) as usize] = f32::NAN;
            }
            let eager = MARGINS_CELLS.iter().find_map(|m| {
                let allowed = Action::ALL
                    .map(|a| !q[a.index()].is_nan() && move_is_safe(&grid, p, a, 94.0, m * 20.0));
                choose(&q, &allowed)
            });
            assert_eq!(
                choose_safe(&q, &grid, p, 94.0, None),
                eager,
                "at {p:?} with {q:?}"
            );
            if q.iter().all(|v| !v.is_nan()) {
                assert_eq!(eager, choose(&q, &safe_actions(&grid, p, 94.0)));
            }
        }
    }

    #[test]
    fn the_shield_turns_away_from_a_crossing_vessel_and_never_stops() {
        use crate::interfaces::Contact;
        let f = map();
        let grid = LandGrid::from_bytes(&f).unwrap();
        let shield = straight_shield();
        let hold = [false; crate::interfaces::MAX_CONTACTS];
        // Open water in the south-west quarter; the network wants north.
        let p = [100.0, 100.0];
        let mut q = [0.0; ACTIONS];
        q[Action::N.index()] = 1.0;
        let at = |contacts: &[Contact]| {
            let mut obs = Observation {
                position: p,
                ..Observation::default()
            };
            obs.contacts[..contacts.len()].copy_from_slice(contacts);
            obs.contact_count = contacts.len() as u32;
            obs
        };
        let ahead = at(&[Contact {
            position: [100.0, 220.0],
            velocity: [0.0, -2.0],
            radius: 20.0,
            id: 1,
        }]);
        let allowed = allowed_actions(&grid, p, 94.0, Some((&shield, &ahead)));
        assert!(!allowed[Action::N.index()] && allowed.iter().any(|&ok| ok));
        assert_eq!(
            choose_safe(&q, &grid, p, 94.0, Some((&shield, &ahead))),
            choose(&q, &allowed)
        );
        let free = choose_safe(&q, &grid, p, 94.0, Some((&shield, &at(&[]))));
        assert_eq!(free.unwrap().action, Action::N);
        let turned = choose_safe(&q, &grid, p, 94.0, Some((&shield, &ahead))).unwrap();
        assert_ne!(turned.action, Action::N);
        assert!(shield.is_clear(&ahead, turned.action, &hold));
        // Boxed in by vessels all round: still a move, the one with the most clearance.
        let ring: std::vec::Vec<Contact> = Action::ALL
            .iter()
            .map(|a| {
                let (ux, uy) = a.unit();
                Contact {
                    position: [p[0] + ux * 40.0, p[1] + uy * 40.0],
                    velocity: [0.0, 0.0],
                    radius: 20.0,
                    id: a.index() as u32,
                }
            })
            .collect();
        let ring = at(&ring);
        let boxed = choose_safe(&q, &grid, p, 94.0, Some((&shield, &ring))).unwrap();
        let best = Action::ALL
            .iter()
            .map(|&a| shield.clearance(&ring, a, &hold))
            .fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(shield.clearance(&ring, boxed.action, &hold), best);
    }

    #[test]
    fn the_allowed_moves_are_those_the_choice_takes_among_traffic_too() {
        // Where no land-safe move was clear of traffic, every land-safe move was allowed, so
        // the learner's targets bootstrapped from values the vessel never acts on: it takes
        // the move of most clearance.
        use crate::interfaces::Contact;
        let f = map();
        let grid = LandGrid::from_bytes(&f).unwrap();
        let shield = straight_shield();
        let mut rnd = xorshift(0x9E37_79B9_7F4A_7C15);
        let mut boxed_in = 0;
        for _ in 0..3_000 {
            let p = [(rnd() % 600) as f32, (rnd() % 600) as f32];
            let mut obs = Observation {
                position: p,
                ..Observation::default()
            };
            let n = (rnd() % 9) as usize;
            for c in &mut obs.contacts[..n] {
                *c = Contact {
                    position: [
                        p[0] + (rnd() % 200) as f32 - 100.0,
                        p[1] + (rnd() % 200) as f32 - 100.0,
                    ],
                    velocity: [(rnd() % 7) as f32 - 3.0, (rnd() % 7) as f32 - 3.0],
                    radius: 20.0,
                    id: 0,
                };
            }
            obs.contact_count = n as u32;
            let q: [f32; ACTIONS] = core::array::from_fn(|_| (rnd() % 5) as f32);
            let traffic = Some((&shield, &obs));
            let allowed = allowed_actions(&grid, p, 94.0, traffic);
            let turning = shield.may_turn(&grid, &obs);
            boxed_in += usize::from(
                safe_actions(&grid, p, 94.0).iter().any(|&ok| ok)
                    && !Action::ALL
                        .iter()
                        .any(|&a| shield.is_clear(&obs, a, &turning) && allowed[a.index()]),
            );
            assert_eq!(
                choose_safe(&q, &grid, p, 94.0, traffic),
                choose(&q, &allowed),
                "at {p:?} among {:?} with {q:?}",
                obs.contacts()
            );
        }
        assert!(boxed_in > 10, "only {boxed_in} boxed-in cases were drawn");
    }

    #[test]
    fn vessels_whose_course_meets_land_may_turn() {
        use crate::interfaces::Contact;
        let f = map();
        let grid = LandGrid::from_bytes(&f).unwrap();
        let shield = TrafficShield {
            own_radius_m: 10.0,
            speed_mps: 5.0,
            horizon_s: 60.0,
            margin_m: 30.0,
            turn_rate: 0.35,
            turn_lookahead_s: 40.0,
            turn_horizon_s: 20.0,
        };
        let contact = |position: [f32; 2], velocity: [f32; 2]| Contact {
            position,
            velocity,
            radius: 20.0,
            id: 1,
        };
        let mut obs = Observation::default();
        let contacts = [
            // Land (x ≥ 300 m, y ≥ 300 m) 100 m ahead: it will turn.
            contact([250.0, 350.0], [4.0, 0.0]),
            // The same vessel heading away from the shore.
            contact([250.0, 350.0], [-4.0, 0.0]),
            // At anchor by the shore: going nowhere.
            contact([290.0, 350.0], [0.0, 0.0]),
            // Land 200 m ahead: beyond the look-ahead.
            contact([100.0, 350.0], [4.0, 0.0]),
        ];
        obs.contacts[..contacts.len()].copy_from_slice(&contacts);
        obs.contact_count = contacts.len() as u32;
        let turning = shield.may_turn(&grid, &obs);
        assert_eq!(turning[..5], [true, false, false, false, false]);
        let trusting = TrafficShield {
            turn_lookahead_s: 0.0,
            ..shield
        };
        assert!(!trusting.may_turn(&grid, &obs).contains(&true));
    }
}
