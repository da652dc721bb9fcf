//! RATD evaluation: many missions, each in its own environment, in parallel, deterministic.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::Serialize;
use vnplv_interfaces::EpisodeEnd;

use crate::config::SimConfig;
use crate::env::{Env, ResetError};
use crate::mission::{BinFill, Mission};
use crate::policy::Policy;
use crate::scene::Scene;
use crate::traffic::TrafficSource;

/// How one mission went.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionResult {
    /// The mission.
    pub mission: Mission,
    /// How it ended.
    pub end: EpisodeEnd,
    /// Decisions taken.
    pub decisions: u64,
    /// Decisions whose order was the traffic shield's, not the policy's first choice.
    pub shield_overrides: u64,
    /// Sum of the rewards.
    pub reward: f64,
    /// The intermediary goals of its plan.
    pub goals: Vec<[f32; 2]>,
    /// The vessel's position after every physics step.
    pub track: Vec<[f32; 2]>,
    /// Other vessels' positions after every decision (when recorded).
    pub obstacle_track: Vec<Vec<[f32; 2]>>,
}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalOptions {
    /// The evaluation seed.
    pub seed: u64,
    /// Worker threads; 0 lets rayon choose.
    pub threads: usize,
    /// Keep obstacle tracks (for pictures).
    pub record_obstacles: bool,
}

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A mission could not start.
    #[error(transparent)]
    Reset(#[from] ResetError),
    /// The worker pool could not be built.
    #[error("worker pool: {0}")]
    Pool(String),
}

/// The seed of mission `id` under evaluation seed `seed` (SplitMix64 of the pair).
pub fn mission_seed(seed: u64, id: u32) -> u64 {
    let mut z = seed ^ (u64::from(id) << 32 | u64::from(id)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Runs every mission with a policy from `make_policy` (one per worker), in parallel; results
/// come back in mission order. `done` is told each time a mission finishes.
pub fn run_missions<'s, P, F>(
    scene: &'s Scene<'s>,
    cfg: SimConfig,
    source: &TrafficSource,
    missions: &[Mission],
    make_policy: F,
    opts: EvalOptions,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<MissionResult>, EvalError>
where
    P: Policy,
    F: Fn() -> P + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| EvalError::Pool(e.to_string()))?;
    let finished = AtomicUsize::new(0);
    pool.install(|| {
        missions
            .par_iter()
            .map_init(
                || {
                    let mut env = Env::new(scene, cfg, source.clone());
                    env.record_obstacles(opts.record_obstacles);
                    (env, make_policy())
                },
                |(env, policy), m| {
                    let r = run_one(env, policy, m, mission_seed(opts.seed, m.id));
                    done(finished.fetch_add(1, Ordering::Relaxed) + 1);
                    r
                },
            )
            .collect::<Result<Vec<_>, _>>()
    })
}

/// Runs one mission to its end.
pub fn run_one(
    env: &mut Env<'_>,
    policy: &mut impl Policy,
    m: &Mission,
    seed: u64,
) -> Result<MissionResult, EvalError> {
    let mut obs = env.reset(m, seed)?;
    policy.begin(m, &obs);
    let mut total = 0.0f64;
    let mut overrides = 0u64;
    let end = loop {
        let order = policy.act(&obs);
        overrides += u64::from(policy.shield_overrode());
        // `reset` succeeded and the loop stops at the end: a step cannot fail here.
        let Ok(r) = env.step(order) else {
            break env.end().unwrap_or(EpisodeEnd::StepLimit);
        };
        total += f64::from(r.reward);
        obs = r.observation;
        if let Some(e) = r.end {
            break e;
        }
    };
    Ok(MissionResult {
        mission: m.clone(),
        end,
        decisions: env.tick(),
        shield_overrides: overrides,
        reward: total,
        goals: env.goals().to_vec(),
        track: env.track().to_vec(),
        obstacle_track: env.obstacle_track().to_vec(),
    })
}

/// One bin's row of the RATD table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct BinReport {
    /// The bin, degrees.
    pub bin_deg: f64,
    /// Missions run.
    pub missions: usize,
    /// Missions that arrived.
    pub arrived: usize,
    /// Rate of arrival to destination, percent (`null` for an empty bin).
    pub ratd: Option<f64>,
    /// Missions asked for; more than `missions` when the map could not fill the bin.
    pub requested: usize,
    /// Mean water-path length of the bin's missions, metres (`null` for an empty bin): where
    /// in its `bin × (1 ± BIN_TOLERANCE)` range the map's paths lie.
    #[serde(default)]
    pub mean_path_m: Option<f64>,
}

/// How all missions ended.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct Outcomes {
    /// Arrived.
    pub arrive: usize,
    /// Hit land.
    pub land: usize,
    /// Hit another vessel.
    pub obstacle: usize,
    /// Lost the goal.
    pub vanish: usize,
    /// Ran out of decisions.
    pub step_limit: usize,
}

/// How often the traffic shield replaced the policy's first choice.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct ShieldOverrides {
    /// Decisions whose order was the shield's.
    pub total: u64,
    /// Decisions taken in all.
    pub decisions: u64,
    /// Missions sailed.
    pub missions: u64,
    /// Overrides per 100 decisions (`null` before any decision).
    pub per_100_decisions: Option<f64>,
    /// Overrides per mission (`null` before any mission).
    pub per_mission: Option<f64>,
}

impl ShieldOverrides {
    /// Counts one mission of `decisions` decisions, `overrides` of them the shield's.
    pub fn add(&mut self, decisions: u64, overrides: u64) {
        self.total += overrides;
        self.decisions += decisions;
        self.missions += 1;
        self.per_100_decisions =
            (self.decisions > 0).then(|| 100.0 * self.total as f64 / self.decisions as f64);
        self.per_mission = Some(self.total as f64 / self.missions as f64);
    }
}

/// `vnplv eval --json`.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Report {
    /// The evaluation seed.
    pub seed: u64,
    /// RATD per bin.
    pub ratd_by_bin: Vec<BinReport>,
    /// Outcome counts.
    pub outcomes: Outcomes,
    /// How often the traffic shield replaced the policy's first choice (all zero without a
    /// shield).
    #[serde(default)]
    pub shield_overrides: ShieldOverrides,
    /// Bins the map could not fill, degrees.
    pub bins_short: Vec<f64>,
    /// Digest of every trajectory (for determinism checks).
    pub digest: String,
}

/// The RATD table of `results`, bins as `fills` say.
pub fn report(seed: u64, fills: &[BinFill], results: &[MissionResult]) -> Report {
    let mut tally = EndTally::default();
    for r in results {
        tally.add(&r.mission, r.end);
        tally.add_decisions(r.decisions, r.shield_overrides);
    }
    tally.report(seed, fills, format!("{:016x}", digest(results)))
}

/// How missions ended, counted per distance bin: all a report needs of them, in memory that
/// does not grow with their number (a soak's missions are counted, not kept).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EndTally {
    outcomes: Outcomes,
    overrides: ShieldOverrides,
    /// Bin (degrees), missions, arrivals, summed path length (metres); one entry a bin seen.
    by_bin: Vec<(f64, usize, usize, f64)>,
}

impl EndTally {
    /// Counts one `mission` that ended with `end`.
    pub fn add(&mut self, mission: &Mission, end: EpisodeEnd) {
        let bin_deg = mission.bin_deg;
        let path = f64::from(mission.path_length_m);
        let o = &mut self.outcomes;
        match end {
            EpisodeEnd::Arrived => o.arrive += 1,
            EpisodeEnd::HitLand => o.land += 1,
            EpisodeEnd::HitObstacle => o.obstacle += 1,
            EpisodeEnd::Vanished => o.vanish += 1,
            EpisodeEnd::StepLimit => o.step_limit += 1,
        }
        let arrived = usize::from(end.is_success());
        match self.by_bin.iter_mut().find(|(b, ..)| *b == bin_deg) {
            Some((_, n, a, l)) => (*n, *a, *l) = (*n + 1, *a + arrived, *l + path),
            None => self.by_bin.push((bin_deg, 1, arrived, path)),
        }
    }

    /// Counts a mission's decisions and how many of them the shield overrode.
    pub fn add_decisions(&mut self, decisions: u64, overrides: u64) {
        self.overrides.add(decisions, overrides);
    }

    /// The RATD table of the missions counted, bins as `fills` say, with the `digest` given.
    pub fn report(&self, seed: u64, fills: &[BinFill], digest: String) -> Report {
        let ratd_by_bin = fills
            .iter()
            .map(|f| {
                let (n, arrived, length) = self
                    .by_bin
                    .iter()
                    .find(|(b, ..)| *b == f.bin_deg)
                    .map_or((0, 0, 0.0), |&(_, n, a, l)| (n, a, l));
                BinReport {
                    bin_deg: f.bin_deg,
                    missions: n,
                    arrived,
                    ratd: (n > 0).then(|| 100.0 * arrived as f64 / n as f64),
                    requested: f.requested,
                    mean_path_m: (n > 0).then(|| length / n as f64),
                }
            })
            .collect();
        Report {
            seed,
            ratd_by_bin,
            outcomes: self.outcomes,
            shield_overrides: self.overrides,
            bins_short: fills
                .iter()
                .filter(|f| !f.full())
                .map(|f| f.bin_deg)
                .collect(),
            digest,
        }
    }
}

/// FNV-1a over every mission's end, decisions and track bits.
pub fn digest(results: &[MissionResult]) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325u64;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01B3);
        }
    };
    for r in results {
        eat(&r.mission.id.to_le_bytes());
        eat(&[r.end as u8]);
        eat(&r.decisions.to_le_bytes());
        for p in &r.track {
            eat(&p[0].to_bits().to_le_bytes());
            eat(&p[1].to_bits().to_le_bytes());
        }
    }
    h
}
