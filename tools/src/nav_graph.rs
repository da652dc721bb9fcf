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

use vnplv_interfaces::route::CLEARANCE_CELLS;
use vnplv_interfaces::waypoint_file::NO_NODE;
use vnplv_interfaces::{Action, LandGrid, LocalFrame, LonLat};

use crate::bbox::BBox;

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
}

impl Default for GraphOptions {
    fn default() -> Self {
        Self {
            grid_deg: 0.002,
            near_weight: 3.0,
            far_weight: 1.5,
        }
    }
}

/// Why no graph could be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GraphError {
    /// The spacing is not a usable number.
    #[error("--grid-deg must be a positive number of degrees (got {0})")]
    BadSpacing(f64),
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

/// One node: a water cell of the lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavNode {
    /// Metres east in the map's frame.
    pub x: f64,
    /// Metres north.
    pub y: f64,
    /// Lattice column (east).
    pub col: u16,
    /// Lattice row (north).
    pub row: u16,
}

/// An edge out of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavEdge {
    /// The node it leads to.
    pub to: u16,
    /// Its lattice step.
    pub action: Action,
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
    /// Node index of each lattice cell, row-major, [`NO_NODE`] for land.
    pub cell_node: Vec<u16>,
    /// Edges out of each node, at most eight.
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
        let (w, h) = (cols as usize, rows as usize);
        let centre = |c: usize, r: usize| {
            let p = frame.to_local(LonLat {
                lon: bbox.west + (c as f64 + 0.5) * g,
                lat: bbox.south + (r as f64 + 0.5) * g,
            });
            (p.x, p.y)
        };
        let mut land = vec![false; w * h];
        let mut nodes = Vec::new();
        let mut cell_node = vec![NO_NODE; w * h];
        for r in 0..h {
            for c in 0..w {
                let (cx, cy) = centre(c, r);
                if grid.is_land(cx as f32, cy as f32) {
                    land[r * w + c] = true;
                }
                let corner = |dc: f64, dr: f64| {
                    let p = frame.to_local(LonLat {
                        lon: bbox.west + (c as f64 + dc) * g,
                        lat: bbox.south + (r as f64 + dr) * g,
                    });
                    (p.x, p.y)
                };
                let Some((x, y)) = water_point(grid, (cx, cy), corner(0.0, 0.0), corner(1.0, 1.0))
                else {
                    continue;
                };
                if nodes.len() >= MAX_PLAN_NODES {
                    return Err(GraphError::TooManyNodes(nodes.len() + 1));
                }
                cell_node[r * w + c] = nodes.len() as u16;
                nodes.push(NavNode {
                    x,
                    y,
                    col: c as u16,
                    row: r as u16,
                });
            }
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
        let edges: Vec<Vec<NavEdge>> = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                Action::ALL
                    .iter()
                    .filter_map(|&a| {
                        let (dx, dy) = a.offset();
                        let (c, r) = (
                            i32::from(n.col) + i32::from(dx),
                            i32::from(n.row) + i32::from(dy),
                        );
                        if c < 0 || r < 0 || c as usize >= w || r as usize >= h {
                            return None;
                        }
                        let j = cell_node[r as usize * w + c as usize];
                        if j == NO_NODE {
                            return None;
                        }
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
                                action: a,
                                cost: length_m * w,
                                length_m,
                            }
                        })
                    })
                    .collect()
            })
            .collect();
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
