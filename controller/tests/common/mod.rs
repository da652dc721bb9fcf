//! Shared test fixtures: the Halifax map and table, random-weight policies, tiny worlds.
#![allow(dead_code)]

use std::sync::OnceLock;

use vnplv_controller::interfaces::map_file::MapHeader;
use vnplv_controller::interfaces::waypoint_file::{CODE_HERE, Node, WaypointHeader, encode_node};
use vnplv_controller::interfaces::{LandGrid, LonLat, RoutePlanner, WaypointTable};
use vnplv_controller::network::Family;
use vnplv_controller::onnx_writer::{random_tensors, write_onnx};
use vnplv_controller::policy::Policy;

fn read(name: &str) -> &'static [u8] {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/halifax")
        .join(name);
    Box::leak(
        std::fs::read(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .into_boxed_slice(),
    )
}

/// The Halifax planner (map.bin + waypoints.bin), loaded once.
pub fn halifax() -> RoutePlanner<'static> {
    static P: OnceLock<(&'static [u8], &'static [u8])> = OnceLock::new();
    let (m, w) = *P.get_or_init(|| (read("map.bin"), read("waypoints.bin")));
    let grid = LandGrid::from_bytes(m).unwrap();
    RoutePlanner::new(WaypointTable::from_bytes(w).unwrap(), grid).unwrap()
}

/// A random-weight policy of `family`.
pub fn random_policy(family: Family, seed: u64) -> Policy {
    let onnx = write_onnx(family, &random_tensors(family, seed)).unwrap();
    Policy::from_onnx(onnx).unwrap()
}

/// A `map.bin` of `w × h` cells of 20 m, origin (0, 0), land where `land(col, row)`.
pub fn map(w: u32, h: u32, land: impl Fn(u32, u32) -> bool) -> Vec<u8> {
    let header = MapHeader {
        reference: LonLat {
            lon: -63.59,
            lat: 44.655,
        },
        bbox: [-63.6, 44.65, -63.58, 44.66],
        origin: [0.0, 0.0],
        cell_m: 20.0,
        width: w,
        height: h,
    };
    let mut payload = vec![0u8; header.payload_len()];
    for r in 0..h {
        for c in 0..w {
            if land(c, r) {
                payload[r as usize * header.row_stride() + c as usize / 8] |= 1 << (c % 8);
            }
        }
    }
    let mut f = header.encode(&payload).unwrap().to_vec();
    f.extend_from_slice(&payload);
    f
}

/// A one-node `waypoints.bin` for `map_bytes`, the node at `at` metres: enough for a planner
/// that the VVN family (which needs no route) can be built on.
pub fn one_node_table(map_bytes: &[u8], at: [f32; 2]) -> Vec<u8> {
    let node = Node {
        x: at[0],
        y: at[1],
        col: 0,
        row: 0,
    };
    let nodes = encode_node(&node, &[]).unwrap().to_vec();
    let lattice = 0u16.to_le_bytes().to_vec();
    let next = vec![CODE_HERE];
    let header = WaypointHeader {
        nodes: 1,
        lattice: [1, 1],
        map_checksum: u32::from_le_bytes([
            map_bytes[92],
            map_bytes[93],
            map_bytes[94],
            map_bytes[95],
        ]),
        lattice_origin: at,
        lattice_step: [100.0, 100.0],
        epsilon_m: 5.0,
        length_unit_m: 1.0,
        grid_deg: 0.002,
        has_lengths: false,
    };
    let mut f = header.encode(&[&nodes, &lattice, &next]).unwrap().to_vec();
    f.extend_from_slice(&nodes);
    f.extend_from_slice(&lattice);
    f.extend_from_slice(&next);
    f
}

/// A Halifax route with at least `min_points` waypoints and 3 km, deterministic.
pub fn halifax_route(
    planner: &RoutePlanner<'_>,
    min_points: usize,
) -> ([f32; 2], [f32; 2], Vec<[f32; 2]>) {
    let grid = planner.grid();
    let mut buf = vnplv_controller::interfaces::RouteBuffers::<2048>::new();
    let mut s = 7u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let (w, h) = (grid.width() as f32 * 20.0, grid.height() as f32 * 20.0);
    let o = grid.header().origin;
    loop {
        let a = [o[0] + next() * w, o[1] + next() * h];
        let b = [o[0] + next() * w, o[1] + next() * h];
        if grid.is_land(a[0], a[1]) || grid.is_land(b[0], b[1]) {
            continue;
        }
        if let Ok(sum) = planner.route(a, b, &mut buf)
            && buf.waypoints().len() >= min_points
            && sum.length_m > 3000.0
        {
            return (a, b, buf.waypoints().to_vec());
        }
    }
}
