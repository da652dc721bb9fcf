//! `vnplv plan`: the navigation graph, Floyd–Warshall, and `waypoints.bin`.

use std::time::Instant;

use serde::Serialize;
use vnplv_interfaces::WaypointHeader;
use vnplv_interfaces::waypoint_file::{Node, WaypointEncodeError, encode_node};

use crate::bbox::BBox;
use crate::floyd_warshall;
use crate::map_file_io::{MapFile, MapOpenError};
use crate::nav_graph::{GraphError, GraphOptions, NavGraph};
use crate::next_hop::{next_hop_codes, path_lengths};

/// The paper's RDP tolerance, degrees.
pub const EPSILON_DEG: f64 = 0.001;
/// Metres per unit of the lengths section: 4 m reaches 262 km in a `u16`.
pub const LENGTH_UNIT_M: f32 = 4.0;

/// What `vnplv plan` needs besides the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Lattice and weights.
    pub graph: GraphOptions,
    /// Store the path-length section.
    pub lengths: bool,
    /// RDP tolerance, degrees.
    pub epsilon_deg: f64,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            graph: GraphOptions::default(),
            lengths: false,
            epsilon_deg: EPSILON_DEG,
        }
    }
}

/// Why no table could be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The map could not be read.
    #[error(transparent)]
    Map(#[from] MapOpenError),
    /// The map's box is invalid.
    #[error("the map's box is invalid")]
    BadBox,
    /// The graph could not be made.
    #[error(transparent)]
    Graph(#[from] GraphError),
    /// The table could not be encoded.
    #[error(transparent)]
    Encode(#[from] WaypointEncodeError),
    /// The RDP tolerance is not usable.
    #[error("epsilon must be a non-negative number of degrees")]
    BadEpsilon,
}

/// A pocket of water that no route from the main water reaches.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Pocket {
    /// Nodes in it.
    pub nodes: usize,
    /// One of its nodes, `[lon, lat]`.
    pub at: [f64; 2],
}

/// What `vnplv plan --json` prints.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PlanSummary {
    /// Water nodes.
    pub nodes: usize,
    /// Directed edges.
    pub edges: usize,
    /// Floyd–Warshall wall time, milliseconds.
    pub floyd_ms: f64,
    /// Next-hop derivation time, milliseconds.
    pub next_hop_ms: f64,
    /// Size of `waypoints.bin`, bytes.
    pub table_bytes: usize,
    /// Lattice columns and rows.
    pub lattice: [u16; 2],
    /// Lattice spacing, degrees.
    pub grid_deg: f64,
    /// The largest block of open water planned as one node, lattice cells a side.
    pub coarsen: u16,
    /// Nodes that are blocks of more than one cell.
    pub block_nodes: usize,
    /// RDP tolerance, metres.
    pub epsilon_m: f32,
    /// Connected components of the water graph.
    pub components: usize,
    /// Water the largest component does not reach.
    pub pockets: Vec<Pocket>,
}

/// Plans the table for `map`; returns the bytes of `waypoints.bin` and the summary.
pub fn plan(map: &MapFile, opts: PlanOptions) -> Result<(Vec<u8>, PlanSummary), PlanError> {
    let grid = map.grid()?;
    let frame = map.frame()?;
    let bbox = BBox::from_array(grid.header().bbox).map_err(|_| PlanError::BadBox)?;
    if !(opts.epsilon_deg.is_finite() && opts.epsilon_deg >= 0.0) {
        return Err(PlanError::BadEpsilon);
    }
    let graph = NavGraph::build(&grid, &frame, bbox, opts.graph)?;
    let n = graph.nodes.len();
    let t0 = Instant::now();
    let dist = floyd_warshall::blocked(&graph.initial_costs(), n);
    let floyd_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let codes = next_hop_codes(&graph, &dist);
    let next_hop_ms = t1.elapsed().as_secs_f64() * 1e3;
    let lengths: Vec<u8> = if opts.lengths {
        path_lengths(&graph, &dist, &codes, LENGTH_UNIT_M)
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect()
    } else {
        Vec::new()
    };
    let mut nodes: Vec<u8> = Vec::with_capacity(n * vnplv_interfaces::waypoint_file::NODE_LEN);
    for (node, edges) in graph.nodes.iter().zip(&graph.edges) {
        let near: Vec<u16> = edges.iter().map(|e| e.to).collect();
        let record = Node {
            x: node.x as f32,
            y: node.y as f32,
            col: node.col,
            row: node.row,
        };
        // The graph keeps each node within the codes (`GraphError::TooManyNeighbours`).
        let bytes =
            encode_node(&record, &near).ok_or(PlanError::Graph(GraphError::TooManyNeighbours {
                node: nodes.len() / vnplv_interfaces::waypoint_file::NODE_LEN,
                degree: near.len(),
            }))?;
        nodes.extend_from_slice(&bytes);
    }
    let lattice: Vec<u8> = graph
        .cell_node
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    // A degree of longitude and one of latitude in metres, near enough for a fallback.
    let lat = frame.reference().lat.to_radians();
    let degree_m = [111_413.0 * lat.cos(), 111_133.0];
    let (origin, step) = lattice_affine(&graph, degree_m.map(|m| m * graph.grid_deg));
    let header = WaypointHeader {
        nodes: n as u32,
        lattice: graph.lattice,
        map_checksum: grid.checksum(),
        lattice_origin: origin,
        lattice_step: step,
        epsilon_m: (opts.epsilon_deg * frame.metres_per_degree()) as f32,
        length_unit_m: LENGTH_UNIT_M,
        grid_deg: graph.grid_deg,
        has_lengths: opts.lengths,
    };
    let sections: [&[u8]; 4] = [&nodes, &lattice, &codes, &lengths];
    let mut bytes = header.encode(&sections)?.to_vec();
    for s in sections {
        bytes.extend_from_slice(s);
    }
    let pockets = graph
        .component_sizes
        .iter()
        .enumerate()
        .skip(1)
        .map(|(c, &size)| {
            let i = graph
                .component
                .iter()
                .position(|&k| k as usize == c)
                .unwrap_or(0);
            let g = &graph.nodes[i];
            let at = frame
                .to_geo(vnplv_interfaces::Local { x: g.x, y: g.y })
                .map(|p| [p.lon, p.lat])
                .unwrap_or([f64::NAN; 2]);
            Pocket { nodes: size, at }
        })
        .collect();
    let summary = PlanSummary {
        nodes: n,
        edges: graph.edge_count(),
        floyd_ms,
        next_hop_ms,
        table_bytes: bytes.len(),
        lattice: graph.lattice,
        grid_deg: graph.grid_deg,
        coarsen: opts.graph.coarsen,
        block_nodes: graph.nodes.iter().filter(|n| n.side > 1).count(),
        epsilon_m: header.epsilon_m,
        components: graph.component_sizes.len(),
        pockets,
    };
    Ok((bytes, summary))
}

/// A least-squares affine fit of lattice cell → metres, for the table's header: the snap
/// search starts from it and then measures true distances. An axis the nodes do not spread
/// along (all in one column, or one row) takes the lattice's own step there, `fallback`:
/// 1 m a column put a point 5 m across a one-column channel five columns away.
fn lattice_affine(graph: &NavGraph, fallback: [f64; 2]) -> ([f32; 2], [f32; 2]) {
    let fit = |pairs: &mut dyn Iterator<Item = (f64, f64)>, fallback: f64| {
        let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (x, y) in pairs {
            n += 1.0;
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
        }
        let den = n * sxx - sx * sx;
        let slope = if den.abs() > 0.0 {
            (n * sxy - sx * sy) / den
        } else {
            fallback
        };
        let slope = if slope > 0.0 { slope } else { fallback };
        (((sy - slope * sx) / n.max(1.0)) as f32, slope as f32)
    };
    let (ox, sx) = fit(
        &mut graph.nodes.iter().map(|n| (f64::from(n.col), n.x)),
        fallback[0],
    );
    let (oy, sy) = fit(
        &mut graph.nodes.iter().map(|n| (f64::from(n.row), n.y)),
        fallback[1],
    );
    ([ox, oy], [sx, sy])
}
