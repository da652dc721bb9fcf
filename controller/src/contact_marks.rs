//! How contacts are drawn into the local view: their hulls now (the obstacles channel), and
//! the motion channels of local view v2 ([`crate::interfaces::local_view::Motion`]).
//!
//! Everything is in view cells, measured from the centre of the vessel's cell (x east, y
//! north), and only cells inside the view are ever visited, so a contact costs at most the
//! cells its mark covers, however large or far it is.

use crate::interfaces::Contact;
use crate::interfaces::local_view::{
    DECISION_S, Motion, OWN_HULL_M, OWN_SPEED_MPS, SWEEP_S, VIEW_CENTRE, VIEW_SIZE, ZONE_MARGIN_M,
};

/// A contact as the marks see it: cells and cells per second from the vessel's cell centre.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellContact {
    /// Position, cells east and north of the vessel's cell centre.
    pub p: [f32; 2],
    /// Velocity, cells per second.
    pub v: [f32; 2],
    /// Hull radius, cells.
    pub r: f32,
}

impl CellContact {
    /// `c` seen from the cell centre `centre` of a map of `cell_m` cells; `None` when a field
    /// is not finite (a valid observation has none).
    pub fn new(c: &Contact, centre: [f32; 2], cell_m: f32) -> Option<Self> {
        let k = CellContact {
            p: [
                (c.position[0] - centre[0]) / cell_m,
                (c.position[1] - centre[1]) / cell_m,
            ],
            v: [c.velocity[0] / cell_m, c.velocity[1] / cell_m],
            r: c.radius / cell_m,
        };
        let all = [k.p[0], k.p[1], k.v[0], k.v[1], k.r];
        all.iter().all(|x| x.is_finite()).then_some(k)
    }

    fn at(&self, t: f32) -> [f32; 2] {
        [self.p[0] + self.v[0] * t, self.p[1] + self.v[1] * t]
    }
}

/// The contact's hull now: every cell whose centre lies within its radius plus half a cell.
pub(crate) fn mark_hull(c: &CellContact, rows: &mut [u64; VIEW_SIZE]) {
    mark_capsule(c.p, c.p, c.r + 0.5, rows);
}

/// Motion channel `m` of one contact on a map of `cell_m` cells.
pub(crate) fn mark_motion(m: Motion, c: &CellContact, cell_m: f32, rows: &mut [u64; VIEW_SIZE]) {
    match m {
        Motion::Next => {
            let p = c.at(DECISION_S);
            mark_capsule(p, p, c.r + 0.5, rows);
        }
        Motion::Swept => mark_capsule(c.p, c.at(SWEEP_S), c.r + 0.5, rows),
        Motion::Zone => mark_zone(c, OWN_SPEED_MPS / cell_m, zone_radius(c, cell_m), rows),
    }
}

/// The meeting distance of the zone channel, cells: both hulls and the margin.
fn zone_radius(c: &CellContact, cell_m: f32) -> f32 {
    c.r + (OWN_HULL_M + ZONE_MARGIN_M) / cell_m
}

/// Sets every view cell whose centre lies within `rr` of the segment `a`–`b`.
///
/// A segment of zero length is a disc, computed exactly as the obstacles channel of local
/// view v1 always was (the same comparisons in the same order), so v1 policies see the same
/// bits.
fn mark_capsule(a: [f32; 2], b: [f32; 2], rr: f32, rows: &mut [u64; VIEW_SIZE]) {
    let half = VIEW_CENTRE as f32;
    if !(rr.is_finite() && a.iter().chain(&b).all(|v| v.is_finite())) {
        return;
    }
    let lo = |p: f32, q: f32| libm::ceilf(p.min(q) - rr).max(-half);
    let hi = |p: f32, q: f32| libm::floorf(p.max(q) + rr).min(half);
    let (x0, x1, y0, y1) = (
        lo(a[0], b[0]),
        hi(a[0], b[0]),
        lo(a[1], b[1]),
        hi(a[1], b[1]),
    );
    if x0 > x1 || y0 > y1 {
        return;
    }
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    for dy in (y0 as i32)..=(y1 as i32) {
        for dx in (x0 as i32)..=(x1 as i32) {
            let (px, py) = (dx as f32, dy as f32);
            // The nearest point of the segment: its start for a disc.
            let (nx, ny) = if len2 > 0.0 {
                let t = (((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / len2).clamp(0.0, 1.0);
                (a[0] + ab[0] * t, a[1] + ab[1] * t)
            } else {
                (a[0], a[1])
            };
            let (ex, ey) = (px - nx, py - ny);
            if ex * ex + ey * ey <= rr * rr {
                set(rows, dx, dy);
            }
        }
    }
}

/// The collision zone of one contact: the cells `x` for which the vessel, sailing straight
/// from the view's centre at `speed` cells a second, reaches `x` at `t = |x| / speed` with the
/// contact, holding its course, within `reach` cells of it.
///
/// The cells tested are bounded first by sampling the contact's track at the times the
/// vessel covers half a cell: a cell of the zone has a sample within `reach` plus the slack a
/// half-step allows, so the bound misses none (see the inline argument), and a contact costs
/// about 70 samples and the cells near the stretch of its track where the two could meet.
fn mark_zone(c: &CellContact, speed: f32, reach: f32, rows: &mut [u64; VIEW_SIZE]) {
    if !(speed > 0.0 && reach.is_finite() && reach > 0.0) {
        return;
    }
    let half = VIEW_CENTRE as f32;
    // The view's corner, plus a cell: no cell of the view is reached later than this.
    let t_max = (core::f32::consts::SQRT_2 * half + 1.0) / speed;
    let dt = 0.5 / speed;
    let steps = libm::ceilf(t_max / dt) as i32;
    let v_abs = libm::sqrtf(c.v[0] * c.v[0] + c.v[1] * c.v[1]);
    // Between a cell's own time t* and its nearest sample (at most dt/2 away) the contact moves
    // at most |v|·dt/2 and the vessel's reach s·t changes by s·dt/2: a zone cell's sample is
    // within `reach + slack` of both the cell and the circle of radius s·t.
    let slack = 0.5 * dt * (speed + v_abs);
    let near = reach + slack;
    let (mut x0, mut x1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for k in 0..=steps {
        let t = k as f32 * dt;
        let p = c.at(t);
        let d = libm::sqrtf(p[0] * p[0] + p[1] * p[1]);
        if (d - speed * t).abs() <= near {
            x0 = x0.min(p[0] - near);
            x1 = x1.max(p[0] + near);
            y0 = y0.min(p[1] - near);
            y1 = y1.max(p[1] + near);
        }
    }
    let (x0, x1) = (libm::ceilf(x0).max(-half), libm::floorf(x1).min(half));
    let (y0, y1) = (libm::ceilf(y0).max(-half), libm::floorf(y1).min(half));
    if !(x0 <= x1 && y0 <= y1) {
        return;
    }
    let r2 = reach * reach;
    for dy in (y0 as i32)..=(y1 as i32) {
        for dx in (x0 as i32)..=(x1 as i32) {
            let (px, py) = (dx as f32, dy as f32);
            let t = libm::sqrtf(px * px + py * py) / speed;
            let p = c.at(t);
            let (ex, ey) = (p[0] - px, p[1] - py);
            if ex * ex + ey * ey <= r2 {
                set(rows, dx, dy);
            }
        }
    }
}

/// Sets the bit of the cell `dx` east and `dy` north of the view's centre; nothing off the
/// view.
fn set(rows: &mut [u64; VIEW_SIZE], dx: i32, dy: i32) {
    let c = VIEW_CENTRE as i32;
    let (i, j) = (c - dy, c + dx);
    if let (Ok(i), Ok(j)) = (usize::try_from(i), usize::try_from(j))
        && let (Some(row), true) = (rows.get_mut(i), j < VIEW_SIZE)
    {
        *row |= 1 << j;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(p: [f32; 2], v: [f32; 2], r: f32) -> CellContact {
        CellContact { p, v, r }
    }

    fn get(rows: &[u64; VIEW_SIZE], dx: i32, dy: i32) -> bool {
        let c = VIEW_CENTRE as i32;
        rows[(c - dy) as usize] >> (c + dx) & 1 == 1
    }

    /// Every cell of the view by the zone's definition, without the sampled bound.
    fn zone_by_definition(c: &CellContact, speed: f32, reach: f32) -> [u64; VIEW_SIZE] {
        let mut rows = [0; VIEW_SIZE];
        let h = VIEW_CENTRE as i32;
        for dy in -h..=h {
            for dx in -h..=h {
                let (px, py) = (dx as f32, dy as f32);
                let p = c.at(libm::sqrtf(px * px + py * py) / speed);
                let (ex, ey) = (p[0] - px, p[1] - py);
                if ex * ex + ey * ey <= reach * reach {
                    set(&mut rows, dx, dy);
                }
            }
        }
        rows
    }

    #[test]
    fn the_sampled_bound_misses_no_cell_of_the_zone() {
        // Seeded scenes of contacts of every speed (slower and faster than the vessel) and
        // heading, near and far.
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f32 / (1u64 << 53) as f32
        };
        let mut marked = 0;
        for _ in 0..2_000 {
            let c = contact(
                [rnd() * 80.0 - 40.0, rnd() * 80.0 - 40.0],
                [rnd() * 0.8 - 0.4, rnd() * 0.8 - 0.4],
                rnd() * 2.0,
            );
            let (speed, reach) = (0.25, c.r + 2.0);
            let mut rows = [0; VIEW_SIZE];
            mark_zone(&c, speed, reach, &mut rows);
            let want = zone_by_definition(&c, speed, reach);
            assert_eq!(rows, want, "{c:?}");
            marked += rows.iter().map(|r| r.count_ones()).sum::<u32>();
        }
        assert!(marked > 10_000, "only {marked} zone cells drawn");
    }

    #[test]
    fn a_head_on_contact_marks_where_the_two_would_meet() {
        // 300 m north (15 cells of 20 m), coming south at 2 m/s; the vessel sails at 5 m/s:
        // heading north they meet 214 m out (10.7 cells), and the zone spans 60 m either side
        // of that over a closing speed of 7 m/s: cells 8.6 to 12.9 north.
        let c = contact([0.0, 15.0], [0.0, -0.1], 1.0);
        let mut rows = [0; VIEW_SIZE];
        mark_zone(&c, 0.25, 3.0, &mut rows);
        let north: std::vec::Vec<i32> = (0..=25).filter(|&dy| get(&rows, 0, dy)).collect();
        assert_eq!(north, [9, 10, 11, 12]);
        // Sailing away south it is never met.
        assert!((1..=25).all(|dy| !get(&rows, 0, -dy)));
    }

    #[test]
    fn a_still_contact_is_its_disc_grown_by_the_meeting_distance() {
        let c = contact([6.0, -4.0], [0.0, 0.0], 1.0);
        let mut zone = [0; VIEW_SIZE];
        mark_zone(&c, 0.25, 2.5, &mut zone);
        let mut disc = [0; VIEW_SIZE];
        mark_capsule(c.p, c.p, 2.5, &mut disc);
        assert_eq!(zone, disc);
    }

    #[test]
    fn a_swept_hull_covers_its_track_and_a_disc_stays_a_disc() {
        let mut swept = [0; VIEW_SIZE];
        mark_capsule([-10.0, 0.0], [10.0, 0.0], 1.0, &mut swept);
        assert!((-10..=10).all(|dx| get(&swept, dx, 0) && get(&swept, dx, 1)));
        assert!(!get(&swept, 0, 2) && !get(&swept, 12, 0));
        // Off the view's edge, nothing, and no panic.
        let mut far = [0; VIEW_SIZE];
        mark_capsule([1e6, 1e6], [1e6, -1e6], 3.0, &mut far);
        mark_capsule([f32::NAN, 0.0], [0.0, 0.0], 3.0, &mut far);
        mark_zone(
            &contact([f32::INFINITY, 0.0], [0.0, 0.0], 1.0),
            0.25,
            3.0,
            &mut far,
        );
        assert_eq!(far, [0; VIEW_SIZE]);
    }
}
