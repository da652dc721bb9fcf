//! The planner on the shipped wide map (`data/halifax-wide`: a 0.003° lattice near land, open
//! water in blocks of up to 8 × 8 cells): the shipped table is what `plan` makes, every edge
//! of the coarse graph lies in water, Floyd–Warshall agrees with Dijkstra, and routes between
//! random water points stay in water.

mod planned_map;

use planned_map::Planned;

use std::path::PathBuf;
use std::sync::OnceLock;

use petgraph::algo::dijkstra;
use petgraph::graph::{DiGraph, NodeIndex};
use proptest::prelude::*;
use vnplv_interfaces::{RouteBuffers, RouteError, RoutePlanner, WaypointTable};
use vnplv_tools::nav_graph::GraphOptions;

/// The options `data/halifax-wide/regenerate.sh` plans with.
const OPTIONS: GraphOptions = GraphOptions {
    grid_deg: 0.003,
    near_weight: 3.0,
    far_weight: 1.5,
    coarsen: 8,
};

fn planned() -> &'static Planned {
    static P: OnceLock<Planned> = OnceLock::new();
    P.get_or_init(|| {
        assert_eq!(GraphOptions::default().near_weight, OPTIONS.near_weight);
        assert_eq!(GraphOptions::default().far_weight, OPTIONS.far_weight);
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax-wide");
        Planned::new(&dir, OPTIONS)
    })
}

#[test]
fn the_shipped_wide_table_is_what_plan_makes() {
    let p = planned();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax-wide");
    let shipped = std::fs::read(dir.join("waypoints.bin")).unwrap();
    assert!(
        shipped == p.table,
        "data/halifax-wide/waypoints.bin differs from a fresh plan: regenerate it (see data/halifax-wide/README.md)"
    );
    // A few MB, as the issue that made the map asked: the point of coarsening.
    assert!(shipped.len() < 4_000_000, "{} bytes", shipped.len());
}

#[test]
fn open_water_is_coarsened_and_every_edge_lies_in_water() {
    let p = planned();
    let g = p.map.grid().unwrap();
    let blocks = p.graph.nodes.iter().filter(|n| n.side > 1).count();
    let largest = p.graph.nodes.iter().map(|n| n.side).max().unwrap();
    assert!(blocks > 100, "{blocks} blocks");
    assert_eq!(largest, OPTIONS.coarsen);
    let mut edges = 0;
    for (i, out) in p.graph.edges.iter().enumerate() {
        let a = &p.graph.nodes[i];
        for e in out {
            let b = &p.graph.nodes[usize::from(e.to)];
            assert!(
                g.segment_is_water((a.x as f32, a.y as f32), (b.x as f32, b.y as f32)),
                "edge {i} -> {} ({} and {} cells a side) crosses land",
                e.to,
                a.side,
                b.side
            );
            edges += 1;
        }
    }
    assert!(edges > 10_000, "{edges} edges");
}

#[test]
fn floyd_equals_dijkstra_from_sampled_sources() {
    let p = planned();
    let n = p.graph.nodes.len();
    let mut dg = DiGraph::<(), f64>::new();
    let idx: Vec<NodeIndex> = (0..n).map(|_| dg.add_node(())).collect();
    for (i, out) in p.graph.edges.iter().enumerate() {
        for e in out {
            dg.add_edge(idx[i], idx[usize::from(e.to)], f64::from(e.cost));
        }
    }
    for s in (0..n).step_by(97) {
        let dj = dijkstra(&dg, idx[s], None, |e| *e.weight());
        for (t, node) in idx.iter().enumerate() {
            let fw = p.dist[s * n + t];
            match dj.get(node) {
                Some(d) => assert!(
                    (f64::from(fw) - d).abs() <= 1e-3 * d.max(1.0),
                    "{s}->{t}: {fw} against {d}"
                ),
                None => assert!(fw.is_infinite(), "{s}->{t}: {fw} without a path"),
            }
        }
    }
}

/// Centres of every water cell of the map, metres.
fn water_cells(p: &Planned) -> &'static [[f32; 2]] {
    static W: OnceLock<Vec<[f32; 2]>> = OnceLock::new();
    W.get_or_init(|| planned_map::water_cell_centres(&p.map.grid().unwrap()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]
    /// Random water points anywhere on the wide map: every route found keeps its ends and
    /// stays in water segment by segment, however far apart its goals in open water.
    #[test]
    fn wide_routes_never_cross_land(i in any::<u32>(), j in any::<u32>()) {
        let p = planned();
        let planner =
            RoutePlanner::new(WaypointTable::from_bytes(&p.table).unwrap(), p.map.grid().unwrap())
                .unwrap();
        let g = planner.grid();
        let w = water_cells(p);
        let (a, b) = (w[i as usize % w.len()], w[j as usize % w.len()]);
        let mut buf = RouteBuffers::<2048>::new();
        match planner.route(a, b, &mut buf) {
            Ok(_) => {
                let w = buf.waypoints();
                prop_assert_eq!(w.first(), Some(&a));
                prop_assert_eq!(w.last(), Some(&b));
                for seg in w.windows(2) {
                    prop_assert!(g.segment_is_water((seg[0][0], seg[0][1]), (seg[1][0], seg[1][1])),
                        "segment {:?} crosses land", seg);
                }
            }
            Err(RouteError::NoRoute | RouteError::OriginUnreachable | RouteError::DestinationUnreachable) => {}
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }
}
