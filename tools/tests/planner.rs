//! The planner on the shipped Halifax map: Floyd–Warshall against Dijkstra and the naive loop,
//! next-hop paths against their costs, and land-safe routes over thousands of random pairs.

mod planned_map;

use planned_map::Planned;

use std::path::PathBuf;
use std::sync::OnceLock;

use petgraph::algo::dijkstra;
use petgraph::graph::{DiGraph, NodeIndex};
use proptest::prelude::*;
use vnplv_interfaces::{LandGrid, NextHop, RouteBuffers, RouteError, RoutePlanner, WaypointTable};
use vnplv_tools::floyd_warshall;
use vnplv_tools::nav_graph::{GraphOptions, NavGraph};

fn halifax() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax")
}

/// Halifax planned once for all tests of this file, at the default 0.002°.
fn planned() -> &'static Planned {
    static P: OnceLock<Planned> = OnceLock::new();
    P.get_or_init(|| planned_at(0.002))
}

fn planned_at(grid_deg: f64) -> Planned {
    let opts = GraphOptions {
        grid_deg,
        ..GraphOptions::default()
    };
    Planned::new(&halifax(), opts)
}

fn petgraph_of(g: &NavGraph) -> DiGraph<(), f64> {
    let mut pg = DiGraph::new();
    let ids: Vec<NodeIndex> = g.nodes.iter().map(|_| pg.add_node(())).collect();
    for (i, es) in g.edges.iter().enumerate() {
        for e in es {
            pg.add_edge(ids[i], ids[usize::from(e.to)], f64::from(e.cost));
        }
    }
    pg
}

fn assert_close(fw: f32, dj: Option<&f64>, what: &str) {
    match dj {
        None => assert!(fw.is_infinite(), "{what}: Floyd {fw}, Dijkstra unreachable"),
        Some(&d) => {
            let rel = (f64::from(fw) - d).abs() / d.max(1.0);
            assert!(rel < 1e-5, "{what}: Floyd {fw}, Dijkstra {d}");
        }
    }
}

#[test]
fn floyd_equals_dijkstra_on_every_pair_of_a_small_map() {
    let p = planned_at(0.008);
    let n = p.graph.nodes.len();
    assert!(n > 40, "{n} nodes");
    let pg = petgraph_of(&p.graph);
    for s in 0..n {
        let dj = dijkstra(&pg, NodeIndex::new(s), None, |e| *e.weight());
        for t in 0..n {
            assert_close(
                p.dist[s * n + t],
                dj.get(&NodeIndex::new(t)),
                &format!("{s}->{t}"),
            );
        }
    }
    let mut naive = p.graph.initial_costs();
    floyd_warshall::naive(&mut naive, n);
    assert_eq!(naive.len(), p.dist.len());
    for (a, b) in naive.iter().zip(&p.dist) {
        assert!(
            a == b || ((a - b) / a).abs() < 1e-6,
            "naive {a}, blocked {b}"
        );
    }
}

#[test]
fn floyd_equals_dijkstra_on_1000_random_halifax_pairs() {
    let p = planned();
    let n = p.graph.nodes.len();
    let pg = petgraph_of(&p.graph);
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s as usize
    };
    for _ in 0..40 {
        let src = rnd() % n;
        let dj = dijkstra(&pg, NodeIndex::new(src), None, |e| *e.weight());
        for _ in 0..25 {
            let t = rnd() % n;
            assert_close(
                p.dist[src * n + t],
                dj.get(&NodeIndex::new(t)),
                &format!("{src}->{t}"),
            );
        }
    }
}

#[test]
fn next_hop_paths_have_the_floyd_cost() {
    let p = planned();
    let t = WaypointTable::from_bytes(&p.table).unwrap();
    let n = p.graph.nodes.len();
    assert_eq!(usize::from(t.node_count()), n);
    let mut checked = 0;
    for i in (0..n).step_by(7) {
        for j in (0..n).step_by(5) {
            let d = p.dist[i * n + j];
            let (mut at, mut cost) = (i as u16, 0.0f64);
            loop {
                match t.next_hop(at, j as u16) {
                    NextHop::Here => break,
                    NextHop::Unreachable => {
                        assert!(d.is_infinite(), "{i}->{j} unreachable but costs {d}");
                        break;
                    }
                    NextHop::Step(next) => {
                        let e = p.graph.edges[usize::from(at)]
                            .iter()
                            .find(|e| e.to == next)
                            .unwrap();
                        cost += f64::from(e.cost);
                        at = e.to;
                    }
                }
            }
            if d.is_finite() {
                assert!(
                    (cost - f64::from(d)).abs() / cost.max(1.0) < 1e-5,
                    "{i}->{j}: {cost} vs {d}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 30_000, "{checked}");
}

#[test]
fn the_shipped_table_is_what_plan_makes() {
    let p = planned();
    let shipped = std::fs::read(halifax().join("waypoints.bin")).unwrap();
    assert!(
        shipped == p.table,
        "data/halifax/waypoints.bin differs from a fresh plan: regenerate it (see data/halifax/README.md)"
    );
}

#[test]
fn corrupted_tables_are_refused() {
    let p = planned();
    let mut s = 12345u64;
    for _ in 0..200 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut m = p.table.clone();
        let at = (s >> 17) as usize % m.len();
        m[at] ^= 1 << (s % 8);
        assert!(
            WaypointTable::from_bytes(&m).is_err(),
            "flip at {at} accepted"
        );
        let cut = (s >> 29) as usize % p.table.len();
        assert!(
            WaypointTable::from_bytes(&p.table[..cut]).is_err(),
            "cut at {cut} accepted"
        );
    }
}

fn planner(p: &Planned) -> RoutePlanner<'_> {
    let grid: LandGrid<'_> = p.map.grid().unwrap();
    RoutePlanner::new(WaypointTable::from_bytes(&p.table).unwrap(), grid).unwrap()
}

/// Centres of every water cell of the map, metres.
fn water_cells(p: &Planned) -> &'static [[f32; 2]] {
    static W: OnceLock<Vec<[f32; 2]>> = OnceLock::new();
    W.get_or_init(|| planned_map::water_cell_centres(&p.map.grid().unwrap()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    /// Random water points anywhere on the map (cell centres jittered within the cell): every
    /// route found stays in water segment by segment, keeps its ends, and is never longer than
    /// the planner path it simplifies.
    #[test]
    fn routes_never_cross_land(
        i in any::<u32>(), j in any::<u32>(),
        jitter in proptest::array::uniform4(-9.9f32..9.9),
    ) {
        let p = planned();
        let planner = planner(p);
        let g = planner.grid();
        let w = water_cells(p);
        let a = w[i as usize % w.len()];
        let b = w[j as usize % w.len()];
        let (a, b) = ([a[0] + jitter[0], a[1] + jitter[1]], [b[0] + jitter[2], b[1] + jitter[3]]);
        let mut buf = RouteBuffers::<2048>::new();
        match planner.route(a, b, &mut buf) {
            Ok(s) => {
                let w = buf.waypoints();
                prop_assert_eq!(w.first(), Some(&a));
                prop_assert_eq!(w.last(), Some(&b));
                for seg in w.windows(2) {
                    prop_assert!(g.segment_is_water((seg[0][0], seg[0][1]), (seg[1][0], seg[1][1])),
                        "segment {:?} crosses land", seg);
                }
                prop_assert!(s.length_m <= s.path_length_m * (1.0 + 1e-6), "{} > {}", s.length_m, s.path_length_m);
            }
            Err(RouteError::NoRoute | RouteError::OriginUnreachable | RouteError::DestinationUnreachable) => {}
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }
}

#[test]
fn nodes_of_one_water_body_always_have_a_route() {
    let p = planned();
    let planner = planner(p);
    let t = planner.table();
    let mut buf = RouteBuffers::<2048>::new();
    let mut same = 0;
    for i in (0..t.node_count()).step_by(13) {
        for j in (0..t.node_count()).step_by(17) {
            let (a, b) = (t.node(i), t.node(j));
            let r = planner.route([a.x, a.y], [b.x, b.y], &mut buf);
            if p.graph.component[usize::from(i)] == p.graph.component[usize::from(j)] {
                same += 1;
                assert!(r.is_ok(), "{i}->{j}: {r:?}");
            }
        }
    }
    // The pockets `vnplv plan` reports hold a few dozen of ~1,400 nodes.
    assert!(same > 7_500, "{same} same-water pairs");
}
