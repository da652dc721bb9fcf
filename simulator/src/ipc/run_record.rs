//! [`RunRecord`]: what a simulator process hands back to the command that started it — the
//! evaluation report, the loop's statistics, its events and every mission's trajectory — as
//! JSON, whose floats round-trip exactly, so the parent's digest and picture are the ones an
//! in-process evaluation would make.

use serde::{Deserialize, Serialize};
use vnplv_interfaces::EpisodeEnd;

use crate::eval::{MissionResult, Report};
use crate::ipc::sim_node::{LoopStats, SimEvent};
use crate::mission::Mission;

/// One mission's result, with its end as the byte of [`EpisodeEnd`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionRecord {
    /// The mission.
    pub mission: Mission,
    /// How it ended ([`EpisodeEnd`] as `u8`).
    pub end: u8,
    /// Decisions taken.
    pub decisions: u64,
    /// Sum of the rewards.
    pub reward: f64,
    /// The plan's intermediary goals.
    pub goals: Vec<[f32; 2]>,
    /// The vessel after every physics step.
    pub track: Vec<[f32; 2]>,
    /// Other vessels after every decision (when recorded).
    pub obstacle_track: Vec<Vec<[f32; 2]>>,
}

impl From<MissionResult> for MissionRecord {
    fn from(r: MissionResult) -> Self {
        Self {
            mission: r.mission,
            end: r.end as u8,
            decisions: r.decisions,
            reward: r.reward,
            goals: r.goals,
            track: r.track,
            obstacle_track: r.obstacle_track,
        }
    }
}

impl MissionRecord {
    /// Back to a result; `None` if the end byte names no end.
    pub fn into_result(self) -> Option<MissionResult> {
        Some(MissionResult {
            end: end_from_byte(self.end)?,
            mission: self.mission,
            decisions: self.decisions,
            reward: self.reward,
            goals: self.goals,
            track: self.track,
            obstacle_track: self.obstacle_track,
        })
    }
}

/// Everything a simulator process reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The evaluation report, as `vnplv eval` prints it.
    pub report: Report,
    /// The loop's statistics.
    pub ipc: LoopStats,
    /// What happened, in order.
    pub events: Vec<SimEvent>,
    /// Every mission, in order (empty when not kept).
    pub missions: Vec<MissionRecord>,
}

fn end_from_byte(b: u8) -> Option<EpisodeEnd> {
    [
        EpisodeEnd::Arrived,
        EpisodeEnd::HitObstacle,
        EpisodeEnd::HitLand,
        EpisodeEnd::Vanished,
        EpisodeEnd::StepLimit,
    ]
    .into_iter()
    .find(|e| *e as u8 == b)
}
