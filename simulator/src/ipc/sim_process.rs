//! One simulator process's whole run: missions drawn as `vnplv eval` draws them, sailed
//! through the loop, reported as a [`RunRecord`].

use crate::config::SimConfig;
use crate::env::Env;
use crate::eval::{EndTally, MissionResult, report};
use crate::ipc::run_record::{MissionRecord, RunRecord};
use crate::ipc::sim_node::{SimEvent, SimNodeError, SimNodeOptions, run_sim_node};
use crate::mission::{BINS_DEG, BinFill, Mission, direct, sample_missions};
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
    /// Sail each mission with its destination as its only goal and
    /// [`SimConfig::for_direct_missions`], as `vnplv eval` sails a VVN policy (which has no planner).
    pub direct: bool,
}

/// The missions of `req` on `scene`, and how the bins filled.
pub fn missions_of(scene: &Scene<'_>, req: &SimRunRequest) -> (MissionQueue, Vec<BinFill>) {
    let (drawn, fills) = sample_missions(scene, &BINS_DEG, req.missions_per_bin, req.seed);
    let drawn = if req.direct { direct(&drawn) } else { drawn };
    (MissionQueue::new(drawn, req.total_missions), fills)
}

/// The missions a process sails, made one at a time: a soak of any length (`--minutes`
/// asks for as many as time allows) holds only the drawn ones.
#[derive(Debug, Clone)]
pub struct MissionQueue {
    drawn: Vec<Mission>,
    /// `None`: each drawn mission once, as drawn.
    total: Option<usize>,
    next: usize,
}

impl MissionQueue {
    /// `drawn` once each, or `total` missions cycling through them under new numbers.
    pub fn new(drawn: Vec<Mission>, total: Option<usize>) -> Self {
        Self {
            drawn,
            total,
            next: 0,
        }
    }

    /// How many missions the queue holds in all.
    pub fn total(&self) -> usize {
        match self.total {
            _ if self.drawn.is_empty() => 0,
            Some(t) => t,
            None => self.drawn.len(),
        }
    }
}

impl Iterator for MissionQueue {
    type Item = Mission;

    fn next(&mut self) -> Option<Mission> {
        let i = self.next;
        if i >= self.total() {
            return None;
        }
        self.next += 1;
        let m = self.drawn.get(i % self.drawn.len())?;
        Some(match self.total {
            None => m.clone(),
            // Numbers 1..=u32::MAX and round again: 0 is "no mission", and two missions in
            // a row always differ, which is what makes the controller plan anew.
            Some(_) => Mission {
                id: (i % u32::MAX as usize) as u32 + 1,
                ..m.clone()
            },
        })
    }
}

/// Sails `req` on `scene` through the loop of `opts`; `progress(done, total)` after each
/// mission, `event` for what the loop notices. A loop that stops early still gives its record
/// (with [`RunRecord::ended_early`]), and its error beside it: hours of a soak are not lost
/// to a controller that died in its last minute.
pub fn run_sim_process(
    scene: &Scene<'_>,
    req: &SimRunRequest,
    opts: &SimNodeOptions,
    progress: &mut dyn FnMut(usize, usize),
    event: &mut dyn FnMut(&SimEvent),
) -> Result<(RunRecord, Option<SimNodeError>), SimNodeError> {
    let (mut missions, fills) = missions_of(scene, req);
    let cfg = if req.direct {
        req.cfg.for_direct_missions()
    } else {
        req.cfg
    };
    let mut env = Env::new(scene, cfg, req.source.clone());
    env.record_obstacles(req.record_obstacles);
    let total = missions.total();
    let mut kept: Vec<MissionResult> = Vec::new();
    let mut tally = EndTally::default();
    let mut done = 0;
    let run = run_sim_node(
        &mut env,
        &mut missions,
        req.seed,
        opts,
        &mut |r| {
            tally.add(&r.mission, r.end);
            tally.add_decisions(r.decisions, r.shield_overrides);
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
        tally.report(req.seed, &fills, String::new())
    };
    let record = RunRecord {
        report,
        ipc: run.stats,
        events: run.events,
        missions: kept.into_iter().map(MissionRecord::from).collect(),
        ended_early: run.ended_early.as_ref().map(ToString::to_string),
        gave_up_on_controller: matches!(run.ended_early, Some(SimNodeError::NoController { .. })),
    };
    Ok((record, run.ended_early))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drawn(n: u32) -> Vec<Mission> {
        (1..=n)
            .map(|id| Mission {
                id,
                origin: [id as f32, 0.0],
                destination: [0.0, id as f32],
                bin_deg: 0.01,
                path_length_m: 100.0,
                goals: None,
            })
            .collect()
    }

    #[test]
    fn drawn_missions_are_sailed_once_as_drawn() {
        let q = MissionQueue::new(drawn(3), None);
        assert_eq!(q.total(), 3);
        assert_eq!(q.map(|m| m.id).collect::<Vec<_>>(), [1, 2, 3]);
    }

    #[test]
    fn a_soak_cycles_under_new_numbers() {
        let q = MissionQueue::new(drawn(2), Some(5));
        assert_eq!(q.total(), 5);
        let m: Vec<_> = q.collect();
        assert_eq!(m.iter().map(|m| m.id).collect::<Vec<_>>(), [1, 2, 3, 4, 5]);
        assert_eq!(m[4].origin, [1.0, 0.0]);
        assert_eq!(m[3].origin, [2.0, 0.0]);
    }

    #[test]
    fn soak_by_minutes_no_longer_builds_its_whole_mission_list() {
        // `--minutes` asks for usize::MAX / 2 missions; collecting them overflowed capacity.
        let mut q = MissionQueue::new(drawn(2), Some(usize::MAX / 2));
        assert_eq!(q.total(), usize::MAX / 2);
        assert_eq!(q.nth(10).map(|m| m.id), Some(11));
        // Numbers go round within 1..=u32::MAX and never reach 0.
        let mut q = MissionQueue::new(drawn(2), Some(usize::MAX / 2));
        q.next = u32::MAX as usize - 1;
        let ids: Vec<_> = q.take(3).map(|m| m.id).collect();
        assert_eq!(ids, [u32::MAX, 1, 2]);
        assert_eq!(MissionQueue::new(Vec::new(), Some(9)).next(), None);
    }
}
