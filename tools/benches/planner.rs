//! The planner's hot paths on Halifax: Floyd–Warshall blocked against naive in the same run,
//! one route query, and the table's check against its map when a planner is made (the
//! controller's init). `cargo bench -p vnplv-tools --bench planner`.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use vnplv_interfaces::{RouteBuffers, RoutePlanner, WaypointTable};
use vnplv_tools::bbox::BBox;
use vnplv_tools::floyd_warshall;
use vnplv_tools::map_file_io::MapFile;
use vnplv_tools::nav_graph::{GraphOptions, NavGraph};

fn halifax() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax")
}

fn floyd(c: &mut Criterion) {
    let map = MapFile::open(&halifax()).expect("data/halifax/map.bin");
    let grid = map.grid().expect("grid");
    let frame = map.frame().expect("frame");
    let bbox = BBox::from_array(grid.header().bbox).expect("box");
    let graph = NavGraph::build(&grid, &frame, bbox, GraphOptions::default()).expect("graph");
    let n = graph.nodes.len();
    let init = graph.initial_costs();
    let mut g = c.benchmark_group(format!("floyd_warshall_halifax_{n}_nodes"));
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    g.bench_function("blocked", |b| {
        b.iter(|| floyd_warshall::blocked(black_box(&init), n))
    });
    g.bench_function("naive", |b| {
        b.iter(|| {
            let mut d = init.clone();
            floyd_warshall::naive(black_box(&mut d), n);
            d
        })
    });
    g.finish();
}

fn route(c: &mut Criterion) {
    let map = MapFile::open(&halifax()).expect("data/halifax/map.bin");
    let grid = map.grid().expect("grid");
    let bytes = std::fs::read(halifax().join("waypoints.bin")).expect("waypoints.bin");
    let table = WaypointTable::from_bytes(&bytes).expect("table");
    let planner = RoutePlanner::new(table, grid).expect("planner");
    // Bedford Basin to the harbour mouth: a long route through the Narrows.
    let (a, b) = (table.node(100), table.node(table.node_count() - 100));
    let mut buf = Box::new(RouteBuffers::<4096>::new());
    assert!(planner.route([a.x, a.y], [b.x, b.y], &mut buf).is_ok());
    c.bench_function("route_query_halifax", |bench| {
        bench.iter(|| planner.route(black_box([a.x, a.y]), black_box([b.x, b.y]), &mut buf))
    });
}

fn setup(c: &mut Criterion) {
    let map = MapFile::open(&halifax()).expect("data/halifax/map.bin");
    let grid = map.grid().expect("grid");
    let bytes = std::fs::read(halifax().join("waypoints.bin")).expect("waypoints.bin");
    let table = WaypointTable::from_bytes(&bytes).expect("table");
    c.bench_function("planner_setup_halifax", |bench| {
        bench.iter(|| RoutePlanner::new(black_box(table), black_box(grid)))
    });
}

criterion_group!(benches, floyd, route, setup);
criterion_main!(benches);
