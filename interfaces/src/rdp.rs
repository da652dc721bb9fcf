//! Ramer–Douglas–Peucker simplification that never cuts across land.
//!
//! Plain RDP keeps a chord whenever every dropped point lies within ε of it, and so cuts the
//! corners of headlands. Here a chord is kept only if, besides, it stays in water by the land
//! raster's exact cell walk; otherwise the range is split at its farthest point like any other.
//! `geo`'s `Simplify` knows nothing of land and needs `alloc`, hence this file. The recursion
//! is an explicit stack of fixed capacity, so it runs in the controller without a heap.

use heapless::Vec;

use crate::LandGrid;

/// Why a path could not be simplified.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimplifyError {
    /// The output or the stack cannot hold the path.
    Capacity {
        /// The points in the path.
        points: usize,
        /// The buffers' capacity.
        capacity: usize,
    },
}

impl core::fmt::Display for SimplifyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SimplifyError::Capacity { points, capacity } => {
                write!(
                    f,
                    "a path of {points} points exceeds the capacity of {capacity}"
                )
            }
        }
    }
}

impl core::error::Error for SimplifyError {}

/// Writes into `out` the points of `path` that land-safe RDP with tolerance `epsilon_m` keeps,
/// in order; the first and last points are always kept. `stack` is scratch.
///
/// Two consecutive points of `path` are trusted to be joined by water (they are the planner's
/// edges); any longer chord is kept only if the corridor `clearance_m` either side of it is
/// water ([`LandGrid::corridor_is_water`]).
pub fn simplify_in_water<const N: usize>(
    path: &[[f32; 2]],
    epsilon_m: f32,
    clearance_m: f32,
    grid: &LandGrid<'_>,
    stack: &mut Vec<(u16, u16), N>,
    out: &mut Vec<[f32; 2], N>,
) -> Result<(), SimplifyError> {
    out.clear();
    stack.clear();
    if path.len() > N || path.len() > usize::from(u16::MAX) {
        return Err(SimplifyError::Capacity {
            points: path.len(),
            capacity: N,
        });
    }
    let Some((&first, _)) = path.split_first() else {
        return Ok(());
    };
    // Capacity is checked above, so these pushes cannot fail.
    let _ = out.push(first);
    if path.len() == 1 {
        return Ok(());
    }
    let _ = stack.push((0, (path.len() - 1) as u16));
    while let Some((a, b)) = stack.pop() {
        let (pa, pb) = (path[usize::from(a)], path[usize::from(b)]);
        let mut far = (0.0f32, a);
        for i in a + 1..b {
            let d = segment_distance(path[usize::from(i)], pa, pb);
            if d > far.0 {
                far = (d, i);
            }
        }
        let adjacent = b == a + 1;
        let keep_chord = adjacent
            || (far.0 <= epsilon_m
                && grid.corridor_is_water((pa[0], pa[1]), (pb[0], pb[1]), clearance_m));
        if keep_chord {
            let _ = out.push(pb);
        } else {
            // With every point at distance 0 the farthest is still `a`; split in the middle.
            let split = if far.1 == a { a + (b - a) / 2 } else { far.1 };
            // Right half below left half: the left one is popped, and emitted, first.
            let _ = stack.push((split, b));
            let _ = stack.push((a, split));
        }
    }
    Ok(())
}

/// Distance from `p` to the segment `a`–`b`, metres.
pub fn segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    libm::sqrtf(qx * qx + qy * qy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;

    /// Path around a single land cell at (4, 4) (metres 40..50), bending by less than ε.
    #[test]
    fn keeps_the_bend_that_plain_rdp_would_cut_across_land() {
        let map = fixtures::map(10, 10, |c, r| (c, r) == (4, 4));
        let grid = LandGrid::from_bytes(&map).unwrap();
        let path = [[5.0, 5.0], [52.0, 38.0], [95.0, 95.0]];
        let mut stack = Vec::<(u16, u16), 8>::new();
        let mut out = Vec::<[f32; 2], 8>::new();
        // Plain RDP with ε = 20 m would drop the middle point: it is 10 m off the chord.
        assert!(segment_distance(path[1], path[0], path[2]) < 20.0);
        assert!(!grid.segment_is_water((5.0, 5.0), (95.0, 95.0)));
        simplify_in_water(&path, 20.0, 0.0, &grid, &mut stack, &mut out).unwrap();
        assert_eq!(out.as_slice(), &path);
        // Without the land cell the chord is kept.
        let open = fixtures::map(10, 10, |_, _| false);
        let grid = LandGrid::from_bytes(&open).unwrap();
        simplify_in_water(&path, 20.0, 0.0, &grid, &mut stack, &mut out).unwrap();
        assert_eq!(out.as_slice(), &[path[0], path[2]]);
    }

    #[test]
    fn keeps_ends_and_far_points_and_knows_its_capacity() {
        let open = fixtures::map(10, 10, |_, _| false);
        let grid = LandGrid::from_bytes(&open).unwrap();
        let path = [
            [5.0, 5.0],
            [10.0, 5.0],
            [15.0, 50.0],
            [20.0, 5.0],
            [25.0, 5.0],
        ];
        let mut stack = Vec::<(u16, u16), 5>::new();
        let mut out = Vec::<[f32; 2], 5>::new();
        // (10, 5) is 4.9 m off the chord to the peak: inside ε = 10 m, dropped.
        simplify_in_water(&path, 10.0, 0.0, &grid, &mut stack, &mut out).unwrap();
        assert_eq!(out.as_slice(), &[path[0], path[2], path[4]]);
        simplify_in_water(&path, 1.0, 0.0, &grid, &mut stack, &mut out).unwrap();
        assert_eq!(out.as_slice(), &path);
        simplify_in_water(&path[..1], 1.0, 0.0, &grid, &mut stack, &mut out).unwrap();
        assert_eq!(out.as_slice(), &[path[0]]);
        let mut small = Vec::<[f32; 2], 4>::new();
        let mut small_stack = Vec::<(u16, u16), 4>::new();
        assert_eq!(
            simplify_in_water(&path, 1.0, 0.0, &grid, &mut small_stack, &mut small),
            Err(SimplifyError::Capacity {
                points: 5,
                capacity: 4
            })
        );
    }

    #[test]
    fn repeated_points_do_not_loop() {
        let open = fixtures::map(10, 10, |_, _| false);
        let grid = LandGrid::from_bytes(&open).unwrap();
        let path = [[5.0, 5.0]; 6];
        let mut stack = Vec::<(u16, u16), 6>::new();
        let mut out = Vec::<[f32; 2], 6>::new();
        simplify_in_water(&path, 1.0, 0.0, &grid, &mut stack, &mut out).unwrap();
        assert_eq!(out.as_slice(), &[[5.0, 5.0], [5.0, 5.0]]);
    }
}
