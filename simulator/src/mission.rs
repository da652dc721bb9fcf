//! Missions: an origin and a destination in reachable water, sampled per distance bin.
//!
//! The paper bins missions by distance: 0.01, 0.02, 0.04, 0.08, 0.16 and 0.32°. The box of a
//! harbour is only about 0.25° across, so a mission's distance is the length of its water path
//! (the planner's next-hop path between the two nodes, cheapest by its clearance-weighted
//! cost, not always the shortest), in the paper's degrees
//! ([`vnplv_interfaces::LocalFrame::metres_per_degree`]). A mission belongs to bin `b` when that
//! length lies within ±25% of `b` — wide enough to fill the short bins quickly, narrow enough
//! that neighbouring bins (a factor of 2 apart) never overlap. A bin the map cannot fill is
//! reported with the missions it did get, never silently left empty.
//!
//! A bin holds each pair of nodes once, either way round, and evaluation and training draw
//! from disjoint halves of the pairs ([`Split`], by a hash of the pair): drawn with
//! replacement from one pool, the 0.32° bin (whose few long paths all lie near its lower
//! edge) sailed one mission twice and three reversed in 100, and 13 of its 100 evaluation
//! missions were among the trainer's.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use vnplv_interfaces::{NextHop, NodeIndex, WaypointTable};

use crate::scene::Scene;

/// The paper's distance bins, degrees.
pub const BINS_DEG: [f64; 6] = [0.01, 0.02, 0.04, 0.08, 0.16, 0.32];
/// A mission is in bin `b` when its water-path length is within `b × (1 ± BIN_TOLERANCE)`.
pub const BIN_TOLERANCE: f64 = 0.25;
/// Draws in a row without a new pair after which a bin is taken as exhausted: each pair is
/// drawn once, so a request larger than a bin holds (546 pairs at 0.32° in Halifax's
/// evaluation half) would otherwise spend its whole budget of tries (minutes at 100,000 a bin).
pub const MAX_DRY_TRIES: usize = 100_000;
/// Random pairs tried per requested mission before a bin is declared short.
pub const TRIES_PER_MISSION: usize = 4_000;
/// Most missions a bin is drawn: every drawn mission is held at once (with its track, in an
/// evaluation), and a billion asked for ran the machine out of memory instead of failing.
/// 600,000 missions in all is far past any evaluation; a soak cycles its drawn missions.
pub const MAX_MISSIONS_PER_BIN: usize = 100_000;

/// Reads a `--missions-per-bin` value: 1 to [`MAX_MISSIONS_PER_BIN`].
///
/// ```
/// use vnplv_simulator::mission::parse_missions_per_bin;
///
/// assert_eq!(parse_missions_per_bin("20"), Ok(20));
/// assert!(parse_missions_per_bin("0").is_err());
/// assert!(parse_missions_per_bin("1000000000").is_err());
/// ```
pub fn parse_missions_per_bin(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=MAX_MISSIONS_PER_BIN).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number from 1 to {MAX_MISSIONS_PER_BIN}"
        )),
    }
}

/// One mission.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Mission {
    /// Mission number, from 1.
    pub id: u32,
    /// Start, metres.
    pub origin: [f32; 2],
    /// Destination, metres.
    pub destination: [f32; 2],
    /// The bin it was drawn for, degrees (0 when drawn for no bin).
    pub bin_deg: f64,
    /// Its water-path length, metres.
    pub path_length_m: f32,
    /// Intermediary goals to use instead of the planner's route (the trainer's short episodes);
    /// `None` plans the route with the waypoint table, as the controller does.
    pub goals: Option<Vec<[f32; 2]>>,
}

/// How a bin was filled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BinFill {
    /// The bin, degrees.
    pub bin_deg: f64,
    /// Missions asked for.
    pub requested: usize,
    /// Missions found.
    pub missions: usize,
}

impl BinFill {
    /// Whether the map gave every mission asked for.
    pub fn full(&self) -> bool {
        self.missions == self.requested
    }
}

/// The length of the next-hop path between two nodes, metres, if they are joined.
pub fn path_length_m(table: &WaypointTable<'_>, from: NodeIndex, to: NodeIndex) -> Option<f32> {
    if let Some(l) = table.path_length_m(from, to) {
        return Some(l);
    }
    let (mut at, mut length) = (from, 0.0f32);
    for _ in 0..=table.node_count() {
        match table.next_hop(at, to) {
            NextHop::Here => return Some(length),
            NextHop::Unreachable => return None,
            NextHop::Step(next) => {
                let (p, q) = (table.node(at), table.node(next));
                length += (q.x - p.x).hypot(q.y - p.y);
                at = next;
            }
        }
    }
    None
}

/// Which half of the node pairs a mission may be drawn from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// `vnplv eval`, `run`, `soak`, the benches.
    Evaluation,
    /// The trainer's missions.
    Training,
}

impl Split {
    /// The half the unordered pair `{i, j}` belongs to: a fixed hash of it (splitmix64), so
    /// that the two never share a pair, whatever the seeds.
    pub fn of(i: u16, j: u16) -> Split {
        let (a, b) = (u64::from(i.min(j)), u64::from(i.max(j)));
        let mut z = (a << 32 | b).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        if (z ^ (z >> 31)) & 1 == 0 {
            Split::Evaluation
        } else {
            Split::Training
        }
    }
}

/// `requested` evaluation missions for each of `bins`, deterministically from `seed`; at most
/// [`MAX_MISSIONS_PER_BIN`] each, the shortfall of a larger request (or of a bin with fewer
/// pairs) shown in its [`BinFill`].
pub fn sample_missions(
    scene: &Scene<'_>,
    bins: &[f64],
    requested: usize,
    seed: u64,
) -> (Vec<Mission>, Vec<BinFill>) {
    sample_split(scene, bins, requested, seed, Split::Evaluation)
}

/// [`sample_missions`] from the training half of the pairs.
pub fn sample_training_missions(
    scene: &Scene<'_>,
    bins: &[f64],
    requested: usize,
    seed: u64,
) -> (Vec<Mission>, Vec<BinFill>) {
    sample_split(scene, bins, requested, seed, Split::Training)
}

fn sample_split(
    scene: &Scene<'_>,
    bins: &[f64],
    requested: usize,
    seed: u64,
    split: Split,
) -> (Vec<Mission>, Vec<BinFill>) {
    let per_bin = requested.min(MAX_MISSIONS_PER_BIN);
    let table = scene.planner.table();
    let n = table.node_count();
    let m_per_deg = f64::from(scene.metres_per_degree);
    let mut missions = Vec::new();
    let mut fills = Vec::new();
    for (b, &bin) in bins.iter().enumerate() {
        let mut rng =
            Pcg64Mcg::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(b as u64 + 1)));
        let (lo, hi) = (
            bin * (1.0 - BIN_TOLERANCE) * m_per_deg,
            bin * (1.0 + BIN_TOLERANCE) * m_per_deg,
        );
        let mut found = 0;
        // Pairs drawn in this bin, either way round (membership only: the order of the
        // missions is the draw's).
        let mut drawn = std::collections::HashSet::new();
        let mut dry = 0;
        for _ in 0..per_bin.saturating_mul(TRIES_PER_MISSION) {
            if found == per_bin || n < 2 || dry > MAX_DRY_TRIES {
                break;
            }
            dry += 1;
            let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
            if Split::of(i, j) != split || drawn.contains(&(i.min(j), i.max(j))) {
                continue;
            }
            let Some(len) = path_length_m(table, i, j) else {
                continue;
            };
            if !(f64::from(len) >= lo && f64::from(len) <= hi) {
                continue;
            }
            drawn.insert((i.min(j), i.max(j)));
            dry = 0;
            missions.push(mission(table, missions.len(), (i, j), bin, len));
            found += 1;
        }
        if found < per_bin && n >= 2 {
            // Random pairs find a rare bin's too seldom: Halifax's 0.32° bin holds about one
            // pair in 1,700, and with one mission a bin 1 seed in 11 found none in its 4,000
            // draws, reported as a map that holds none. The rest are drawn from every pair
            // the bin holds, so that a bin left short is one the map cannot fill. (Runs whose
            // bins filled draw as before.)
            let mut rest = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    if Split::of(i, j) != split || drawn.contains(&(i, j)) {
                        continue;
                    }
                    if let Some(len) = path_length_m(table, i, j)
                        && f64::from(len) >= lo
                        && f64::from(len) <= hi
                    {
                        rest.push((i, j, len));
                    }
                }
            }
            while found < per_bin && !rest.is_empty() {
                let (i, j, len) = rest.swap_remove(rng.random_range(0..rest.len()));
                let pair = if rng.random::<bool>() { (j, i) } else { (i, j) };
                missions.push(mission(table, missions.len(), pair, bin, len));
                found += 1;
            }
        }
        fills.push(BinFill {
            bin_deg: bin,
            requested,
            missions: found,
        });
    }
    (missions, fills)
}

/// Mission number `before + 1`, from node `pair.0` to node `pair.1`.
fn mission(
    table: &WaypointTable<'_>,
    before: usize,
    pair: (NodeIndex, NodeIndex),
    bin_deg: f64,
    path_length_m: f32,
) -> Mission {
    let (a, z) = (table.node(pair.0), table.node(pair.1));
    Mission {
        id: before as u32 + 1,
        origin: [a.x, a.y],
        destination: [z.x, z.y],
        bin_deg,
        path_length_m,
        goals: None,
    }
}

/// Decisions allowed to a mission sailed as one episode straight for its destination
/// ([`direct`]): the paper's plan limit is 100 episodes of 100 steps; a thousand covers three
/// times the longest bin's 320 moves.
pub const DIRECT_STEP_LIMIT: u32 = 1_000;

/// The same missions with the destination as their only goal: how the planner-less VVN sails
/// them (one episode from origin to destination, as in the paper), so that it is judged on
/// arriving, not on visiting a route it never sees.
pub fn direct(missions: &[Mission]) -> Vec<Mission> {
    missions
        .iter()
        .map(|m| Mission {
            goals: Some(vec![m.destination]),
            ..m.clone()
        })
        .collect()
}
