//! The local-view builder: observation + map + goal → the network's input.
//!
//! The geometry and encoding are the spec in [`crate::interfaces::local_view`]; this is the
//! one implementation of it, used by the controller's step, the trainer and the simulator's
//! evaluation alike. Every channel of the view is binary, so it is built as bits first
//! ([`ViewBits`], 1.2 KiB: the land channel is the map's bits, one 64-bit word per view row);
//! [`build_local_view`] expands them into the `f32` tensor of the spec, and the fixed-size
//! kernel reads the bits directly, which spares the step writing and re-reading 31 KiB. It
//! never allocates.

use crate::interfaces::local_view::{
    CHANNEL_GOAL, CHANNEL_LAND, CHANNEL_OBSTACLES, CHANNELS, GOAL, LAND, OBSTACLE, VIEW_CENTRE,
    VIEW_LEN, VIEW_SIZE,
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

// The bits stand for ones in every channel; the kernel's binary path relies on it too.
const _: () = assert!(LAND == 1.0 && OBSTACLE == 1.0 && GOAL == 1.0);
// A view row fits one word.
const _: () = assert!(VIEW_SIZE <= 64);

/// The local view as bits: bit `j` of [`ViewBits::rows`]`()[c][i]` is view value `(c, i, j)`
/// of the spec (1 where set, 0 elsewhere).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViewBits([[u64; VIEW_SIZE]; CHANNELS]);

impl ViewBits {
    /// A view of zeros (no land, no obstacle, no goal).
    pub const fn empty() -> Self {
        Self([[0; VIEW_SIZE]; CHANNELS])
    }

    /// Each channel's rows, north first; bit `j` is column `j`, west first.
    pub fn rows(&self) -> &[[u64; VIEW_SIZE]; CHANNELS] {
        &self.0
    }

    /// Whether view value `(channel, i, j)` is 1 (false off the view).
    pub fn get(&self, channel: usize, i: usize, j: usize) -> bool {
        j < VIEW_SIZE
            && self
                .0
                .get(channel)
                .and_then(|c| c.get(i))
                .is_some_and(|row| row >> j & 1 == 1)
    }

    /// The `f32` tensor of the spec.
    ///
    /// ```
    /// use vnplv_controller::local_view::ViewBits;
    /// use vnplv_controller::interfaces::local_view::VIEW_LEN;
    /// let mut out = [0.5f32; VIEW_LEN];
    /// ViewBits::empty().to_tensor(&mut out);
    /// assert!(out.iter().all(|&v| v == 0.0));
    /// ```
    pub fn to_tensor(&self, out: &mut [f32; VIEW_LEN]) {
        for (row, &bits) in out.chunks_exact_mut(VIEW_SIZE).zip(self.0.as_flattened()) {
            for (k, cells) in row.chunks_mut(8).enumerate() {
                let byte = ((bits >> (8 * k)) & 0xFF) as usize;
                cells.copy_from_slice(&BYTE_ONES[byte][..cells.len()]);
            }
        }
    }
}

impl Default for ViewBits {
    fn default() -> Self {
        Self::empty()
    }
}

/// Fills `out` with the local view of `obs` steering for `goal` (metres); returns where the
/// goal was drawn.
pub fn build_local_view(
    grid: &LandGrid<'_>,
    obs: &Observation,
    goal: [f32; 2],
    out: &mut [f32; VIEW_LEN],
) -> Result<ShadowGoal, ViewError> {
    let mut bits = ViewBits::empty();
    let shadow = build_view_bits(grid, obs, goal, &mut bits)?;
    bits.to_tensor(out);
    Ok(shadow)
}

/// [`build_local_view`] as bits: what the controller's step and the fixed-size kernel use.
/// On error `out` is left unchanged.
pub fn build_view_bits(
    grid: &LandGrid<'_>,
    obs: &Observation,
    goal: [f32; 2],
    out: &mut ViewBits,
) -> Result<ShadowGoal, ViewError> {
    let vessel = grid
        .cell_at(obs.position[0], obs.position[1])
        .ok_or(ViewError::OffMap)?;
    fill_land(grid, vessel, &mut out.0[CHANNEL_LAND]);
    let obstacles = &mut out.0[CHANNEL_OBSTACLES];
    *obstacles = [0; VIEW_SIZE];
    for c in obs.contacts() {
        mark_contact(grid, vessel, c, obstacles);
    }
    let shadow = shadow_goal(grid, vessel, goal);
    let (i, j) = shadow.view_cell();
    let goal_rows = &mut out.0[CHANNEL_GOAL];
    *goal_rows = [0; VIEW_SIZE];
    if let (Some(row), true) = (goal_rows.get_mut(i), j < VIEW_SIZE) {
        *row |= 1 << j;
    }
    Ok(shadow)
}

/// The eight ones and zeros of each byte of bits, least significant bit first.
static BYTE_ONES: [[f32; 8]; 256] = byte_ones();

const fn byte_ones() -> [[f32; 8]; 256] {
    let mut t = [[0.0; 8]; 256];
    let mut b = 0;
    while b < 256 {
        let mut k = 0;
        while k < 8 {
            if b & (1 << k) != 0 {
                t[b][k] = 1.0;
            }
            k += 1;
        }
        b += 1;
    }
    t
}

/// The view's land rows: the map's bits, off-map cells as land.
fn fill_land(grid: &LandGrid<'_>, vessel: Cell, rows: &mut [u64; VIEW_SIZE]) {
    const ALL: u64 = (1 << VIEW_SIZE) - 1;
    let (w, h) = (i64::from(grid.width()), i64::from(grid.height()));
    let stride = grid.header().row_stride();
    let bits = grid.bits();
    let half = VIEW_CENTRE as i64;
    let col0 = i64::from(vessel.col) - half;
    for (i, out) in rows.iter_mut().enumerate() {
        let r = i64::from(vessel.row) + half - i as i64;
        *out = if r < 0 || r >= h {
            ALL
        } else if col0 >= 0 && col0 + VIEW_SIZE as i64 <= w {
            // 8 bytes from the view's first column: 64 − 7 ≥ 51 bits after the shift.
            let base = r as usize * stride + col0 as usize / 8;
            let mut b = [0u8; 8];
            let avail = bits.len().saturating_sub(base).min(8);
            if let Some(src) = bits.get(base..base + avail) {
                b[..avail].copy_from_slice(src);
            }
            (u64::from_le_bytes(b) >> (col0 % 8)) & ALL
        } else {
            (0..VIEW_SIZE).fold(0, |m, j| {
                m | u64::from(grid.is_land_cell(col0 + j as i64, r)) << j
            })
        };
    }
}

/// Sets the obstacle bits of one contact: every cell whose centre lies within its hull radius
/// plus half a cell.
fn mark_contact(grid: &LandGrid<'_>, vessel: Cell, c: &Contact, obstacles: &mut [u64; VIEW_SIZE]) {
    let s = grid.cell_m();
    let (vx, vy) = grid.cell_centre(vessel);
    // Cells east and north of the vessel's cell centre.
    let (cx, cy) = ((c.position[0] - vx) / s, (c.position[1] - vy) / s);
    let half = VIEW_CENTRE as f32;
    // Not capped: a hull far wider than the view can still cover all of it (a cap of two
    // views left such a contact unmarked once its centre was farther). The loops below are
    // clipped to the view, so a larger radius never costs more than the view.
    let rr = c.radius / s + 0.5;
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
                if let (Some(row), true) = (obstacles.get_mut(i), j < VIEW_SIZE) {
                    *row |= 1 << j;
                }
            }
        }
    }
}
