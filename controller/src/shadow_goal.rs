//! The shadow goal: where in the local view the vessel is told to go.
//!
//! A goal inside the view is drawn where it is. A goal outside is replaced by its "shadow",
//! the point on the line from the vessel toward it that lies [`SHADOW_MARGIN_CELLS`] cells
//! inside the view's edge (the paper's 3-pixel margin): the network was trained on goals it can
//! see, and the shadow keeps the direction while staying clear of the edge, where the view
//! knows least about what lies beyond.
//!
//! Distances are measured from the centre of the vessel's cell, the view's centre, so the
//! shadow's cell is exactly on the margin square whatever the vessel's place in its cell.

use crate::interfaces::local_view::{SHADOW_MARGIN_CELLS, SHADOW_REACH_CELLS, VIEW_CENTRE};
use crate::interfaces::{Cell, LandGrid};

/// Where the goal is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowGoal {
    /// The point steered for, metres: the goal itself or its shadow.
    pub point: [f32; 2],
    /// Its cell relative to the vessel's: columns east, rows north, each within
    /// ±[`VIEW_CENTRE`] (±[`SHADOW_REACH_CELLS`] for a shadow).
    pub offset: [i32; 2],
    /// Whether the goal lay outside the view.
    pub shadowed: bool,
}

impl ShadowGoal {
    /// The goal's view row (0 north) and column (0 west).
    pub fn view_cell(&self) -> (usize, usize) {
        // Offsets are within ±VIEW_CENTRE by construction; the clamp keeps the index total.
        let c = VIEW_CENTRE as i32;
        let row = (c - self.offset[1]).clamp(0, 2 * c) as usize;
        let col = (c + self.offset[0]).clamp(0, 2 * c) as usize;
        (row, col)
    }
}

/// The shadow of `goal` (metres) for a vessel in cell `vessel` of `grid`.
///
/// ```
/// use vnplv_controller::interfaces::{Cell, LandGrid, LonLat, MapHeader};
/// use vnplv_controller::shadow_goal::shadow_goal;
/// let header = MapHeader { reference: LonLat { lon: 0.0, lat: 0.0 }, bbox: [-1.0, -1.0, 1.0, 1.0],
///     origin: [0.0, 0.0], cell_m: 20.0, width: 8, height: 1 };
/// let payload = [0u8];
/// let mut file = header.encode(&payload).unwrap().to_vec();
/// file.extend_from_slice(&payload);
/// let grid = LandGrid::from_bytes(&file).unwrap();
/// let vessel = Cell { col: 0, row: 0 }; // centre (10, 10)
/// let near = shadow_goal(&grid, vessel, [110.0, 10.0]);
/// assert_eq!((near.offset, near.shadowed), ([5, 0], false));
/// let far = shadow_goal(&grid, vessel, [10.0 + 20.0 * 100.0, 10.0]);
/// assert_eq!((far.offset, far.shadowed), ([22, 0], true)); // 25 − 3 cells east
/// ```
pub fn shadow_goal(grid: &LandGrid<'_>, vessel: Cell, goal: [f32; 2]) -> ShadowGoal {
    let s = f64::from(grid.cell_m());
    let o = grid.header().origin;
    let (gx, gy) = (f64::from(goal[0]), f64::from(goal[1]));
    let dc = libm::floor((gx - f64::from(o[0])) / s) - f64::from(vessel.col);
    let dr = libm::floor((gy - f64::from(o[1])) / s) - f64::from(vessel.row);
    let half = VIEW_CENTRE as f64;
    if dc.abs() <= half && dr.abs() <= half {
        return ShadowGoal {
            point: goal,
            offset: [dc as i32, dr as i32],
            shadowed: false,
        };
    }
    let (cx, cy) = grid.cell_centre(vessel);
    let (vx, vy) = ((gx - f64::from(cx)) / s, (gy - f64::from(cy)) / s);
    let reach = SHADOW_REACH_CELLS as f64;
    // Outside the view means more than 24.5 cells away along one axis: m is never 0.
    let m = vx.abs().max(vy.abs());
    let k = if m > 0.0 { reach / m } else { 0.0 };
    let (px, py) = (vx * k, vy * k);
    let cell = |p: f64| libm::round(p).clamp(-reach, reach) as i32;
    ShadowGoal {
        point: [
            (f64::from(cx) + px * s) as f32,
            (f64::from(cy) + py * s) as f32,
        ],
        offset: [cell(px), cell(py)],
        shadowed: true,
    }
}

const _: () = assert!(SHADOW_REACH_CELLS + SHADOW_MARGIN_CELLS == VIEW_CENTRE);
