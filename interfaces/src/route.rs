//! The route query: (origin, destination) in metres → land-safe waypoints, without a heap.
//!
//! 1. Each end is snapped to the nearest planner node joined to it by a straight line of water
//!    (searched over the lattice cells around it); the origin's node must also reach the
//!    destination's, so a vessel in a pocket of water is told "no route", not given a route
//!    from a node it cannot get to. If none does, the destination is snapped instead to the
//!    nearest node it sees that the origin's nearest reaches (its nearest may lie in a pocket
//!    while other water is in sight).
//! 2. Next hops are followed from node to node into a fixed-capacity buffer.
//! 3. The path — origin, nodes, destination — is simplified by land-safe
//!    Ramer–Douglas–Peucker ([`crate::rdp`]) with the table's ε, keeping a chord only if half a
//!    map cell of water lies either side of it ([`CLEARANCE_CELLS`]): a hull does not hold a
//!    line exactly. The planner's edges without that clearance are not refused but cost three
//!    times their length (`vnplv plan`), so its paths keep it wherever the water allows.
//!
//! The offline `vnplv route` and the onboard controller both call [`RoutePlanner::route`].

use heapless::Vec;

use crate::rdp::{SimplifyError, simplify_in_water};
use crate::waypoint_file::{NextHop, WaypointTable};
use crate::{LandGrid, NodeIndex};

/// Lattice cells searched around an end point for a node to snap to, in each direction, past
/// the error of the table's cell estimate ([`WaypointTable::approx_cell`]).
pub const SNAP_RADIUS_CELLS: i32 = 3;
/// The most lattice cells the cell estimate may be off by at a node of a usable table: the
/// snap search grows by that error, and its cost with its square.
pub const MAX_CELL_ERROR: i32 = 16;
/// Water either side of a simplified leg, in map cells.
pub const CLEARANCE_CELLS: f32 = 0.5;

/// Why a table cannot be used with a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteSetupError {
    /// The table was planned on another map.
    MapMismatch {
        /// The map checksum the table records.
        table: u32,
        /// The map's own checksum.
        map: u32,
    },
    /// A node of the table lies on the map's land.
    NodeOnLand {
        /// The node.
        node: NodeIndex,
    },
    /// The header's cell estimate misses a node's own lattice cell by more than
    /// [`MAX_CELL_ERROR`] cells: end points could not be snapped to the nodes around them.
    CellEstimateOff {
        /// A node it misses most.
        node: NodeIndex,
        /// By how many cells.
        cells: u32,
    },
    /// A next hop of the table crosses the map's land: a table with a valid checksum but not
    /// made by `vnplv plan` for this map (crafted, or from another planner), which would be
    /// followed onto the shore.
    HopOverLand {
        /// The node the hop leaves.
        from: NodeIndex,
        /// The neighbour it steps to.
        to: NodeIndex,
    },
}

impl core::fmt::Display for RouteSetupError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RouteSetupError::MapMismatch { table, map } => write!(
                f,
                "waypoint table was planned on map {table:#010x}, not on this map ({map:#010x}); run vnplv plan again"
            ),
            RouteSetupError::NodeOnLand { node } => write!(
                f,
                "waypoint table node {node} lies on the map's land; run vnplv plan again"
            ),
            RouteSetupError::CellEstimateOff { node, cells } => write!(
                f,
                "waypoint table's lattice fit misses node {node}'s cell by {cells} cells (at most {MAX_CELL_ERROR}); run vnplv plan again"
            ),
            RouteSetupError::HopOverLand { from, to } => write!(
                f,
                "waypoint table steps from node {from} to node {to} across the map's land; run vnplv plan again"
            ),
        }
    }
}

impl core::error::Error for RouteSetupError {}

/// Why no route was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteError {
    /// A coordinate is NaN or infinite.
    NotFinite,
    /// The origin lies on (buffered) land or off the map.
    OriginOnLand,
    /// The destination lies on (buffered) land or off the map.
    DestinationOnLand,
    /// No planner node within reach of the origin by a straight line of water.
    OriginUnreachable,
    /// No planner node within reach of the destination by a straight line of water.
    DestinationUnreachable,
    /// The nodes near the origin cannot reach those near the destination.
    NoRoute,
    /// The path has more points than the buffers hold.
    BufferTooSmall {
        /// Points the path needs.
        needed: usize,
        /// The buffers' capacity.
        capacity: usize,
    },
    /// Next hops did not lead to the destination: the table is corrupt.
    BrokenTable,
}

impl core::fmt::Display for RouteError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RouteError::NotFinite => f.write_str("a coordinate is NaN or infinite"),
            RouteError::OriginOnLand => f.write_str("the origin is on land or off the map"),
            RouteError::DestinationOnLand => {
                f.write_str("the destination is on land or off the map")
            }
            RouteError::OriginUnreachable => {
                f.write_str("no planner node is in clear water reach of the origin")
            }
            RouteError::DestinationUnreachable => {
                f.write_str("no planner node is in clear water reach of the destination")
            }
            RouteError::NoRoute => f.write_str("no water route joins origin and destination"),
            RouteError::BufferTooSmall { needed, capacity } => {
                write!(f, "route needs {needed} points, buffers hold {capacity}")
            }
            RouteError::BrokenTable => f.write_str("next hops do not reach the destination"),
        }
    }
}

impl core::error::Error for RouteError {}

impl From<SimplifyError> for RouteError {
    fn from(e: SimplifyError) -> Self {
        match e {
            SimplifyError::Capacity { points, capacity } => RouteError::BufferTooSmall {
                needed: points,
                capacity,
            },
        }
    }
}

/// What a route query found, besides its waypoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteSummary {
    /// The node the origin snapped to.
    pub origin_node: NodeIndex,
    /// The node the destination snapped to.
    pub destination_node: NodeIndex,
    /// Length of the simplified route, metres.
    pub length_m: f32,
    /// Length of the unsimplified path (origin, nodes, destination), metres.
    pub path_length_m: f32,
}

/// The fixed-capacity buffers of a route query: the full path, the simplifier's stack, and
/// the waypoints. `N` bounds the path's points; a table of `n` nodes needs at most `n + 2`.
#[derive(Debug, Clone, Default)]
pub struct RouteBuffers<const N: usize> {
    path: Vec<[f32; 2], N>,
    stack: Vec<(u16, u16), N>,
    waypoints: Vec<[f32; 2], N>,
}

impl<const N: usize> RouteBuffers<N> {
    /// Empty buffers.
    pub const fn new() -> Self {
        Self {
            path: Vec::new(),
            stack: Vec::new(),
            waypoints: Vec::new(),
        }
    }

    /// The waypoints of the last successful query: origin first, destination last.
    pub fn waypoints(&self) -> &[[f32; 2]] {
        &self.waypoints
    }

    /// The unsimplified path of the last successful query.
    pub fn path(&self) -> &[[f32; 2]] {
        &self.path
    }
}

/// A waypoint table checked against its map, ready for queries.
#[derive(Debug, Clone, Copy)]
pub struct RoutePlanner<'a> {
    table: WaypointTable<'a>,
    grid: LandGrid<'a>,
    /// Lattice cells searched around an end point's estimated cell, in each direction.
    snap_radius: i32,
}

impl<'a> RoutePlanner<'a> {
    /// Pairs a table with the map it was planned on, after checking that its nodes lie in
    /// water and that every next hop it holds sails a straight line of water.
    ///
    /// The checksums only say that the table names this map. The check reads every next-hop
    /// node's neighbour list once and walks each edge.
    pub fn new(table: WaypointTable<'a>, grid: LandGrid<'a>) -> Result<Self, RouteSetupError> {
        let (t, m) = (table.header().map_checksum, grid.checksum());
        if t != m {
            return Err(RouteSetupError::MapMismatch { table: t, map: m });
        }
        hops_stay_in_water(&table, &grid)?;
        let snap_radius = SNAP_RADIUS_CELLS + cell_estimate_error(&table)?;
        Ok(Self {
            table,
            grid,
            snap_radius,
        })
    }

    /// The table.
    pub fn table(&self) -> &WaypointTable<'a> {
        &self.table
    }

    /// The land grid.
    pub fn grid(&self) -> &LandGrid<'a> {
        &self.grid
    }

    /// The route from `from` to `to` (metres in the map's frame), into `buf`.
    pub fn route<const N: usize>(
        &self,
        from: [f32; 2],
        to: [f32; 2],
        buf: &mut RouteBuffers<N>,
    ) -> Result<RouteSummary, RouteError> {
        buf.path.clear();
        buf.waypoints.clear();
        if !from.iter().chain(&to).all(|v| v.is_finite()) {
            return Err(RouteError::NotFinite);
        }
        if self.grid.is_land(from[0], from[1]) {
            return Err(RouteError::OriginOnLand);
        }
        if self.grid.is_land(to[0], to[1]) {
            return Err(RouteError::DestinationOnLand);
        }
        let dest = self
            .snap(to, None)
            .ok_or(RouteError::DestinationUnreachable)?;
        let (origin, dest) = match self.snap(from, Some(dest)) {
            Some(o) => (o, dest),
            // The destination's nearest node may lie in a pocket of water while it also sees
            // a node of the origin's water: snapped from the origin's side, the pair routes
            // (the graph is undirected, so each end reaches the other).
            None => match self.snap(from, None) {
                Some(o) => (o, self.snap(to, Some(o)).ok_or(RouteError::NoRoute)?),
                None => return Err(RouteError::OriginUnreachable),
            },
        };
        let hops = self.count_hops(origin, dest)?;
        let needed = hops + 3;
        if needed > N {
            return Err(RouteError::BufferTooSmall {
                needed,
                capacity: N,
            });
        }
        let full = RouteError::BufferTooSmall {
            needed,
            capacity: N,
        };
        buf.path.push(from).map_err(|_| full)?;
        let mut at = origin;
        loop {
            let n = self.table.node(at);
            // An end placed on a node would repeat it: a zero-length leg has no heading.
            if buf.path.last() != Some(&[n.x, n.y]) {
                buf.path.push([n.x, n.y]).map_err(|_| full)?;
            }
            match self.table.next_hop(at, dest) {
                NextHop::Here => break,
                NextHop::Step(next) => at = next,
                NextHop::Unreachable => return Err(RouteError::BrokenTable),
            }
        }
        if buf.path.last() == Some(&to) && buf.path.len() > 1 {
            buf.path.pop();
        }
        buf.path.push(to).map_err(|_| full)?;
        simplify_in_water(
            &buf.path,
            self.table.header().epsilon_m,
            CLEARANCE_CELLS * self.grid.cell_m(),
            &self.grid,
            &mut buf.stack,
            &mut buf.waypoints,
        )?;
        Ok(RouteSummary {
            origin_node: origin,
            destination_node: dest,
            length_m: polyline_length(&buf.waypoints),
            path_length_m: polyline_length(&buf.path),
        })
    }

    /// Steps from `origin` to `dest` by next hops; more than the node count means a loop.
    fn count_hops(&self, origin: NodeIndex, dest: NodeIndex) -> Result<usize, RouteError> {
        let mut at = origin;
        for hops in 0..=usize::from(self.table.node_count()) {
            match self.table.next_hop(at, dest) {
                NextHop::Here => return Ok(hops),
                NextHop::Step(next) => at = next,
                NextHop::Unreachable => return Err(RouteError::NoRoute),
            }
        }
        Err(RouteError::BrokenTable)
    }

    /// The nearest node joined to `p` by a straight line of water (and, if `reach` is given,
    /// with a route to it), among the lattice cells around `p`.
    pub fn snap(&self, p: [f32; 2], reach: Option<NodeIndex>) -> Option<NodeIndex> {
        let (c0, r0) = self.table.approx_cell(p[0], p[1])?;
        let mut best: Option<(f32, NodeIndex)> = None;
        let k = self.snap_radius;
        for dr in -k..=k {
            for dc in -k..=k {
                let Some(i) = self.table.node_at(c0 + dc, r0 + dr) else {
                    continue;
                };
                let n = self.table.node(i);
                let d2 = (n.x - p[0]) * (n.x - p[0]) + (n.y - p[1]) * (n.y - p[1]);
                if best.is_some_and(|(b, _)| b <= d2) {
                    continue;
                }
                let reaches =
                    reach.is_none_or(|t| self.table.next_hop(i, t) != NextHop::Unreachable);
                if reaches && self.grid.segment_is_water((p[0], p[1]), (n.x, n.y)) {
                    best = Some((d2, i));
                }
            }
        }
        best.map(|(_, i)| i)
    }
}

/// How many lattice cells the header's affine cell estimate misses a node's own cell by, at
/// most: one straight fit of column and row to metres cannot follow meridians converging in a
/// tall box far north or south (4,620 nodes at 84–85.5° N: up to 6 cells), and a search of a
/// fixed ±3 cells around it missed nodes joined to the point by water.
fn cell_estimate_error(table: &WaypointTable<'_>) -> Result<i32, RouteSetupError> {
    let mut worst = (0u32, 0);
    for node in 0..table.node_count() {
        let n = table.node(node);
        let off = table.approx_cell(n.x, n.y).map_or(u32::MAX, |(c, r)| {
            c.abs_diff(i32::from(n.col))
                .max(r.abs_diff(i32::from(n.row)))
        });
        if off > worst.0 {
            worst = (off, node);
        }
    }
    match worst {
        (cells, node) if cells > MAX_CELL_ERROR as u32 => {
            Err(RouteSetupError::CellEstimateOff { node, cells })
        }
        (cells, _) => Ok(cells as i32),
    }
}

/// Checks that every node of `table` is water in `grid` and that the edge to each of its
/// neighbours (every step a next hop may take) is a segment of water.
fn hops_stay_in_water(
    table: &WaypointTable<'_>,
    grid: &LandGrid<'_>,
) -> Result<(), RouteSetupError> {
    // Nodes first: a node on land is the fault, not the hops into it.
    for node in 0..table.node_count() {
        let a = table.node(node);
        if grid.is_land(a.x, a.y) {
            return Err(RouteSetupError::NodeOnLand { node });
        }
    }
    for from in 0..table.node_count() {
        let a = table.node(from);
        for to in table.neighbours(from) {
            let b = table.node(to);
            if !grid.segment_is_water((a.x, a.y), (b.x, b.y)) {
                return Err(RouteSetupError::HopOverLand { from, to });
            }
        }
    }
    Ok(())
}

/// Length of a polyline, metres.
pub fn polyline_length(points: &[[f32; 2]]) -> f32 {
    points
        .windows(2)
        .map(|w| libm::hypotf(w[1][0] - w[0][0], w[1][1] - w[0][1]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;
    use std::vec::Vec;

    /// A 100 m square in 10 m cells with a land wall at x 40..60 for y < 80; lattice nodes every
    /// 20 m, none on the wall.
    fn world() -> (Vec<u8>, Vec<u8>) {
        let map = fixtures::map(10, 10, |c, r| (4..6).contains(&c) && r < 8);
        let table = fixtures::table(&map, 5, 5, |c, r| c != 2 || r == 4);
        (map, table)
    }

    /// `table`, relabelled as planned on `map` (its checksums made to agree): what a table
    /// made for another map, or crafted, looks like to the reader.
    fn relabelled(mut table: Vec<u8>, map: &[u8]) -> Vec<u8> {
        table[24..28].copy_from_slice(&map[92..96]);
        resealed(table)
    }

    /// `table` with its checksum made right again after an edit.
    fn resealed(mut table: Vec<u8>) -> Vec<u8> {
        let crc = crate::checksum::crc32(&[&table[..60], &table[64..]]);
        table[60..64].copy_from_slice(&crc.to_le_bytes());
        table
    }

    proptest::proptest! {
        /// Past the checksum: a table with any fields, sections or hops set to any bytes and
        /// resealed is refused, or routes without panicking, every route it gives in water.
        #[test]
        fn resealed_tables_with_any_bytes_never_panic_the_planner(
            edits in proptest::collection::vec((0usize..4096, proptest::prelude::any::<u8>()), 1..8),
        ) {
            let (map, table) = world();
            let mut table = table;
            for (at, v) in edits {
                let at = at % table.len();
                // The checksum itself is rewritten below.
                if !(60..64).contains(&at) {
                    table[at] = v;
                }
            }
            let table = resealed(table);
            let grid = LandGrid::from_bytes(&map).unwrap();
            let Ok(t) = WaypointTable::from_bytes(&table) else { return Ok(()) };
            let Ok(planner) = RoutePlanner::new(t, grid) else { return Ok(()) };
            let mut buf = RouteBuffers::<64>::new();
            for from in [[10.0, 10.0], [90.0, 10.0], [10.0, 95.0], [50.0, 90.0]] {
                for to in [[90.0, 15.0], [15.0, 15.0], [95.0, 95.0]] {
                    if planner.route(from, to, &mut buf).is_ok() {
                        for w in buf.waypoints().windows(2) {
                            proptest::prop_assert!(grid.segment_is_water((w[0][0], w[0][1]), (w[1][0], w[1][1])));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn an_end_snaps_to_its_node_though_the_cell_estimate_is_cells_off() {
        // The header's one affine fit of lattice to metres misses cells far north (up to 6 at
        // 84-85.5° N); a search of a fixed ±3 cells around its estimate missed the nodes there.
        let map = fixtures::map(20, 6, |_, _| false);
        let mut table = fixtures::table(&map, 10, 3, |_, _| true);
        // 10 m a column where the nodes are 20 m apart: node column c is estimated at 2c.
        table[36..40].copy_from_slice(&10.0f32.to_le_bytes());
        let table = resealed(table);
        let t = WaypointTable::from_bytes(&table).unwrap();
        let node = t.node_at(4, 0).unwrap();
        assert_eq!(t.approx_cell(90.0, 10.0), Some((8, 0)));
        let planner = RoutePlanner::new(t, LandGrid::from_bytes(&map).unwrap()).unwrap();
        assert_eq!(planner.snap([90.0, 10.0], None), Some(node));
        // A fit that misses by more than the search may grow is refused.
        let mut table = fixtures::table(&fixtures::map(200, 6, |_, _| false), 100, 3, |_, _| true);
        table[36..40].copy_from_slice(&10.0f32.to_le_bytes());
        let table = resealed(table);
        let e = RoutePlanner::new(
            WaypointTable::from_bytes(&table).unwrap(),
            LandGrid::from_bytes(&fixtures::map(200, 6, |_, _| false)).unwrap(),
        )
        .unwrap_err();
        assert!(
            matches!(e, RouteSetupError::CellEstimateOff { .. }),
            "{e:?}"
        );
    }

    #[test]
    fn a_table_whose_next_hop_crosses_land_is_refused() {
        // Its checksums were all the planner checked: the controller followed such a table
        // onto the shore, and only the safety mask refused the moves.
        let open = fixtures::map(10, 10, |_, _| false);
        // Land in map column 2 (x 20..30), between the nodes at x 10 and x 30.
        let walled = fixtures::map(10, 10, |c, _| c == 2);
        let table = relabelled(fixtures::table(&open, 5, 5, |_, _| true), &walled);
        let grid = LandGrid::from_bytes(&walled).unwrap();
        let e = RoutePlanner::new(WaypointTable::from_bytes(&table).unwrap(), grid).unwrap_err();
        assert!(matches!(e, RouteSetupError::HopOverLand { .. }), "{e:?}");
        let RouteSetupError::HopOverLand { from, to } = e else {
            return;
        };
        let t = WaypointTable::from_bytes(&table).unwrap();
        let (a, b) = (t.node(from), t.node(to));
        assert!(!grid.segment_is_water((a.x, a.y), (b.x, b.y)));
    }

    #[test]
    fn a_table_with_a_node_on_land_is_refused() {
        let open = fixtures::map(10, 10, |_, _| false);
        // Land under the node of lattice cell (2, 3), at (50, 70).
        let walled = fixtures::map(10, 10, |c, r| (c, r) == (5, 7));
        let table = relabelled(fixtures::table(&open, 5, 5, |_, _| true), &walled);
        let t = WaypointTable::from_bytes(&table).unwrap();
        let grid = LandGrid::from_bytes(&walled).unwrap();
        let node = t.node_at(2, 3).unwrap();
        assert_eq!(
            RoutePlanner::new(t, grid).unwrap_err(),
            RouteSetupError::NodeOnLand { node }
        );
    }

    #[test]
    fn routes_around_the_wall() {
        let (map, table) = world();
        let grid = LandGrid::from_bytes(&map).unwrap();
        let planner = RoutePlanner::new(WaypointTable::from_bytes(&table).unwrap(), grid).unwrap();
        let mut buf = RouteBuffers::<32>::new();
        let s = planner.route([12.0, 8.0], [88.0, 8.0], &mut buf).unwrap();
        let w = buf.waypoints();
        assert_eq!(w.first(), Some(&[12.0, 8.0]));
        assert_eq!(w.last(), Some(&[88.0, 8.0]));
        assert!(w.len() >= 3, "must go over the wall: {w:?}");
        for seg in w.windows(2) {
            assert!(
                grid.segment_is_water((seg[0][0], seg[0][1]), (seg[1][0], seg[1][1])),
                "{seg:?}"
            );
        }
        assert!(s.length_m <= s.path_length_m + 1e-3);
        assert!(
            s.length_m > 2.0 * 72.0,
            "over the wall top at y 80: {}",
            s.length_m
        );
        assert_eq!(planner.table().node(s.origin_node).col, 0);
    }

    #[test]
    fn each_failure_has_its_error() {
        let (map, table) = world();
        let grid = LandGrid::from_bytes(&map).unwrap();
        let planner = RoutePlanner::new(WaypointTable::from_bytes(&table).unwrap(), grid).unwrap();
        let mut buf = RouteBuffers::<32>::new();
        assert_eq!(
            planner.route([f32::NAN, 0.0], [88.0, 8.0], &mut buf),
            Err(RouteError::NotFinite)
        );
        assert_eq!(
            planner.route([45.0, 8.0], [88.0, 8.0], &mut buf),
            Err(RouteError::OriginOnLand)
        );
        assert_eq!(
            planner.route([12.0, 8.0], [45.0, 8.0], &mut buf),
            Err(RouteError::DestinationOnLand)
        );
        assert_eq!(
            planner.route([12.0, 8.0], [500.0, 8.0], &mut buf),
            Err(RouteError::DestinationOnLand)
        );
        let mut tiny = RouteBuffers::<4>::new();
        assert!(matches!(
            planner.route([12.0, 8.0], [88.0, 8.0], &mut tiny),
            Err(RouteError::BufferTooSmall { capacity: 4, .. })
        ));
        assert!(
            tiny.waypoints().is_empty(),
            "a failed route leaves no waypoints"
        );
    }

    #[test]
    fn a_destination_beside_a_pocket_routes_through_the_water_it_shares_with_the_origin() {
        // Open water; lattice nodes in columns 0..=11 and one lone node at (14, 5), which no
        // hop reaches. A destination 3 m from it also sees node (11, 5) of the origin's water:
        // snapped to the lone node alone, it was told "no route".
        let map = fixtures::map(40, 20, |_, _| false);
        let table = fixtures::table(&map, 20, 10, |c, r| c <= 11 || (c, r) == (14, 5));
        let grid = LandGrid::from_bytes(&map).unwrap();
        let planner = RoutePlanner::new(WaypointTable::from_bytes(&table).unwrap(), grid).unwrap();
        let mut buf = RouteBuffers::<64>::new();
        let to = [293.0, 110.0];
        assert!(planner.route([50.0, 110.0], to, &mut buf).is_ok());
        assert_eq!(buf.waypoints().last(), Some(&to));
        // From the pocket's own side, with nothing else in sight, there is still no route.
        let lone = fixtures::table(&map, 20, 10, |c, r| c <= 3 || (c, r) == (14, 5));
        let grid = LandGrid::from_bytes(&map).unwrap();
        let planner = RoutePlanner::new(WaypointTable::from_bytes(&lone).unwrap(), grid).unwrap();
        assert_eq!(
            planner.route([50.0, 110.0], to, &mut buf),
            Err(RouteError::NoRoute)
        );
    }

    #[test]
    fn separate_waters_have_no_route() {
        // The wall reaches the top: two basins.
        let map = fixtures::map(10, 10, |c, _| (4..6).contains(&c));
        let table = fixtures::table(&map, 5, 5, |c, _| c != 2);
        let grid = LandGrid::from_bytes(&map).unwrap();
        let planner = RoutePlanner::new(WaypointTable::from_bytes(&table).unwrap(), grid).unwrap();
        let mut buf = RouteBuffers::<32>::new();
        assert_eq!(
            planner.route([12.0, 8.0], [88.0, 8.0], &mut buf),
            Err(RouteError::NoRoute)
        );
        assert!(planner.route([12.0, 8.0], [12.0, 88.0], &mut buf).is_ok());
    }

    #[test]
    fn a_table_for_another_map_is_refused() {
        let (map, table) = world();
        let other = fixtures::map(10, 10, |_, _| false);
        let grid = LandGrid::from_bytes(&other).unwrap();
        let t = WaypointTable::from_bytes(&table).unwrap();
        assert!(matches!(
            RoutePlanner::new(t, grid),
            Err(RouteSetupError::MapMismatch { .. })
        ));
        let _ = map;
    }
}
