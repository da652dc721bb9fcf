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
//! # Channels and encoding
//!
//! Every view has the three **base channels** of local view v1:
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
//! # Motion channels (local view v2)
//!
//! One snapshot shows where a contact is, not where it goes. A v2 view adds, after the base
//! channels and in this order, the motion channels its [`ViewLayout`] names (bit `k` of the
//! layout for [`Motion`] `k`). Each is binary, 1.0 where it holds and 0.0 elsewhere, and is
//! computed from every contact of the observation holding its course and speed. Positions are
//! measured from the centre of the vessel's cell (the view's centre), as the other channels'.
//!
//! | bit | motion | name | a cell is 1 when its centre lies |
//! | ---: | --- | --- | --- |
//! | 0 | [`Motion::Next`] | `next` | within the contact's radius plus half a cell of where the contact will be one decision ([`DECISION_S`]) from now: the obstacles channel a decision ahead |
//! | 1 | [`Motion::Swept`] | `swept` | within the contact's radius plus half a cell of the segment from where it is to where it will be [`SWEEP_S`] from now (its "predicted occupancy") |
//! | 2 | [`Motion::Zone`] | `zone` | where the vessel would meet the contact: the vessel, sailing straight from the view's centre to that cell centre `x` at [`OWN_SPEED_MPS`], gets there at `t = |x| / OWN_SPEED_MPS`, and the contact is then within [`OWN_HULL_M`] + its radius + [`ZONE_MARGIN_M`] of `x` (Sawada et al.'s obstacle zone by target) |
//!
//! Layouts are named by their motion channels joined with `+` (`"zone"`, `"next+zone"`), the
//! layout without any (`"snapshot"`) being exactly local view v1. A policy file names its
//! layout ([`ViewLayout::name`]); one that names none is a v1 policy.
//!
//! The zone channel is the one the shipped policy reads (see `docs/ablation.md`): it turns a
//! moving vessel into the patch of water that the vessel must not head for now, which the
//! network learns to steer around as it steers round land.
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
//! `f32`, shape `[1, C, VIEW_SIZE, VIEW_SIZE]` (NCHW, the ONNX `Conv` order) with `C` =
//! [`ViewLayout::channels`] (3 for v1), flattened row-major: element `(c, i, j)` is at
//! [`index`]`(c, i, j)` = `(c · 51 + i) · 51 + j`; [`ViewLayout::len`] values, at most
//! [`MAX_VIEW_LEN`].
//!
//! # The paper's own encoding (for reference; not what vnplv feeds its network)
//!
//! 51 × 51 pixels of [`PAPER_CELL_DEG`] = 0.0002° (about 19 m), one channel: sea
//! [`PAPER_SEA`] = 0.5, land [`PAPER_LAND`] = 0, target [`PAPER_TARGET`] = 0.99, obstacle
//! [`PAPER_OBSTACLE`] = 0.3.
//!
//! ```
//! use vnplv_interfaces::local_view::{index, Motion, ViewLayout, CHANNEL_GOAL, VIEW_CENTRE, VIEW_SIZE};
//! assert_eq!(ViewLayout::SNAPSHOT.len(), 3 * 51 * 51);
//! assert_eq!(index(0, 0, 0), 0);
//! assert_eq!(index(CHANNEL_GOAL, VIEW_CENTRE, VIEW_CENTRE), 2 * 2601 + 25 * 51 + 25);
//! let zone = ViewLayout::SNAPSHOT.with(Motion::Zone);
//! assert_eq!((zone.channels(), zone.channel_of(Motion::Zone)), (4, Some(3)));
//! assert_eq!(index(3, VIEW_SIZE - 1, VIEW_SIZE - 1), zone.len() - 1);
//! assert_eq!(ViewLayout::parse("next+zone").unwrap().name(), "next+zone");
//! assert_eq!(ViewLayout::parse("snapshot"), Some(ViewLayout::SNAPSHOT));
//! ```

/// Cells along each side of the view.
pub const VIEW_SIZE: usize = 51;
/// Row and column of the vessel's cell.
pub const VIEW_CENTRE: usize = VIEW_SIZE / 2;
/// Channels every view has (land, obstacles, goal): local view v1.
pub const BASE_CHANNELS: usize = 3;
/// Most channels a view has: the base channels and every motion channel.
pub const MAX_CHANNELS: usize = BASE_CHANNELS + Motion::ALL.len();
/// Cells of one channel.
pub const VIEW_AREA: usize = VIEW_SIZE * VIEW_SIZE;
/// Values of the largest view's tensor.
pub const MAX_VIEW_LEN: usize = MAX_CHANNELS * VIEW_AREA;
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

/// Seconds between decisions the motion channels look ahead by: the simulator's decision
/// (100 m at cruise).
pub const DECISION_S: f32 = 20.0;
/// How far ahead [`Motion::Swept`] sweeps a contact, seconds: three decisions, the traffic
/// shield's horizon.
pub const SWEEP_S: f32 = 3.0 * DECISION_S;
/// The vessel's speed [`Motion::Zone`] assumes, m/s: its cruise.
pub const OWN_SPEED_MPS: f32 = 5.0;
/// The vessel's hull radius [`Motion::Zone`] assumes, metres.
pub const OWN_HULL_M: f32 = 10.0;
/// Clearance [`Motion::Zone`] keeps between hulls, metres: the traffic shield's margin.
pub const ZONE_MARGIN_M: f32 = 30.0;

/// A motion channel of local view v2 (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Motion {
    /// Each contact's hull one decision ahead.
    Next = 0,
    /// Each contact's hull swept over the next three decisions.
    Swept = 1,
    /// Where the vessel, sailing straight at cruise, would meet a contact.
    Zone = 2,
}

impl Motion {
    /// Every motion channel, in channel order.
    pub const ALL: [Motion; 3] = [Motion::Next, Motion::Swept, Motion::Zone];

    /// The channel's name in a layout's name.
    pub const fn name(self) -> &'static str {
        match self {
            Motion::Next => "next",
            Motion::Swept => "swept",
            Motion::Zone => "zone",
        }
    }

    const fn bit(self) -> u8 {
        1 << self as u8
    }
}

// The names of `ViewLayout::name` cover every layout of three motion channels.
const _: () = assert!(Motion::ALL.len() == 3);

/// Which motion channels a view has after its base channels (bit `k` for [`Motion`] `k`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ViewLayout(u8);

impl ViewLayout {
    /// The base channels alone: local view v1.
    pub const SNAPSHOT: ViewLayout = ViewLayout(0);
    /// The layout of the shipped policy and the trainer's default: the collision zone.
    pub const DEFAULT: ViewLayout = ViewLayout(Motion::Zone.bit());
    /// Every layout, by bits.
    pub const ALL_BITS: u8 = (1 << Motion::ALL.len()) - 1;

    /// The layout of `bits`, `None` for bits that name no motion channel.
    pub const fn from_bits(bits: u8) -> Option<ViewLayout> {
        if bits & !Self::ALL_BITS == 0 {
            Some(ViewLayout(bits))
        } else {
            None
        }
    }

    /// The layout's bits.
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// This layout with `m` added.
    pub const fn with(self, m: Motion) -> ViewLayout {
        ViewLayout(self.0 | m.bit())
    }

    /// Whether the layout has `m`.
    pub const fn has(self, m: Motion) -> bool {
        self.0 & m.bit() != 0
    }

    /// Channels of a view of this layout.
    pub const fn channels(self) -> usize {
        BASE_CHANNELS + self.0.count_ones() as usize
    }

    /// Values of a view of this layout.
    pub const fn len(self) -> usize {
        self.channels() * VIEW_AREA
    }

    /// Whether a view of this layout has no values (never: every view has its base channels).
    pub const fn is_empty(self) -> bool {
        false
    }

    /// The channel index of `m`, `None` when the layout does not have it.
    pub const fn channel_of(self, m: Motion) -> Option<usize> {
        if self.has(m) {
            let below = self.0 & (m.bit() - 1);
            Some(BASE_CHANNELS + below.count_ones() as usize)
        } else {
            None
        }
    }

    /// The motion channels of this layout, in channel order.
    pub fn motions(self) -> impl Iterator<Item = Motion> {
        Motion::ALL.into_iter().filter(move |&m| self.has(m))
    }

    /// The layout's name: its motion channels joined with `+`, or `"snapshot"`.
    pub const fn name(self) -> &'static str {
        match self.0 {
            0 => "snapshot",
            1 => "next",
            2 => "swept",
            3 => "next+swept",
            4 => "zone",
            5 => "next+zone",
            6 => "swept+zone",
            _ => "next+swept+zone",
        }
    }

    /// The layout a [`ViewLayout::name`] names; `None` for any other string.
    pub fn parse(name: &str) -> Option<ViewLayout> {
        (0..=Self::ALL_BITS)
            .map(ViewLayout)
            .find(|l| l.name() == name)
    }
}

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
