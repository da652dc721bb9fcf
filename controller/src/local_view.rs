//! The local-view builder: observation + map + goal → the network's input tensor.
//!
//! The geometry and encoding are the spec in [`crate::interfaces::local_view`]; this is the
//! one implementation of it, used by the controller's step, the trainer and the simulator's
//! evaluation alike. It never allocates and costs a few microseconds: the land channel is
//! copied from the map's bits one 64-bit word per view row.

use crate::interfaces::local_view::{
    CHANNEL_GOAL, CHANNEL_LAND, CHANNEL_OBSTACLES, GOAL, LAND, OBSTACLE, VIEW_AREA, VIEW_CENTRE,
    VIEW_LEN, VIEW_SIZE, index,
};
use crate::interfaces::{Cell, Contact, LandGrid, Observation};
use crate::shadow_goal::{ShadowGoal, shadow_goal};

/// Why no view can be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewError {
    /// The vessel's position is off the map or not finite.
    OffMap,
}

impl core::fmt::Display for ViewError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("the vessel is off the map")
    }
}

impl core::error::Error for ViewError {}

/// Fills `out` with the local view of `obs` steering for `goal` (metres); returns where the
/// goal was drawn.
pub fn build_local_view(
    grid: &LandGrid<'_>,
    obs: &Observation,
    goal: [f32; 2],
    out: &mut [f32; VIEW_LEN],
) -> Result<ShadowGoal, ViewError> {
    let vessel = grid
        .cell_at(obs.position[0], obs.position[1])
        .ok_or(ViewError::OffMap)?;
    fill_land(grid, vessel, out);
    let obstacles = &mut out[CHANNEL_OBSTACLES * VIEW_AREA..(CHANNEL_OBSTACLES + 1) * VIEW_AREA];
    obstacles.fill(0.0);
    for c in obs.contacts() {
        mark_contact(grid, vessel, c, obstacles);
    }
    out[CHANNEL_GOAL * VIEW_AREA..].fill(0.0);
    let shadow = shadow_goal(grid, vessel, goal);
    let (i, j) = shadow.view_cell();
    out[index(CHANNEL_GOAL, i, j)] = GOAL;
    Ok(shadow)
}

/// The eight land values of each byte of map bits, least significant bit first.
static BYTE_CELLS: [[f32; 8]; 256] = byte_cells();

const fn byte_cells() -> [[f32; 8]; 256] {
    let mut t = [[0.0; 8]; 256];
    let mut b = 0;
    while b < 256 {
        let mut k = 0;
        while k < 8 {
            if b & (1 << k) != 0 {
                t[b][k] = LAND;
            }
            k += 1;
        }
        b += 1;
    }
    t
}

fn fill_land(grid: &LandGrid<'_>, vessel: Cell, out: &mut [f32; VIEW_LEN]) {
    let (w, h) = (i64::from(grid.width()), i64::from(grid.height()));
    let stride = grid.header().row_stride();
    let bits = grid.bits();
    let half = VIEW_CENTRE as i64;
    let col0 = i64::from(vessel.col) - half;
    for i in 0..VIEW_SIZE {
        let r = i64::from(vessel.row) + half - i as i64;
        let row = &mut out[index(CHANNEL_LAND, i, 0)..index(CHANNEL_LAND, i, 0) + VIEW_SIZE];
        if r < 0 || r >= h {
            row.fill(LAND);
        } else if col0 >= 0 && col0 + VIEW_SIZE as i64 <= w {
            // 51 bits from bit col0 % 8 span at most 58 bits: one little-endian word. Bytes
            // past the row belong to the next row or the end of the file, and are masked off.
            let base = r as usize * stride + col0 as usize / 8;
            let mut b = [0u8; 8];
            let avail = bits.len().saturating_sub(base).min(8);
            b[..avail].copy_from_slice(&bits[base..base + avail]);
            let word = u64::from_le_bytes(b) >> (col0 % 8);
            // Eight cells per table look-up: plain copies, fast without wide vectors too.
            for (k, cells) in row.chunks_mut(8).enumerate() {
                let byte = ((word >> (8 * k)) & 0xFF) as usize;
                cells.copy_from_slice(&BYTE_CELLS[byte][..cells.len()]);
            }
        } else {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if grid.is_land_cell(col0 + j as i64, r) {
                    LAND
                } else {
                    0.0
                };
            }
        }
    }
}

/// Marks the cells whose centre lies within the contact's radius plus half a cell.
fn mark_contact(grid: &LandGrid<'_>, vessel: Cell, c: &Contact, obstacles: &mut [f32]) {
    let s = grid.cell_m();
    let (vx, vy) = grid.cell_centre(vessel);
    // Cells east and north of the vessel's cell centre.
    let (cx, cy) = ((c.position[0] - vx) / s, (c.position[1] - vy) / s);
    let half = VIEW_CENTRE as f32;
    // Beyond the view the mark is clipped, so a larger radius never costs more than the view.
    let rr = (c.radius / s + 0.5).min(VIEW_SIZE as f32 * 2.0);
    if !(cx.is_finite() && cy.is_finite() && rr.is_finite()) {
        return;
    }
    let lo = |p: f32| libm::ceilf(p - rr).max(-half);
    let hi = |p: f32| libm::floorf(p + rr).min(half);
    let (x0, x1, y0, y1) = (lo(cx), hi(cx), lo(cy), hi(cy));
    if x0 > x1 || y0 > y1 {
        return;
    }
    for dy in (y0 as i32)..=(y1 as i32) {
        for dx in (x0 as i32)..=(x1 as i32) {
            let (ex, ey) = (dx as f32 - cx, dy as f32 - cy);
            if ex * ex + ey * ey <= rr * rr {
                let i = (VIEW_CENTRE as i32 - dy) as usize;
                let j = (VIEW_CENTRE as i32 + dx) as usize;
                if let Some(v) = obstacles.get_mut(i * VIEW_SIZE + j) {
                    *v = OBSTACLE;
                }
            }
        }
    }
}
