//! Polygons in metres to a bit grid laid out as `map.bin`'s payload.
//!
//! Two rules, for two uses. [`BitGrid::fill_polygon`] marks the cells whose centre lies inside
//! a polygon (a scanline even-odd fill per polygon, exterior and holes together, OR-ed over the
//! polygons so overlapping ones do not cancel): the usual rule, used to compare with other
//! rasters. [`BitGrid::stroke_polygon`] adds every cell the boundary passes through; both
//! together mark every cell the polygon touches at all, the rule `map.bin` is built with, so
//! that a segment through clear cells never meets land in the simulator's polygons. geo has no
//! rasteriser, and the georust `geo-rasterize` crate's edge rule cannot be combined with an
//! exact cell walk.

use geo::{BoundingRect, Polygon};

/// Where a grid lies in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// South-west corner, metres.
    pub origin: [f64; 2],
    /// Cell side, metres.
    pub cell_m: f64,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl GridSpec {
    /// Centre of cell `(col, row)`, metres.
    pub fn centre(&self, col: u32, row: u32) -> (f64, f64) {
        (
            self.origin[0] + (f64::from(col) + 0.5) * self.cell_m,
            self.origin[1] + (f64::from(row) + 0.5) * self.cell_m,
        )
    }
}

/// A bit grid in `map.bin`'s payload layout.
#[derive(Debug, Clone, PartialEq)]
pub struct BitGrid {
    /// Where it lies.
    pub spec: GridSpec,
    /// Rows from the south, `⌈width / 8⌉` bytes each, LSB first.
    pub bits: Vec<u8>,
}

impl BitGrid {
    /// An all-water grid.
    pub fn new(spec: GridSpec) -> Self {
        let stride = (spec.width as usize).div_ceil(8);
        Self {
            spec,
            bits: vec![0; stride * spec.height as usize],
        }
    }

    fn stride(&self) -> usize {
        (self.spec.width as usize).div_ceil(8)
    }

    /// Whether a cell is set.
    pub fn get(&self, col: u32, row: u32) -> bool {
        self.bits[row as usize * self.stride() + col as usize / 8] & (1 << (col % 8)) != 0
    }

    /// Sets a cell.
    pub fn set(&mut self, col: u32, row: u32) {
        let s = self.stride();
        self.bits[row as usize * s + col as usize / 8] |= 1 << (col % 8);
    }

    /// Number of set cells.
    pub fn count(&self) -> u64 {
        self.bits.iter().map(|b| u64::from(b.count_ones())).sum()
    }

    /// Sets every cell that `poly`'s boundary passes through (the exact cell walk of each
    /// edge); with [`BitGrid::fill_polygon`] this marks every cell the polygon touches at all.
    pub fn stroke_polygon(&mut self, poly: &Polygon<f64>) {
        let s = self.spec;
        let to_cells = |c: geo::Coord<f64>| {
            (
                (c.x - s.origin[0]) / s.cell_m,
                (c.y - s.origin[1]) / s.cell_m,
            )
        };
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            for seg in ring.lines() {
                vnplv_interfaces::grid_walk::walk_cells(
                    to_cells(seg.start),
                    to_cells(seg.end),
                    |c, r| {
                        if c >= 0 && r >= 0 && c < i64::from(s.width) && r < i64::from(s.height) {
                            self.set(c as u32, r as u32);
                        }
                        true
                    },
                );
            }
        }
    }

    /// Sets every cell whose centre lies inside `poly` (metres).
    pub fn fill_polygon(&mut self, poly: &Polygon<f64>) {
        let Some(r) = poly.bounding_rect() else {
            return;
        };
        let s = self.spec;
        // Rows whose centre y lies within the polygon's y-range.
        let row_of = |y: f64| (y - s.origin[1]) / s.cell_m - 0.5;
        let r0 = row_of(r.min().y).ceil().max(0.0);
        let r1 = row_of(r.max().y).floor().min(f64::from(s.height) - 1.0);
        if r0 > r1 {
            return;
        }
        let (r0, r1) = (r0 as usize, r1 as usize);
        let mut crossings: Vec<Vec<f64>> = vec![Vec::new(); r1 - r0 + 1];
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            for seg in ring.lines() {
                let (a, b) = (seg.start, seg.end);
                if a.y == b.y {
                    continue;
                }
                let (lo, hi) = if a.y < b.y { (a, b) } else { (b, a) };
                // Half-open [lo.y, hi.y): a vertex on a scanline is counted once.
                let first = row_of(lo.y).ceil().max(r0 as f64) as usize;
                let mut row = first;
                while row <= r1 {
                    let yc = s.origin[1] + (row as f64 + 0.5) * s.cell_m;
                    if yc >= hi.y {
                        break;
                    }
                    if yc >= lo.y {
                        let x = lo.x + (yc - lo.y) * (hi.x - lo.x) / (hi.y - lo.y);
                        crossings[row - r0].push(x);
                    }
                    row += 1;
                }
            }
        }
        for (i, xs) in crossings.iter_mut().enumerate() {
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                let c0 = ((pair[0] - s.origin[0]) / s.cell_m - 0.5).ceil().max(0.0);
                let c1 = ((pair[1] - s.origin[0]) / s.cell_m - 0.5)
                    .floor()
                    .min(f64::from(s.width) - 1.0);
                // A centre exactly on the right edge is outside: the fill is half-open too.
                let mut c = c0;
                while c <= c1 {
                    let xc = s.origin[0] + (c + 0.5) * s.cell_m;
                    if xc < pair[1] {
                        self.set(c as u32, (r0 + i) as u32);
                    }
                    c += 1.0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{Contains, Coord, LineString, Point};
    use proptest::prelude::*;

    fn spec() -> GridSpec {
        GridSpec {
            origin: [-50.0, -50.0],
            cell_m: 10.0,
            width: 10,
            height: 10,
        }
    }

    fn ring(pts: &[(f64, f64)]) -> LineString<f64> {
        LineString::new(pts.iter().map(|&(x, y)| Coord { x, y }).collect())
    }

    #[test]
    fn a_square_with_a_hole() {
        let p = Polygon::new(
            ring(&[
                (-30.0, -30.0),
                (30.0, -30.0),
                (30.0, 30.0),
                (-30.0, 30.0),
                (-30.0, -30.0),
            ]),
            vec![ring(&[
                (-10.0, -10.0),
                (10.0, -10.0),
                (10.0, 10.0),
                (-10.0, 10.0),
                (-10.0, -10.0),
            ])],
        );
        let mut g = BitGrid::new(spec());
        g.fill_polygon(&p);
        assert_eq!(g.count(), 36 - 4);
        assert!(g.get(2, 2) && !g.get(4, 4) && !g.get(1, 1));
    }

    proptest! {
        #[test]
        fn matches_point_in_polygon_at_every_centre(
            pts in proptest::collection::vec((-60.0f64..60.0, -60.0f64..60.0), 3..9),
        ) {
            let mut v = pts.clone();
            v.push(pts[0]);
            // A star-shaped ring around the centroid avoids self-intersections.
            let (cx, cy) = (
                pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64,
                pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64,
            );
            let mut sorted = pts.clone();
            sorted.sort_by(|a, b| (a.1 - cy).atan2(a.0 - cx).total_cmp(&(b.1 - cy).atan2(b.0 - cx)));
            sorted.push(sorted[0]);
            let poly = Polygon::new(ring(&sorted), vec![]);
            let mut g = BitGrid::new(spec());
            g.fill_polygon(&poly);
            for row in 0..10 {
                for col in 0..10 {
                    let (x, y) = spec().centre(col, row);
                    let inside = poly.contains(&Point::new(x, y));
                    let on_edge = geo::Intersects::intersects(poly.exterior(), &Point::new(x, y));
                    if !on_edge {
                        prop_assert_eq!(g.get(col, row), inside, "cell {} {}", col, row);
                    }
                }
            }
        }
    }
}
