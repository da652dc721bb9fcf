//! Small maps and tables for the unit tests, built the slow obvious way.

use std::vec::Vec;

use crate::map_file::MapHeader;
use crate::waypoint_file::{CODE_HERE, CODE_NONE, NO_NODE, Node, WaypointHeader, encode_node};
use crate::{Action, LonLat};

/// A `map.bin` of `w × h` cells of 10 m, origin (0, 0), land where `land(col, row)`.
pub fn map(w: u32, h: u32, land: impl Fn(u32, u32) -> bool) -> Vec<u8> {
    let header = MapHeader {
        reference: LonLat { lon: 0.0, lat: 0.0 },
        bbox: [-0.01, -0.01, 0.01, 0.01],
        origin: [0.0, 0.0],
        cell_m: 10.0,
        width: w,
        height: h,
    };
    let mut payload = std::vec![0u8; header.payload_len()];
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

/// A `waypoints.bin` over a lattice of `w × h` cells 20 m apart, node centres at
/// (20c + 10, 20r + 10), a node wherever `water(col, row)`; next hops by breadth-first search
/// over the 8-neighbours joined by water in the map (every step costs the same, enough for
/// tests).
pub fn table(map_bytes: &[u8], w: u16, h: u16, water: impl Fn(u16, u16) -> bool) -> Vec<u8> {
    let mut cells = Vec::new();
    let mut lattice = std::vec![NO_NODE; usize::from(w) * usize::from(h)];
    for r in 0..h {
        for c in 0..w {
            if water(c, r) {
                lattice[usize::from(r) * usize::from(w) + usize::from(c)] = cells.len() as u16;
                cells.push((c, r));
            }
        }
    }
    let n = cells.len();
    let grid = crate::LandGrid::from_bytes(map_bytes).unwrap();
    let centre = |(c, r): (u16, u16)| (20.0 * f32::from(c) + 10.0, 20.0 * f32::from(r) + 10.0);
    let at = |c: i32, r: i32| -> Option<usize> {
        if c < 0 || r < 0 || c >= i32::from(w) || r >= i32::from(h) {
            return None;
        }
        let v = lattice[r as usize * usize::from(w) + c as usize];
        (v != NO_NODE).then_some(usize::from(v))
    };
    // Each node's neighbours: the 8-neighbours joined by water, in `Action` order.
    let neighbours: Vec<Vec<usize>> = cells
        .iter()
        .map(|&(c, r)| {
            Action::ALL
                .iter()
                .filter_map(|a| {
                    let (dx, dy) = a.offset();
                    let v = at(i32::from(c) + i32::from(dx), i32::from(r) + i32::from(dy))?;
                    grid.segment_is_water(centre((c, r)), centre(cells[v]))
                        .then_some(v)
                })
                .collect()
        })
        .collect();
    let mut next = std::vec![0u8; n * n.div_ceil(2)];
    for dest in 0..n {
        // BFS from the destination; a node's code names the neighbour it was reached from.
        let mut code = std::vec![CODE_NONE; n];
        code[dest] = CODE_HERE;
        let mut queue = std::collections::VecDeque::from([dest]);
        while let Some(u) = queue.pop_front() {
            for &v in &neighbours[u] {
                if code[v] == CODE_NONE {
                    let back = neighbours[v].iter().position(|&k| k == u).unwrap();
                    code[v] = back as u8;
                    queue.push_back(v);
                }
            }
        }
        for (from, c) in code.iter().enumerate() {
            let b = &mut next[from * n.div_ceil(2) + dest / 2];
            *b |= if dest % 2 == 0 { *c } else { *c << 4 };
        }
    }
    let nodes: Vec<u8> = cells
        .iter()
        .zip(&neighbours)
        .flat_map(|(&(col, row), near)| {
            let (x, y) = centre((col, row));
            let near: Vec<u16> = near.iter().map(|&v| v as u16).collect();
            encode_node(&Node { x, y, col, row }, &near).unwrap()
        })
        .collect();
    let lattice: Vec<u8> = lattice.iter().flat_map(|v| v.to_le_bytes()).collect();
    let header = WaypointHeader {
        nodes: n as u32,
        lattice: [w, h],
        map_checksum: u32::from_le_bytes([
            map_bytes[92],
            map_bytes[93],
            map_bytes[94],
            map_bytes[95],
        ]),
        lattice_origin: [10.0, 10.0],
        lattice_step: [20.0, 20.0],
        epsilon_m: 5.0,
        length_unit_m: 1.0,
        grid_deg: 0.0002,
        has_lengths: false,
    };
    let mut f = header.encode(&[&nodes, &lattice, &next]).unwrap().to_vec();
    f.extend_from_slice(&nodes);
    f.extend_from_slice(&lattice);
    f.extend_from_slice(&next);
    f
}
