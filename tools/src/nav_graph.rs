//! The planner's navigation graph: water cells of a lon/lat lattice over the map's box.
//!
//! A node sits in every lattice cell that holds water in `map.bin`: at the cell's centre when
//! that is clear water — with half a map cell of water around it ([`CLEARANCE_CELLS`]) — else
//! at the clear raster cell nearest the centre, else at the nearest water cell. (Taking only
//! water centres, the paper's rule, cuts Bedford Basin off from the harbour at 0.002°: the
//! channel between them is narrower than a lattice cell and runs diagonally through cells whose
//! centres are on land.) Two nodes one step apart (8-connected) are joined when the straight
//! segment between them stays in water by the raster's exact cell walk. An edge costs its
//! length in metres times a clearance weight that keeps plans off the shore: ×3 when land lies
//! in a lattice cell next to either end, or the corridor of the same clearance around the
//! segment is not all water (a hull drifts a few metres off a straight line); ×1.5 when the
//! nearest land is two lattice cells away (the paper's weights).
//!
//! With [`GraphOptions::coarsen`] above 1, open water is planned coarser: the lattice is cut
//! into [blocks](crate::quadtree) of up to that many cells a side, a block whole only where
//! every raster cell within [`OPEN_PAD_CELLS`] lattice cells of it is water, and each block is
//! one node at its centre, joined to the blocks it touches. Near land the graph is exactly the
//! uniform lattice's, so a harbour keeps its fine plan while a box that takes in the sea
//! around it stays a few thousand nodes (Floyd–Warshall's time grows with the cube of them,
//! the table with the square). A node lists its neighbours in the [`Action`] order of the
//! compass octant each lies in (ties by node index): on the uniform lattice, the compass order
//! of its eight steps.

use vnplv_interfaces::route::CLEARANCE_CELLS;
use vnplv_interfaces::waypoint_file::{MAX_DEGREE, NO_NODE};
use vnplv_interfaces::{Action, LandGrid, LocalFrame, LonLat};

use crate::bbox::BBox;
use crate::quadtree::{Block, blocks};

/// Lattice cells around a block that must be open water too for it to stay whole: the
/// clearance weights look two cells out, so a block is never near enough land to need them.
pub const OPEN_PAD_CELLS: usize = 2;

/// The largest block side `vnplv plan --coarsen` takes, lattice cells.
pub const MAX_COARSEN: u16 = 64;

/// Most nodes a plan may have: Floyd–Warshall holds an `n × n` f32 matrix (256 MiB at 8192)
/// and the table grows as `n² / 2` bytes (32 MiB), far past what an onboard computer should
/// carry; the table format itself would allow 65534.
pub const MAX_PLAN_NODES: usize = 8192;

/// The most cells a lattice may have: 512 for each node a table holds, so a box of 0.2 %
/// water still plans, while the lattice's own arrays (3 bytes a cell) stay under 13 MB
/// instead of gigabytes allocated before the node count refused them.
pub const MAX_LATTICE_CELLS: u64 = 512 * MAX_PLAN_NODES as u64;

/// How the lattice and its edge weights are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphOptions {
    /// Lattice spacing, degrees (the paper's 0.002°: 100 × 75 over Halifax).
    pub grid_deg: f64,
    /// Weight of an edge with land one lattice cell from an end.
    pub near_weight: f32,
    /// Weight of an edge with land two lattice cells from an end.
    pub far_weight: f32,
    /// The largest block of open water planned as one node, lattice cells a side (a power of
    /// two; 1: the uniform lattice, one node a cell, the paper's graph).
    pub coarsen: u16,
}

impl Default for GraphOptions {
    fn default() -> Self {
        Self {
            grid_deg: 0.002,
            near_weight: 3.0,
            far_weight: 1.5,
            coarsen: 1,
        }
    }
}

/// Why no graph could be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GraphError {
    /// The spacing is not a usable number.
    #[error("--grid-deg must be a positive number of degrees (got {0})")]
    BadSpacing(f64),
    /// The block side is not a power of two within [`MAX_COARSEN`].
    #[error("--coarsen must be a power of two from 1 to {MAX_COARSEN} (got {0})")]
    BadCoarsen(u16),
    /// A node has more neighbours than a table's codes can name.
    #[error("node {node} has {degree} neighbours, more than a table's codes can name")]
    TooManyNeighbours {
        /// The node.
        node: usize,
        /// Its neighbours.
        degree: usize,
    },
    /// The lattice has more cells a side than a table can index, or more cells than could
    /// hold a plannable graph.
    #[error(
        "a {cols} x {rows} lattice is too large for a waypoint table (at most 65535 a side and {MAX_LATTICE_CELLS} cells); use a coarser --grid-deg"
    )]
    LatticeTooLarge {
        /// Columns.
        cols: u64,
        /// Rows.
        rows: u64,
    },
    /// More water nodes than a table can index.
    #[error("too many water nodes (over {MAX_PLAN_NODES}); use a coarser --grid-deg")]
    TooManyNodes(usize),
    /// Fewer than two lattice cells are water: no route could ever be planned.
    #[error(
        "{nodes} lattice cell(s) hold water at {spacing} degrees, and a route needs two; use a finer --grid-deg"
    )]
    NoWater {
        /// The spacing, degrees.
        spacing: f64,
        /// Water nodes found.
        nodes: usize,
    },
}

/// One node: a water cell of the lattice, or a block of open water.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavNode {
    /// Metres east in the map's frame.
    pub x: f64,
    /// Metres north.
    pub y: f64,
    /// Lattice column (east) of the cell the node lies in.
    pub col: u16,
    /// Lattice row (north) of that cell.
    pub row: u16,
    /// Cells a side of its block (1 on the uniform lattice).
    pub side: u16,
}

/// An edge out of a node; its index in the node's list is the table's next-hop code.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavEdge {
    /// The node it leads to.
    pub to: u16,
    /// Length × clearance weight.
    pub cost: f32,
    /// Length, metres.
    pub length_m: f32,
}

/// The navigation graph.
#[derive(Debug, Clone)]
pub struct NavGraph {
    /// Lattice columns and rows.
    pub lattice: [u16; 2],
    /// Lattice spacing, degrees.
    pub grid_deg: f64,
    /// The nodes, row by row from the south-west.
    pub nodes: Vec<NavNode>,
    /// Node index of each lattice cell (of the block that holds it), row-major, [`NO_NODE`]
    /// for land.
    pub cell_node: Vec<u16>,
    /// Edges out of each node, at most [`MAX_DEGREE`], in neighbour order.
    pub edges: Vec<Vec<NavEdge>>,
    /// The connected component of each node, numbered by decreasing size.
    pub component: Vec<u32>,
    /// Node count of each component, largest first.
    pub component_sizes: Vec<usize>,
}

impl NavGraph {
    /// Builds the graph over `bbox` on `grid`, whose frame is `frame`.
    pub fn build(
        grid: &LandGrid<'_>,
        frame: &LocalFrame,
        bbox: BBox,
        opts: GraphOptions,
    ) -> Result<NavGraph, GraphError> {
        let g = opts.grid_deg;
        if !(g.is_finite() && g > 0.0) {
            return Err(GraphError::BadSpacing(g));
        }
        let cols = ((bbox.east - bbox.west) / g).round().max(1.0) as u64;
        let rows = ((bbox.north - bbox.south) / g).round().max(1.0) as u64;
        if cols > 65_535 || rows > 65_535 || cols * rows > MAX_LATTICE_CELLS {
            return Err(GraphError::LatticeTooLarge { cols, rows });
        }
        if !(1..=MAX_COARSEN).contains(&opts.coarsen) || !opts.coarsen.is_power_of_two() {
            return Err(GraphError::BadCoarsen(opts.coarsen));
        }
        let (w, h) = (cols as usize, rows as usize);
        let local = |c: f64, r: f64| {
            let p = frame.to_local(LonLat {
                lon: bbox.west + c * g,
                lat: bbox.south + r * g,
            });
            (p.x, p.y)
        };
        let centre = |c: usize, r: usize| local(c as f64 + 0.5, r as f64 + 0.5);
        let mut land = vec![false; w * h];
        let mut point = vec![None; w * h];
        for r in 0..h {
            for c in 0..w {
                let (cx, cy) = centre(c, r);
                if grid.is_land(cx as f32, cy as f32) {
                    land[r * w + c] = true;
                }
                let corner = |dc: f64, dr: f64| local(c as f64 + dc, r as f64 + dr);
                point[r * w + c] = water_point(grid, (cx, cy), corner(0.0, 0.0), corner(1.0, 1.0));
            }
        }
        let parts = if opts.coarsen > 1 {
            let open = OpenWater::new(grid, w, h, &local);
            blocks(w, h, usize::from(opts.coarsen), |b| open.holds(b))
        } else {
            blocks(w, h, 1, |_| false)
        };
        let mut nodes = Vec::new();
        let mut cell_node = vec![NO_NODE; w * h];
        for b in &parts {
            let at = if b.side == 1 {
                point[b.row * w + b.col].map(|p| (p, b.col, b.row))
            } else {
                // The block's centre, in the cell whose south-west corner it is.
                let (c, r) = (b.col + b.side / 2, b.row + b.side / 2);
                Some((local(c as f64, r as f64), c, r))
            };
            let Some(((x, y), col, row)) = at else {
                continue;
            };
            if nodes.len() >= MAX_PLAN_NODES {
                return Err(GraphError::TooManyNodes(nodes.len() + 1));
            }
            let index = nodes.len() as u16;
            for r in b.row..b.row + b.side {
                cell_node[r * w + b.col..r * w + b.col + b.side].fill(index);
            }
            nodes.push(NavNode {
                x,
                y,
                col: col as u16,
                row: row as u16,
                side: b.side as u16,
            });
        }
        if nodes.len() < 2 {
            return Err(GraphError::NoWater {
                spacing: g,
                nodes: nodes.len(),
            });
        }
        let weight = |c: usize, r: usize| -> f32 {
            let near = |radius: isize| {
                (-radius..=radius).any(|dr| {
                    (-radius..=radius).any(|dc| {
                        let (cc, rr) = (c as isize + dc, r as isize + dr);
                        cc >= 0
                            && rr >= 0
                            && (cc as usize) < w
                            && (rr as usize) < h
                            && land[rr as usize * w + cc as usize]
                    })
                })
            };
            if near(1) {
                opts.near_weight
            } else if near(2) {
                opts.far_weight
            } else {
                1.0
            }
        };
        let weights: Vec<f32> = nodes
            .iter()
            .map(|n| weight(usize::from(n.col), usize::from(n.row)))
            .collect();
        let block_of = |n: &NavNode| {
            let s = usize::from(n.side);
            let half = s / 2;
            Block {
                col: usize::from(n.col) - half,
                row: usize::from(n.row) - half,
                side: s,
            }
        };
        let mut edges = Vec::with_capacity(nodes.len());
        for (i, n) in nodes.iter().enumerate() {
            let mut near: Vec<u16> = block_of(n)
                .ring(w, h)
                .map(|(c, r)| cell_node[r * w + c])
                .filter(|&j| j != NO_NODE)
                .collect();
            near.sort_unstable();
            near.dedup();
            // Neighbour order: the compass octant each lies in, by block centres in lattice
            // cells, in `Action` order; on the uniform lattice, the eight steps in order.
            let centre_of = |m: &NavNode| {
                let b = block_of(m);
                (
                    b.col as f64 + b.side as f64 / 2.0,
                    b.row as f64 + b.side as f64 / 2.0,
                )
            };
            let (ax, ay) = centre_of(n);
            let octant = |j: u16| {
                let (bx, by) = centre_of(&nodes[usize::from(j)]);
                octant_action(bx - ax, by - ay).index()
            };
            near.sort_by_key(|&j| (octant(j), j));
            let list: Vec<NavEdge> = near
                .into_iter()
                .filter_map(|j| {
                    let m = nodes[usize::from(j)];
                    // Both ways, so that the graph is undirected even where the cell walk
                    // grazes a corner differently from each end.
                    let (pa, pb) = ((n.x as f32, n.y as f32), (m.x as f32, m.y as f32));
                    let margin = CLEARANCE_CELLS * grid.cell_m();
                    let water = grid.segment_is_water(pa, pb) && grid.segment_is_water(pb, pa);
                    let roomy = grid.corridor_is_water(pa, pb, margin)
                        && grid.corridor_is_water(pb, pa, margin);
                    water.then(|| {
                        let length_m = (m.x - n.x).hypot(m.y - n.y) as f32;
                        let mut w = weights[i].max(weights[usize::from(j)]);
                        if !roomy {
                            w = w.max(opts.near_weight);
                        }
                        NavEdge {
                            to: j,
                            cost: length_m * w,
                            length_m,
                        }
                    })
                })
                .collect();
            if list.len() > MAX_DEGREE {
                return Err(GraphError::TooManyNeighbours {
                    node: i,
                    degree: list.len(),
                });
            }
            edges.push(list);
        }
        let (component, component_sizes) = components(&edges);
        Ok(NavGraph {
            lattice: [cols as u16, rows as u16],
            grid_deg: g,
            nodes,
            cell_node,
            edges,
            component,
            component_sizes,
        })
    }

    /// Number of directed edges.
    pub fn edge_count(&self) -> usize {
        self.edges.iter().map(Vec::len).sum()
    }

    /// The all-pairs cost matrix before any path is found: 0 on the diagonal, the edge cost
    /// between neighbours, infinity elsewhere; row-major `n × n`.
    pub fn initial_costs(&self) -> Vec<f32> {
        let n = self.nodes.len();
        let mut d = vec![f32::INFINITY; n * n];
        for (i, es) in self.edges.iter().enumerate() {
            d[i * n + i] = 0.0;
            for e in es {
                d[i * n + usize::from(e.to)] = e.cost;
            }
        }
        d
    }
}

/// The compass move whose octant holds the direction `(dx, dy)` (east, north).
fn octant_action(dx: f64, dy: f64) -> Action {
    let eighth = (dy.atan2(dx) / std::f64::consts::FRAC_PI_4).round() as i32;
    match eighth.rem_euclid(8) {
        0 => Action::E,
        1 => Action::NE,
        2 => Action::N,
        3 => Action::NW,
        4 => Action::W,
        5 => Action::SW,
        6 => Action::S,
        _ => Action::SE,
    }
}

/// Which lattice cells are open water: every raster cell they overlap is water. A summed
/// count of land over the raster answers each cell in four reads, and a summed count of cells
/// that are not open answers each block with its pad in four more.
struct OpenWater {
    w: usize,
    h: usize,
    /// Lattice cells that are not open, summed: entry `(r, c)` counts those in rows `< r`
    /// and columns `< c`.
    closed: Vec<u32>,
}

impl OpenWater {
    fn new(
        grid: &LandGrid<'_>,
        w: usize,
        h: usize,
        local: &dyn Fn(f64, f64) -> (f64, f64),
    ) -> Self {
        let (gw, gh) = (grid.width() as usize, grid.height() as usize);
        // Land raster cells, summed the same way.
        let mut land = vec![0u32; (gw + 1) * (gh + 1)];
        for r in 0..gh {
            let mut run = 0u32;
            for c in 0..gw {
                run += u32::from(grid.is_land_cell(c as i64, r as i64));
                land[(r + 1) * (gw + 1) + c + 1] = land[r * (gw + 1) + c + 1] + run;
            }
        }
        let hdr = grid.header();
        let s = f64::from(hdr.cell_m);
        let (ox, oy) = (f64::from(hdr.origin[0]), f64::from(hdr.origin[1]));
        let mut open = vec![false; w * h];
        for r in 0..h {
            for c in 0..w {
                let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                    .map(|(dc, dr)| local(c as f64 + dc, r as f64 + dr));
                let x0 = corners.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
                let x1 = corners
                    .iter()
                    .map(|p| p.0)
                    .fold(f64::NEG_INFINITY, f64::max);
                let y0 = corners.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
                let y1 = corners
                    .iter()
                    .map(|p| p.1)
                    .fold(f64::NEG_INFINITY, f64::max);
                let c0 = ((x0 - ox) / s).floor();
                let c1 = ((x1 - ox) / s).ceil();
                let r0 = ((y0 - oy) / s).floor();
                let r1 = ((y1 - oy) / s).ceil();
                // Off the raster is land: such a cell is never open.
                if c0 < 0.0 || r0 < 0.0 || c1 > gw as f64 || r1 > gh as f64 {
                    continue;
                }
                let (c0, c1, r0, r1) = (c0 as usize, c1 as usize, r0 as usize, r1 as usize);
                let at = |r: usize, c: usize| land[r * (gw + 1) + c];
                let count = at(r1, c1) + at(r0, c0) - at(r0, c1) - at(r1, c0);
                open[r * w + c] = count == 0;
            }
        }
        let mut closed = vec![0u32; (w + 1) * (h + 1)];
        for r in 0..h {
            let mut run = 0u32;
            for c in 0..w {
                run += u32::from(!open[r * w + c]);
                closed[(r + 1) * (w + 1) + c + 1] = closed[r * (w + 1) + c + 1] + run;
            }
        }
        Self { w, h, closed }
    }

    /// Whether the block and the [`OPEN_PAD_CELLS`] around it lie in the lattice and are all
    /// open water.
    fn holds(&self, b: Block) -> bool {
        let p = OPEN_PAD_CELLS;
        if b.col < p || b.row < p || b.col + b.side + p > self.w || b.row + b.side + p > self.h {
            return false;
        }
        let (c0, r0, c1, r1) = (b.col - p, b.row - p, b.col + b.side + p, b.row + b.side + p);
        let at = |r: usize, c: usize| self.closed[r * (self.w + 1) + c];
        at(r1, c1) + at(r0, c0) == at(r0, c1) + at(r1, c0)
    }
}

/// The centre if it is clear water, else the centre of the clear raster cell nearest to it
/// within the lattice cell spanned by corners `lo` and `hi` (metres), else of the nearest water
/// cell, or `None` for an all-land cell.
fn water_point(
    grid: &LandGrid<'_>,
    centre: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<(f64, f64)> {
    let margin = CLEARANCE_CELLS * grid.cell_m();
    let clear = |p: (f64, f64)| {
        let q = (p.0 as f32, p.1 as f32);
        grid.corridor_is_water(q, q, margin)
    };
    if clear(centre) {
        return Some(centre);
    }
    let h = grid.header();
    let s = f64::from(h.cell_m);
    let (ox, oy) = (f64::from(h.origin[0]), f64::from(h.origin[1]));
    let c0 = ((lo.0 - ox) / s).floor().max(0.0) as i64;
    let c1 = ((hi.0 - ox) / s).ceil().min(f64::from(h.width)) as i64;
    let r0 = ((lo.1 - oy) / s).floor().max(0.0) as i64;
    let r1 = ((hi.1 - oy) / s).ceil().min(f64::from(h.height)) as i64;
    // Nearest clear cell, else nearest water cell.
    let mut best: Option<(bool, f64, (f64, f64))> = None;
    for r in r0..r1 {
        for c in c0..c1 {
            let p = (ox + (c as f64 + 0.5) * s, oy + (r as f64 + 0.5) * s);
            let inside = p.0 >= lo.0 && p.0 < hi.0 && p.1 >= lo.1 && p.1 < hi.1;
            if !inside || grid.is_land_cell(c, r) {
                continue;
            }
            let cramped = !clear(p);
            let d = (p.0 - centre.0).powi(2) + (p.1 - centre.1).powi(2);
            if best.is_none_or(|(bc, bd, _)| (cramped, d) < (bc, bd)) {
                best = Some((cramped, d, p));
            }
        }
    }
    best.map(|(_, _, p)| p)
}

/// Connected components by breadth-first search, renumbered largest first (the edges are
/// symmetric: the segment test and the weights do not depend on direction).
fn components(edges: &[Vec<NavEdge>]) -> (Vec<u32>, Vec<usize>) {
    let n = edges.len();
    let mut comp = vec![u32::MAX; n];
    let mut sizes = Vec::new();
    for s in 0..n {
        if comp[s] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        comp[s] = id;
        let mut queue = std::collections::VecDeque::from([s]);
        let mut size = 0;
        while let Some(u) = queue.pop_front() {
            size += 1;
            for e in &edges[u] {
                let v = usize::from(e.to);
                if comp[v] == u32::MAX {
                    comp[v] = id;
                    queue.push_back(v);
                }
            }
        }
        sizes.push(size);
    }
    let mut order: Vec<u32> = (0..sizes.len() as u32).collect();
    order.sort_by_key(|&c| (std::cmp::Reverse(sizes[c as usize]), c));
    let mut rank = vec![0u32; sizes.len()];
    for (r, &c) in order.iter().enumerate() {
        rank[c as usize] = r as u32;
    }
    let sorted = order.iter().map(|&c| sizes[c as usize]).collect();
    (comp.iter().map(|&c| rank[c as usize]).collect(), sorted)
}
