//! One simulator process's whole run: missions drawn as `vnplv eval` draws them, sailed
//! through the loop, reported as a [`RunRecord`].

use vnplv_interfaces::EpisodeEnd;

use crate::config::SimConfig;
use crate::env::Env;
use crate::eval::{MissionResult, report, report_of_ends};
use crate::ipc::run_record::{MissionRecord, RunRecord};
use crate::ipc::sim_node::{SimEvent, SimNodeError, SimNodeOptions, run_sim_node};
use crate::mission::{BINS_DEG, BinFill, Mission, sample_missions};
use crate::scene::Scene;
use crate::traffic::TrafficSource;

/// What a simulator process sails.
#[derive(Debug, Clone)]
pub struct SimRunRequest {
    /// The simulation's parameters.
    pub cfg: SimConfig,
    /// Other vessels.
    pub source: TrafficSource,
    /// Missions per distance bin, drawn as `vnplv eval` draws them.
    pub missions_per_bin: usize,
    /// The seed of missions and traffic.
    pub seed: u64,
    /// Sail this many missions in all, cycling through the drawn ones under new numbers (a
    /// soak); `None` sails each drawn mission once.
    pub total_missions: Option<usize>,
    /// Keep every mission's trajectory in the record (a soak keeps only counts, so that its
    /// memory does not grow with its length).
    pub keep_missions: bool,
    /// Keep other vessels' tracks too (for pictures).
    pub record_obstacles: bool,
}

/// The missions of `req` on `scene`, and how the bins filled.
pub fn missions_of(scene: &Scene<'_>, req: &SimRunRequest) -> (Vec<Mission>, Vec<BinFill>) {
    let (drawn, fills) = sample_missions(scene, &BINS_DEG, req.missions_per_bin, req.seed);
    let Some(total) = req.total_missions else {
        return (drawn, fills);
    };
    let missions = drawn
        .iter()
        .cycle()
        .take(if drawn.is_empty() { 0 } else { total })
        .enumerate()
        .map(|(i, m)| Mission {
            id: i as u32 + 1,
            ..m.clone()
        })
        .collect();
    (missions, fills)
}

/// Sails `req` on `scene` through the loop of `opts`; `progress(done, total)` after each
/// mission, `event` for what the loop notices.
pub fn run_sim_process(
    scene: &Scene<'_>,
    req: &SimRunRequest,
    opts: &SimNodeOptions,
    progress: &mut dyn FnMut(usize, usize),
    event: &mut dyn FnMut(&SimEvent),
) -> Result<RunRecord, SimNodeError> {
    let (missions, fills) = missions_of(scene, req);
    let mut env = Env::new(scene, req.cfg, req.source.clone());
    env.record_obstacles(req.record_obstacles);
    let total = missions.len();
    let mut kept: Vec<MissionResult> =
        Vec::with_capacity(if req.keep_missions { total } else { 0 });
    let mut ends: Vec<(f64, EpisodeEnd)> = Vec::with_capacity(total);
    let mut done = 0;
    let (stats, events) = run_sim_node(
        &mut env,
        &missions,
        req.seed,
        opts,
        &mut |r| {
            ends.push((r.mission.bin_deg, r.end));
            if req.keep_missions {
                kept.push(r);
            }
            done += 1;
            progress(done, total);
        },
        event,
    )?;
    let report = if req.keep_missions {
        report(req.seed, &fills, &kept)
    } else {
        report_of_ends(req.seed, &fills, &ends, String::new())
    };
    Ok(RunRecord {
        report,
        ipc: stats,
        events,
        missions: kept.into_iter().map(MissionRecord::from).collect(),
    })
}
