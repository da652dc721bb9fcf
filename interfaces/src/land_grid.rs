//! [`LandGrid`]: a zero-copy view of a `map.bin`, answering "is this land?".
//!
//! The view borrows the file's bytes and never copies the bit grid: the controller can point
//! it at a flash-mapped file. Every query is total: a position off the grid, or a NaN, is land,
//! because a vessel must never be told that unknown water is safe.

use crate::grid_walk::walk_cells;
use crate::map_file::{MapDecodeError, MapHeader};

/// One cell of the grid: column from the west edge, row from the south edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    /// Column, 0 at the west edge.
    pub col: u32,
    /// Row, 0 at the south edge.
    pub row: u32,
}

/// The land raster of a `map.bin`, borrowed from its bytes.
#[derive(Debug, Clone, Copy)]
pub struct LandGrid<'a> {
    header: MapHeader,
    checksum: u32,
    bits: &'a [u8],
}

impl<'a> LandGrid<'a> {
    /// Decodes and checks a whole `map.bin` (see [`crate::map_file`] for the format).
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, MapDecodeError> {
        let (header, bits) = MapHeader::decode(bytes)?;
        Ok(Self {
            header,
            checksum: crate::map_file::stored_checksum(bytes),
            bits,
        })
    }

    /// The file's checksum field: what a `waypoints.bin` planned on this map records.
    pub fn checksum(&self) -> u32 {
        self.checksum
    }

    /// The file's header.
    pub fn header(&self) -> &MapHeader {
        &self.header
    }

    /// Columns.
    pub fn width(&self) -> u32 {
        self.header.width
    }

    /// Rows.
    pub fn height(&self) -> u32 {
        self.header.height
    }

    /// Side of a cell, metres.
    pub fn cell_m(&self) -> f32 {
        self.header.cell_m
    }

    /// The cell holding the point `(x, y)` (metres in the local frame), or `None` off the grid.
    pub fn cell_at(&self, x: f32, y: f32) -> Option<Cell> {
        let (u, v) = self.cells_of(x, y);
        // Also false for NaN.
        if !(u >= 0.0 && v >= 0.0 && u < self.header.width as f64 && v < self.header.height as f64)
        {
            return None;
        }
        Some(Cell {
            col: u as u32,
            row: v as u32,
        })
    }

    /// The centre of a cell, metres in the local frame.
    pub fn cell_centre(&self, c: Cell) -> (f32, f32) {
        let s = self.header.cell_m;
        (
            self.header.origin[0] + (c.col as f32 + 0.5) * s,
            self.header.origin[1] + (c.row as f32 + 0.5) * s,
        )
    }

    /// Whether cell `(col, row)` is land; a cell off the grid is land.
    pub fn is_land_cell(&self, col: i64, row: i64) -> bool {
        if col < 0 || row < 0 || col >= i64::from(self.width()) || row >= i64::from(self.height()) {
            return true;
        }
        let at = row as usize * self.header.row_stride() + col as usize / 8;
        // `at` is in bounds for a decoded file; `get` keeps the query total all the same.
        self.bits
            .get(at)
            .is_none_or(|byte| byte & (1 << (col % 8)) != 0)
    }

    /// Whether the point `(x, y)` (metres) is land; off the grid and NaN are land.
    ///
    /// ```
    /// # use vnplv_interfaces::{LandGrid, LonLat, MapHeader};
    /// # let header = MapHeader { reference: LonLat { lon: 0.0, lat: 0.0 }, bbox: [-1.0, -1.0, 1.0, 1.0],
    /// #     origin: [0.0, 0.0], cell_m: 10.0, width: 2, height: 1 };
    /// # let payload = [0b10u8];
    /// # let mut file = header.encode(&payload).unwrap().to_vec();
    /// # file.extend_from_slice(&payload);
    /// let grid = LandGrid::from_bytes(&file).unwrap(); // 2 × 1 cells of 10 m: water, land
    /// assert!(!grid.is_land(5.0, 5.0));
    /// assert!(grid.is_land(15.0, 5.0));
    /// assert!(grid.is_land(-1.0, 5.0) && grid.is_land(f32::NAN, 0.0));
    /// ```
    pub fn is_land(&self, x: f32, y: f32) -> bool {
        match self.cell_at(x, y) {
            Some(c) => self.is_land_cell(i64::from(c.col), i64::from(c.row)),
            None => true,
        }
    }

    /// Whether the straight segment from `a` to `b` (metres) stays in water: no cell it touches
    /// is land (see [`crate::grid_walk`]).
    pub fn segment_is_water(&self, a: (f32, f32), b: (f32, f32)) -> bool {
        let a = self.cells_of(a.0, a.1);
        let b = self.cells_of(b.0, b.1);
        walk_cells(a, b, |c, r| !self.is_land_cell(c, r))
    }

    /// Whether every point within `margin_m` of the segment from `a` to `b` — a corridor with
    /// rounded-off ends — stays in water, as far as the raster can tell: the rectangle that
    /// holds it (the segment lengthened by the margin at both ends, `margin_m` to either side)
    /// is water along its two ends and along parallels to the segment at offsets up to
    /// ±`margin_m`, spaced at most a cell apart, so that a land cell inside the rectangle
    /// meets a parallel and one reaching into it from outside meets its edge. This is the
    /// check for a hull that cannot follow a straight line exactly. A margin of more than 64
    /// cells is refused (`false`): its parallels would be spaced wider than a cell.
    ///
    /// ```
    /// # use vnplv_interfaces::{LandGrid, LonLat, MapHeader};
    /// # let header = MapHeader { reference: LonLat { lon: 0.0, lat: 0.0 }, bbox: [-1.0, -1.0, 1.0, 1.0],
    /// #     origin: [0.0, 0.0], cell_m: 10.0, width: 10, height: 3 };
    /// # let payload = [0u8, 0, 0, 0, 0xFF, 0x03]; // row 2 is land
    /// # let mut file = header.encode(&payload).unwrap().to_vec();
    /// # file.extend_from_slice(&payload);
    /// let grid = LandGrid::from_bytes(&file).unwrap(); // 10 × 3 cells of 10 m, top row land
    /// assert!(grid.segment_is_water((5.0, 15.0), (95.0, 15.0)));
    /// assert!(!grid.corridor_is_water((5.0, 15.0), (95.0, 15.0), 6.0)); // 15 + 6 reaches row 2
    /// assert!(grid.corridor_is_water((15.0, 10.0), (85.0, 10.0), 4.0));
    /// ```
    pub fn corridor_is_water(&self, a: (f32, f32), b: (f32, f32), margin_m: f32) -> bool {
        if !(margin_m.is_finite() && margin_m >= 0.0 && margin_m <= 64.0 * self.header.cell_m) {
            return false;
        }
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = libm::hypotf(dx, dy);
        // Along (u) and across (v) the segment; a point has no direction, any will do.
        let (ux, uy) = if len > 0.0 {
            (dx / len, dy / len)
        } else {
            (1.0, 0.0)
        };
        let (vx, vy) = (-uy, ux);
        let a = (a.0 - ux * margin_m, a.1 - uy * margin_m);
        let b = (b.0 + ux * margin_m, b.1 + uy * margin_m);
        let lines = libm::ceilf(margin_m / self.header.cell_m).clamp(0.0, 64.0) as i32;
        // The ends: a cell's corner could reach in across one between two parallels' ends
        // (at 45°, land 14.5 m from an end with a 20 m margin on 20 m cells).
        let (sx, sy) = (vx * margin_m, vy * margin_m);
        let ends = [a, b]
            .iter()
            .all(|e| self.segment_is_water((e.0 - sx, e.1 - sy), (e.0 + sx, e.1 + sy)));
        ends && (-lines..=lines).all(|k| {
            let off = if lines == 0 {
                0.0
            } else {
                margin_m * k as f32 / lines as f32
            };
            let (ox, oy) = (vx * off, vy * off);
            self.segment_is_water((a.0 + ox, a.1 + oy), (b.0 + ox, b.1 + oy))
        })
    }

    /// Number of land cells.
    pub fn land_cells(&self) -> u64 {
        let stride = self.header.row_stride();
        let tail_bits = self.header.width as usize % 8;
        self.bits
            .chunks(stride)
            .map(|row| {
                row.iter()
                    .enumerate()
                    .map(|(i, b)| {
                        // Padding bits past the width are not cells.
                        let b = if i + 1 == stride && tail_bits != 0 {
                            b & ((1u8 << tail_bits) - 1)
                        } else {
                            *b
                        };
                        u64::from(b.count_ones())
                    })
                    .sum::<u64>()
            })
            .sum()
    }

    /// The payload bits, as the spec lays them out.
    pub fn bits(&self) -> &'a [u8] {
        self.bits
    }

    fn cells_of(&self, x: f32, y: f32) -> (f64, f64) {
        let s = f64::from(self.header.cell_m);
        (
            (f64::from(x) - f64::from(self.header.origin[0])) / s,
            (f64::from(y) - f64::from(self.header.origin[1])) / s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LonLat;
    use proptest::prelude::*;
    use std::vec::Vec;

    #[test]
    fn a_corridor_wider_than_its_parallels_can_cover_is_refused() {
        // Past 64 cells the parallels were spaced wider than a cell and a land cell between
        // two of them went unseen: open water all round, so only the margin can refuse it.
        let map = crate::fixtures::map(400, 400, |_, _| false);
        let grid = LandGrid::from_bytes(&map).unwrap();
        let (a, b) = ((2000.0, 2000.0), (2100.0, 2000.0));
        assert!(grid.corridor_is_water(a, b, 640.0));
        assert!(!grid.corridor_is_water(a, b, 641.0));
    }

    #[test]
    fn a_land_corner_reaching_across_a_corridors_end_is_seen() {
        // At 45° a cell's corner reached in across the corridor's end between two parallels:
        // land 7.2 m from the segment's end passed a 10 m margin (10 m cells).
        let map = crate::fixtures::map(50, 50, |c, r| (c, r) == (10, 10));
        let grid = LandGrid::from_bytes(&map).unwrap();
        assert!(!grid.corridor_is_water((78.255, 71.54), (99.47, 92.75), 10.0));
        let map = crate::fixtures::map(50, 50, |c, r| (c, r) == (3, 4));
        let grid = LandGrid::from_bytes(&map).unwrap();
        assert!(!grid.corridor_is_water((43.89, 52.475), (93.89, 102.475), 5.0));
    }

    /// Distance from the segment `a`–`b` to the square cell `(c, r)` of side `s`.
    fn distance_to_cell(a: (f64, f64), b: (f64, f64), c: u32, r: u32, s: f64) -> f64 {
        let (x0, y0) = (f64::from(c) * s, f64::from(r) * s);
        let to_rect = |p: (f64, f64)| {
            let dx = (x0 - p.0).max(p.0 - (x0 + s)).max(0.0);
            let dy = (y0 - p.1).max(p.1 - (y0 + s)).max(0.0);
            dx.hypot(dy)
        };
        let to_seg = |p: (f64, f64)| {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy).max(1e-12))
                .clamp(0.0, 1.0);
            (a.0 + t * dx - p.0).hypot(a.1 + t * dy - p.1)
        };
        // Apart, the nearest pair has an end of the segment or a corner of the square in it;
        // crossing, sampled points of the segment inside the square say so.
        let crossing = (0..=200).any(|k| {
            let t = f64::from(k) / 200.0;
            to_rect((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))) == 0.0
        });
        if crossing {
            return 0.0;
        }
        let corners = [(x0, y0), (x0 + s, y0), (x0, y0 + s), (x0 + s, y0 + s)];
        corners
            .iter()
            .map(|&p| to_seg(p))
            .chain([to_rect(a), to_rect(b)])
            .fold(f64::INFINITY, f64::min)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        #[test]
        fn a_corridor_called_water_keeps_its_margin_from_land(
            ax in 100.0f32..300.0, ay in 100.0f32..300.0,
            bx in 100.0f32..300.0, by in 100.0f32..300.0,
            c in 0u32..40, r in 0u32..40, margin in 0.0f32..30.0,
        ) {
            let map = crate::fixtures::map(40, 40, |x, y| (x, y) == (c, r));
            let grid = LandGrid::from_bytes(&map).unwrap();
            if grid.corridor_is_water((ax, ay), (bx, by), margin) {
                let d = distance_to_cell(
                    (f64::from(ax), f64::from(ay)),
                    (f64::from(bx), f64::from(by)),
                    c,
                    r,
                    10.0,
                );
                prop_assert!(d >= f64::from(margin) - 1e-3, "land {d} m from the segment");
            }
        }
    }

    /// A 12 × 4 grid of 10 m cells, origin (−60, −20): a land column at col 6, open in row 3.
    fn file() -> Vec<u8> {
        let header = MapHeader {
            reference: LonLat { lon: 0.0, lat: 0.0 },
            bbox: [-0.001, -0.001, 0.001, 0.001],
            origin: [-60.0, -20.0],
            cell_m: 10.0,
            width: 12,
            height: 4,
        };
        let mut payload = std::vec![0u8; header.payload_len()];
        for row in 0..3 {
            payload[row * 2] |= 1 << 6;
        }
        let mut f = header.encode(&payload).unwrap().to_vec();
        f.extend_from_slice(&payload);
        f
    }

    #[test]
    fn cells_and_points_agree() {
        let f = file();
        let g = LandGrid::from_bytes(&f).unwrap();
        assert_eq!(g.land_cells(), 3);
        assert_eq!(g.cell_at(5.0, -15.0), Some(Cell { col: 6, row: 0 }));
        assert_eq!(g.cell_centre(Cell { col: 6, row: 0 }), (5.0, -15.0));
        assert!(g.is_land(5.0, -15.0) && g.is_land_cell(6, 2) && !g.is_land_cell(6, 3));
        assert!(!g.is_land(-55.0, -15.0));
        assert_eq!(g.cell_at(60.0, 0.0), None);
        assert!(g.is_land(60.0, 0.0) && g.is_land_cell(-1, 0) && g.is_land_cell(0, 4));
    }

    #[test]
    fn segments_through_the_wall_are_not_water() {
        let f = file();
        let g = LandGrid::from_bytes(&f).unwrap();
        assert!(!g.segment_is_water((-50.0, -15.0), (50.0, -15.0)));
        assert!(g.segment_is_water((-50.0, 15.0), (50.0, 15.0)));
        // Cuts the corner of the wall's top cell (6, 2): not water.
        assert!(!g.segment_is_water((-50.0, 19.0), (15.0, 9.0)));
        assert!(!g.segment_is_water((f32::NAN, 0.0), (0.0, 0.0)));
    }

    proptest! {
        #[test]
        fn queries_are_total(x in any::<f32>(), y in any::<f32>(), c in any::<i64>(), r in any::<i64>()) {
            let f = file();
            let g = LandGrid::from_bytes(&f).unwrap();
            let _ = (g.is_land(x, y), g.is_land_cell(c, r), g.segment_is_water((x, y), (y, x)));
        }
    }
}
