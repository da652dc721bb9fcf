//! The cells a straight segment passes through, exactly (Amanatides & Woo's traversal).
//!
//! Sampling a segment every half cell can step over the corner of a land cell; this walk
//! visits every cell whose interior the segment enters, in order, and where it passes exactly
//! through a corner it visits both cells beside the corner too, so a land-safety check built on
//! it is conservative.

use libm::floor;

/// Calls `visit(col, row)` for every cell the segment from `a` to `b` touches, in order from
/// `a`; the coordinates are in cells (metres divided by the cell size, from the grid origin).
/// Stops early, returning `false`, as soon as `visit` returns `false`; returns `true` once the
/// whole segment is walked. A non-finite end point visits nothing and returns `false`.
///
/// ```
/// use vnplv_interfaces::grid_walk::walk_cells;
/// let mut cells = Vec::new();
/// assert!(walk_cells((0.5, 0.5), (2.5, 1.5), |c, r| { cells.push((c, r)); true }));
/// assert_eq!(cells, [(0, 0), (1, 0), (1, 1), (2, 1)]);
/// ```
pub fn walk_cells(a: (f64, f64), b: (f64, f64), mut visit: impl FnMut(i64, i64) -> bool) -> bool {
    let finite = [a.0, a.1, b.0, b.1]
        .iter()
        .all(|v| v.is_finite() && v.abs() < 1e15);
    if !finite {
        return false;
    }
    let (mut cx, mut cy) = (floor(a.0) as i64, floor(a.1) as i64);
    let (ex, ey) = (floor(b.0) as i64, floor(b.1) as i64);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let axis = |d: f64, start: f64, cell: i64| -> (i64, f64, f64) {
        if d > 0.0 {
            (1, (cell as f64 + 1.0 - start) / d, 1.0 / d)
        } else if d < 0.0 {
            (-1, (start - cell as f64) / -d, -1.0 / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (sx, mut tx, tdx) = axis(dx, a.0, cx);
    let (sy, mut ty, tdy) = axis(dy, a.1, cy);
    if !visit(cx, cy) {
        return false;
    }
    // The walk ends at the last boundary crossed at or before the end point (t ≤ 1): a segment
    // ending exactly on a cell edge touches the cell beyond, and nothing further. The count
    // bounds the loop even if rounding misplaced a crossing; the end cell is visited below.
    let steps = (ex - cx).unsigned_abs() + (ey - cy).unsigned_abs() + 4;
    for _ in 0..steps {
        if (cx, cy) == (ex, ey) || tx.min(ty) > 1.0 {
            break;
        }
        if tx < ty {
            cx += sx;
            tx += tdx;
        } else if ty < tx {
            cy += sy;
            ty += tdy;
        } else {
            if !visit(cx + sx, cy) || !visit(cx, cy + sy) {
                return false;
            }
            cx += sx;
            cy += sy;
            tx += tdx;
            ty += tdy;
        }
        if !visit(cx, cy) {
            return false;
        }
    }
    if (cx, cy) != (ex, ey) {
        return visit(ex, ey);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::vec::Vec;

    fn cells(a: (f64, f64), b: (f64, f64)) -> Vec<(i64, i64)> {
        let mut v = Vec::new();
        assert!(walk_cells(a, b, |c, r| {
            v.push((c, r));
            true
        }));
        v
    }

    #[test]
    fn a_point_is_its_cell() {
        assert_eq!(cells((3.2, -1.5), (3.7, -1.1)), [(3, -2)]);
    }

    #[test]
    fn an_exact_diagonal_visits_the_corner_neighbours() {
        assert_eq!(
            cells((0.5, 0.5), (1.5, 1.5)),
            [(0, 0), (1, 0), (0, 1), (1, 1)]
        );
    }

    #[test]
    fn westward_and_southward_walks() {
        assert_eq!(cells((2.5, 0.5), (0.5, 0.5)), [(2, 0), (1, 0), (0, 0)]);
        assert_eq!(cells((0.5, 0.5), (0.5, -1.5)), [(0, 0), (0, -1), (0, -2)]);
    }

    #[test]
    fn a_segment_ending_on_a_corner_goes_no_further() {
        // Found by the route tests: the walk ran past (3, 1) into row −1.
        let v = cells((1.0, 3.0), (3.0, 1.0));
        assert!(
            v.iter()
                .all(|&(c, r)| (1..=3).contains(&c) && (0..=3).contains(&r)),
            "{v:?}"
        );
        assert!(v.contains(&(3, 1)) && v.contains(&(2, 2)));
    }

    #[test]
    fn stops_when_told_and_refuses_non_finite() {
        let mut n = 0;
        assert!(!walk_cells((0.5, 0.5), (9.5, 0.5), |_, _| {
            n += 1;
            n < 3
        }));
        assert_eq!(n, 3);
        assert!(!walk_cells((f64::NAN, 0.0), (1.0, 1.0), |_, _| true));
    }

    proptest! {
        #[test]
        fn every_point_of_the_segment_is_in_a_visited_cell(
            ax in -50.0f64..50.0, ay in -50.0f64..50.0, bx in -50.0f64..50.0, by in -50.0f64..50.0,
        ) {
            let v = cells((ax, ay), (bx, by));
            for i in 0..=500 {
                let t = i as f64 / 500.0;
                let p = (floor(ax + t * (bx - ax)) as i64, floor(ay + t * (by - ay)) as i64);
                prop_assert!(v.contains(&p), "{p:?} missing from {v:?}");
            }
            // Consecutive cells are neighbours: the walk never jumps.
            for w in v.windows(2) {
                prop_assert!((w[0].0 - w[1].0).abs() <= 1 && (w[0].1 - w[1].1).abs() <= 1);
            }
        }
    }
}
