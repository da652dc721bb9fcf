//! The local-view builder: observation + map + goal → the network's input.
//!
//! The geometry and encoding are the spec in [`crate::interfaces::local_view`]; this is the
//! one implementation of it, used by the controller's step, the trainer and the simulator's
//! evaluation alike. Every channel of the view is binary, so it is built as bits first
//! ([`ViewBits`], 1.2 KiB: the land channel is the map's bits, one 64-bit word per view row);
//! [`build_local_view`] expands them into the `f32` tensor of the spec, and the fixed-size
//! kernel reads the bits directly, which spares the step writing and re-reading 31 KiB. It
//! never allocates.

use crate::contact_marks::{CellContact, mark_hull, mark_motion};
use crate::interfaces::local_view::{
    BASE_CHANNELS, CHANNEL_GOAL, CHANNEL_LAND, CHANNEL_OBSTACLES, GOAL, LAND, MAX_CHANNELS,
    OBSTACLE, VIEW_CENTRE, VIEW_SIZE, ViewLayout,
};
use crate::interfaces::{Cell, LandGrid, Observation};
use crate::shadow_goal::{ShadowGoal, shadow_goal};

/// Why no view can be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewError {
    /// The vessel's position is off the map or not finite.
    OffMap,
    /// The tensor given is shorter than the layout's view.
    ShortBuffer {
        /// Values the view has.
        needed: usize,
        /// Values the buffer holds.
        got: usize,
    },
}

impl core::fmt::Display for ViewError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::OffMap => f.write_str("the vessel is off the map"),
            Self::ShortBuffer { needed, got } => {
                write!(
                    f,
                    "a view of {needed} values does not fit a buffer of {got}"
                )
            }
        }
    }
}

impl core::error::Error for ViewError {}

// The bits stand for ones in every channel; the kernel's binary path relies on it too.
const _: () = assert!(LAND == 1.0 && OBSTACLE == 1.0 && GOAL == 1.0);
// A view row fits one word.
const _: () = assert!(VIEW_SIZE <= 64);

/// The local view as bits: bit `j` of [`ViewBits::rows`]`()[c][i]` is view value `(c, i, j)`
/// of the spec (1 where set, 0 elsewhere), for the channels of its [`ViewLayout`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViewBits {
    rows: [[u64; VIEW_SIZE]; MAX_CHANNELS],
    layout: ViewLayout,
}

impl ViewBits {
    /// A view of zeros (no land, no obstacle, no goal) of `layout`.
    pub const fn empty(layout: ViewLayout) -> Self {
        Self {
            rows: [[0; VIEW_SIZE]; MAX_CHANNELS],
            layout,
        }
    }

    /// The layout: which channels the view has.
    pub fn layout(&self) -> ViewLayout {
        self.layout
    }

    /// Each channel's rows, north first; bit `j` is column `j`, west first.
    pub fn rows(&self) -> &[[u64; VIEW_SIZE]] {
        self.rows.get(..self.layout.channels()).unwrap_or(&[])
    }

    /// Whether view value `(channel, i, j)` is 1 (false off the view).
    pub fn get(&self, channel: usize, i: usize, j: usize) -> bool {
        j < VIEW_SIZE
            && self
                .rows()
                .get(channel)
                .and_then(|c| c.get(i))
                .is_some_and(|row| row >> j & 1 == 1)
    }

    /// Writes the `f32` tensor of the spec into the first [`ViewLayout::len`] values of
    /// `out`; a shorter `out` is an error and is left unchanged.
    ///
    /// ```
    /// use vnplv_controller::local_view::ViewBits;
    /// use vnplv_controller::interfaces::local_view::ViewLayout;
    /// let layout = ViewLayout::DEFAULT;
    /// let mut out = vec![0.5f32; layout.len()];
    /// ViewBits::empty(layout).to_tensor(&mut out).unwrap();
    /// assert!(out.iter().all(|&v| v == 0.0));
    /// assert!(ViewBits::empty(layout).to_tensor(&mut out[1..]).is_err());
    /// ```
    pub fn to_tensor(&self, out: &mut [f32]) -> Result<(), ViewError> {
        let (needed, got) = (self.layout.len(), out.len());
        let out = out
            .get_mut(..needed)
            .ok_or(ViewError::ShortBuffer { needed, got })?;
        for (row, &bits) in out
            .chunks_exact_mut(VIEW_SIZE)
            .zip(self.rows().as_flattened())
        {
            for (k, cells) in row.chunks_mut(8).enumerate() {
                let byte = ((bits >> (8 * k)) & 0xFF) as usize;
                cells.copy_from_slice(&BYTE_ONES[byte][..cells.len()]);
            }
        }
        Ok(())
    }
}

impl Default for ViewBits {
    fn default() -> Self {
        Self::empty(ViewLayout::SNAPSHOT)
    }
}

/// Fills the first [`ViewLayout::len`] values of `out` with the local view of `layout` of
/// `obs` steering for `goal` (metres); returns where the goal was drawn.
pub fn build_local_view(
    grid: &LandGrid<'_>,
    obs: &Observation,
    goal: [f32; 2],
    layout: ViewLayout,
    out: &mut [f32],
) -> Result<ShadowGoal, ViewError> {
    if out.len() < layout.len() {
        return Err(ViewError::ShortBuffer {
            needed: layout.len(),
            got: out.len(),
        });
    }
    let mut bits = ViewBits::empty(layout);
    let shadow = build_view_bits(grid, obs, goal, layout, &mut bits)?;
    bits.to_tensor(out)?;
    Ok(shadow)
}

/// [`build_local_view`] as bits: what the controller's step and the fixed-size kernel use.
/// On error `out` is left unchanged.
pub fn build_view_bits(
    grid: &LandGrid<'_>,
    obs: &Observation,
    goal: [f32; 2],
    layout: ViewLayout,
    out: &mut ViewBits,
) -> Result<ShadowGoal, ViewError> {
    let vessel = grid
        .cell_at(obs.position[0], obs.position[1])
        .ok_or(ViewError::OffMap)?;
    out.layout = layout;
    fill_land(grid, vessel, &mut out.rows[CHANNEL_LAND]);
    let (cx, cy) = grid.cell_centre(vessel);
    let cell_m = grid.cell_m();
    for rows in out.rows.get_mut(CHANNEL_OBSTACLES..).unwrap_or(&mut []) {
        *rows = [0; VIEW_SIZE];
    }
    for c in obs.contacts() {
        let Some(k) = CellContact::new(c, [cx, cy], cell_m) else {
            continue;
        };
        mark_hull(&k, &mut out.rows[CHANNEL_OBSTACLES]);
        for (m, rows) in layout
            .motions()
            .zip(out.rows.get_mut(BASE_CHANNELS..).unwrap_or(&mut []))
        {
            mark_motion(m, &k, cell_m, rows);
        }
    }
    let shadow = shadow_goal(grid, vessel, goal);
    let (i, j) = shadow.view_cell();
    if let (Some(row), true) = (out.rows[CHANNEL_GOAL].get_mut(i), j < VIEW_SIZE) {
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
