//! A map folder planned once, and its water cells: what the planner tests of both shipped maps
//! check their tables against.

use std::path::Path;

use vnplv_interfaces::{Cell, LandGrid};
use vnplv_tools::bbox::BBox;
use vnplv_tools::floyd_warshall;
use vnplv_tools::map_file_io::MapFile;
use vnplv_tools::nav_graph::{GraphOptions, NavGraph};
use vnplv_tools::plan::{PlanOptions, plan};

/// A map with its lattice graph, all-pairs costs and waypoint table, as `vnplv plan` makes it.
pub struct Planned {
    pub map: MapFile,
    pub graph: NavGraph,
    pub dist: Vec<f32>,
    pub table: Vec<u8>,
}

impl Planned {
    /// Plans the map folder `dir` with `opts`.
    pub fn new(dir: &Path, opts: GraphOptions) -> Self {
        let map = MapFile::open(dir).unwrap();
        let grid = map.grid().unwrap();
        let frame = map.frame().unwrap();
        let bbox = BBox::from_array(grid.header().bbox).unwrap();
        let graph = NavGraph::build(&grid, &frame, bbox, opts).unwrap();
        let dist = floyd_warshall::blocked(&graph.initial_costs(), graph.nodes.len());
        let (table, _) = plan(
            &map,
            PlanOptions {
                graph: opts,
                ..PlanOptions::default()
            },
        )
        .unwrap();
        Self {
            map,
            graph,
            dist,
            table,
        }
    }
}

/// Centres of every water cell of `grid`, metres.
pub fn water_cell_centres(grid: &LandGrid<'_>) -> Vec<[f32; 2]> {
    let mut v = Vec::new();
    for row in 0..grid.height() {
        for col in 0..grid.width() {
            if !grid.is_land_cell(i64::from(col), i64::from(row)) {
                let (x, y) = grid.cell_centre(Cell { col, row });
                v.push([x, y]);
            }
        }
    }
    v
}
