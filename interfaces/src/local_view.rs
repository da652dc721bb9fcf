//! The local view: what the VNPLV Q-network sees of the world around the vessel.
//!
//! This module is the spec (geometry, channels, encoding, tensor layout); the builder that fills
//! a tensor from an observation lives in the controller core (`vnplv_controller::local_view`)
//! and is the one the trainer and the simulator's evaluation call, so training, evaluation and
//! the vessel all see the same pixels.
//!
//! # Geometry
//!
//! * [`VIEW_SIZE`] × [`VIEW_SIZE`] cells (51 × 51), **north-up**, one view cell per `map.bin`
//!   cell (20 m on the Halifax map, so the view spans 1,020 m).
//! * The view is aligned to the map's raster: the vessel's map cell is the centre cell
//!   ([`VIEW_CENTRE`], [`VIEW_CENTRE`]). Aligning to the raster makes the land channel an exact
//!   copy of the map's bits (no resampling, no aliasing that depends on where in its cell the
//!   vessel is) at the cost of up to half a cell (10 m) of offset, far below the 100 m decision.
//! * View row 0 is the **north** edge and column 0 the **west** edge (image order). View cell
//!   `(row i, col j)` is map cell `(col c₀ − 25 + j, row r₀ + 25 − i)`, where `(c₀, r₀)` is
//!   the vessel's map cell (map rows count from the south).
//!
//! # Channels ([`CHANNELS`] = 3) and encoding
//!
//! | index | channel | value |
//! | ---: | --- | --- |
//! | [`CHANNEL_LAND`] = 0 | land, including the map's 50 m safety buffer; cells off the map count as land | [`LAND`] = 1.0, water 0.0 |
//! | [`CHANNEL_OBSTACLES`] = 1 | other vessels: every cell whose centre lies within a contact's hull radius plus half a cell of the contact's position (so even a point contact marks its own cell) | [`OBSTACLE`] = 1.0, else 0.0 |
//! | [`CHANNEL_GOAL`] = 2 | the shadow goal: exactly one cell | [`GOAL`] = 1.0, else 0.0 |
//!
//! Separate binary channels, instead of one grey-level image, keep "land" and "obstacle"
//! linearly separable for the first convolution and let a cell be land and obstacle at once.
//!
//! # Shadow goal
//!
//! The intermediary goal itself if its cell lies inside the view (up to [`VIEW_CENTRE`] cells
//! from the vessel's cell along each axis); otherwise its "shadow", the point on the line from
//! the centre of the vessel's cell toward the goal that lies [`SHADOW_MARGIN_CELLS`] cells
//! inside the view's edge, i.e. [`SHADOW_REACH_CELLS`] cells out along the longer axis (the
//! paper's shadow with its 3-pixel margin).
//!
//! # Tensor layout
//!
//! `f32`, shape `[1, CHANNELS, VIEW_SIZE, VIEW_SIZE]` (NCHW, the ONNX `Conv` order), flattened
//! row-major: element `(c, i, j)` is at [`index`]`(c, i, j)` = `(c · 51 + i) · 51 + j`,
//! [`VIEW_LEN`] = 7,803 values.
//!
//! # The paper's own encoding (for reference; not what vnplv feeds its network)
//!
//! 51 × 51 pixels of [`PAPER_CELL_DEG`] = 0.0002° (about 19 m), one channel: sea
//! [`PAPER_SEA`] = 0.5, land [`PAPER_LAND`] = 0, target [`PAPER_TARGET`] = 0.99, obstacle
//! [`PAPER_OBSTACLE`] = 0.3.
//!
//! ```
//! use vnplv_interfaces::local_view::{index, CHANNEL_GOAL, VIEW_CENTRE, VIEW_LEN, VIEW_SIZE};
//! assert_eq!(VIEW_LEN, 3 * 51 * 51);
//! assert_eq!(index(0, 0, 0), 0);
//! assert_eq!(index(CHANNEL_GOAL, VIEW_CENTRE, VIEW_CENTRE), 2 * 2601 + 25 * 51 + 25);
//! assert_eq!(index(2, VIEW_SIZE - 1, VIEW_SIZE - 1), VIEW_LEN - 1);
//! ```

/// Cells along each side of the view.
pub const VIEW_SIZE: usize = 51;
/// Row and column of the vessel's cell.
pub const VIEW_CENTRE: usize = VIEW_SIZE / 2;
/// Channels of the view.
pub const CHANNELS: usize = 3;
/// Cells of one channel.
pub const VIEW_AREA: usize = VIEW_SIZE * VIEW_SIZE;
/// Values of the whole tensor.
pub const VIEW_LEN: usize = CHANNELS * VIEW_AREA;
/// The land channel.
pub const CHANNEL_LAND: usize = 0;
/// The obstacles channel.
pub const CHANNEL_OBSTACLES: usize = 1;
/// The shadow-goal channel.
pub const CHANNEL_GOAL: usize = 2;
/// Value of a land cell in [`CHANNEL_LAND`].
pub const LAND: f32 = 1.0;
/// Value of an obstacle cell in [`CHANNEL_OBSTACLES`].
pub const OBSTACLE: f32 = 1.0;
/// Value of the goal cell in [`CHANNEL_GOAL`].
pub const GOAL: f32 = 1.0;
/// Cells kept between the shadow goal and the view's edge.
pub const SHADOW_MARGIN_CELLS: usize = 3;
/// Farthest a goal cell is placed from the centre along either axis.
pub const SHADOW_REACH_CELLS: usize = VIEW_CENTRE - SHADOW_MARGIN_CELLS;

/// The paper's pixel, degrees.
pub const PAPER_CELL_DEG: f64 = 0.0002;
/// The paper's sea value.
pub const PAPER_SEA: f32 = 0.5;
/// The paper's land value.
pub const PAPER_LAND: f32 = 0.0;
/// The paper's target value.
pub const PAPER_TARGET: f32 = 0.99;
/// The paper's obstacle value.
pub const PAPER_OBSTACLE: f32 = 0.3;

/// The flat index of channel `c`, view row `i` (0 north), view column `j` (0 west).
pub const fn index(c: usize, i: usize, j: usize) -> usize {
    (c * VIEW_SIZE + i) * VIEW_SIZE + j
}
