//! Next hops and path lengths from the all-pairs costs.
//!
//! Floyd–Warshall's usual bookkeeping keeps an `n × n` matrix of node indices beside the costs,
//! doubling the hot loop's memory traffic, and then still needs converting to the table's
//! 4-bit neighbour codes. Instead, once the costs are exact, the first step of a best path from
//! `i` to `j` is the edge `i → m` minimising `cost(i, m) + D[m][j]`: one addition an edge and
//! destination (13 ms for Halifax's 1,351 nodes), and the codes (each edge's place in its
//! node's neighbour list) come out directly. Every edge costs at least a lattice step,
//! so `D[m][j] < D[i][j]` along the way and following the codes always ends at `j`.

use vnplv_interfaces::waypoint_file::{CODE_HERE, CODE_NONE, NO_LENGTH};

use crate::nav_graph::NavGraph;

/// The 4-bit next-hop codes, packed as `waypoints.bin` lays them out (row `i`, two per byte).
pub fn next_hop_codes(graph: &NavGraph, dist: &[f32]) -> Vec<u8> {
    let n = graph.nodes.len();
    let stride = n.div_ceil(2);
    let mut packed = vec![0u8; n * stride];
    let mut best = vec![f32::INFINITY; n];
    let mut code = vec![CODE_NONE; n];
    for i in 0..n {
        best.fill(f32::INFINITY);
        code.fill(CODE_NONE);
        // Edges in neighbour order and a strict `<`: ties go to the first neighbour (on the
        // uniform lattice, the lowest action index).
        for (k, e) in graph.edges[i].iter().enumerate() {
            let row = &dist[usize::from(e.to) * n..][..n];
            let a = k as u8;
            for j in 0..n {
                let v = e.cost + row[j];
                if v < best[j] {
                    best[j] = v;
                    code[j] = a;
                }
            }
        }
        code[i] = CODE_HERE;
        for j in 0..n {
            if !dist[i * n + j].is_finite() && j != i {
                code[j] = CODE_NONE;
            }
        }
        let out = &mut packed[i * stride..][..stride];
        for (j, c) in code.iter().enumerate() {
            out[j / 2] |= if j % 2 == 0 { *c } else { *c << 4 };
        }
    }
    packed
}

/// The geometric length of the next-hop path of every pair, in `unit_m` units, row-major
/// `n × n`, [`NO_LENGTH`] where there is no route (and saturating just below it).
pub fn path_lengths(graph: &NavGraph, dist: &[f32], codes: &[u8], unit_m: f32) -> Vec<u16> {
    let n = graph.nodes.len();
    let stride = n.div_ceil(2);
    let mut metres = vec![f32::NAN; n * n];
    let mut order: Vec<usize> = (0..n).collect();
    for j in 0..n {
        // Nearer nodes first: a node's next hop is always nearer to j than the node itself.
        order.sort_by(|&a, &b| dist[a * n + j].total_cmp(&dist[b * n + j]));
        for &i in &order {
            if !dist[i * n + j].is_finite() {
                break;
            }
            if i == j {
                metres[i * n + j] = 0.0;
                continue;
            }
            let c = (codes[i * stride + j / 2] >> (4 * (j % 2))) & 0x0F;
            let e = graph.edges[i].get(usize::from(c));
            if let Some(e) = e {
                metres[i * n + j] = e.length_m + metres[usize::from(e.to) * n + j];
            }
        }
    }
    metres
        .iter()
        .map(|&m| {
            if m.is_finite() {
                (m / unit_m).round().min(f32::from(NO_LENGTH - 1)) as u16
            } else {
                NO_LENGTH
            }
        })
        .collect()
}
