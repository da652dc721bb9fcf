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
    /// Decisions whose command said the traffic shield overrode the network.
    #[serde(default)]
    pub shield_overrides: u64,
    /// Sum of the rewards.
    pub reward: f64,
    /// The plan's intermediary goals.
    pub goals: Vec<[f32; 2]>,
    /// The vessel after every physics step.
    pub track: Vec<[f32; 2]>,
    /// Other vessels after every decision (when recorded); `None` for a vessel idle then,
    /// whose position is not finite (JSON has no NaN).
    pub obstacle_track: Vec<Vec<Option<[f32; 2]>>>,
}

impl From<MissionResult> for MissionRecord {
    fn from(r: MissionResult) -> Self {
        Self {
            mission: r.mission,
            end: r.end as u8,
            decisions: r.decisions,
            shield_overrides: r.shield_overrides,
            reward: r.reward,
            goals: r.goals,
            track: r.track,
            obstacle_track: r
                .obstacle_track
                .into_iter()
                .map(|at| {
                    at.into_iter()
                        .map(|p| p.iter().all(|v| v.is_finite()).then_some(p))
                        .collect()
                })
                .collect(),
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
            shield_overrides: self.shield_overrides,
            reward: self.reward,
            goals: self.goals,
            track: self.track,
            obstacle_track: self
                .obstacle_track
                .into_iter()
                .map(|at| at.into_iter().map(|p| p.unwrap_or([f32::NAN; 2])).collect())
                .collect(),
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
    /// Why the run stopped before its last mission, if it did (the report then counts the
    /// missions sailed until then).
    #[serde(default)]
    pub ended_early: Option<String>,
    /// Whether it stopped because no controller came back within the wait (the controller's
    /// end is then the cause to name, not the simulator).
    #[serde(default)]
    pub gave_up_on_controller: bool,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: a random vessel with no room to appear is idle at NaN, serde_json wrote it
    /// as `null`, and `vnplv run --png` failed reading the record back.
    #[test]
    fn a_record_with_an_idle_vessel_round_trips_through_json() {
        let result = MissionResult {
            mission: Mission {
                id: 3,
                origin: [0.0, 0.0],
                destination: [100.0, 0.0],
                bin_deg: 0.01,
                path_length_m: 100.0,
                goals: None,
            },
            end: EpisodeEnd::Arrived,
            decisions: 2,
            shield_overrides: 1,
            reward: 1.5,
            goals: vec![[100.0, 0.0]],
            track: vec![[0.0, 0.0], [50.0, 0.0]],
            obstacle_track: vec![
                vec![[10.0, 20.0], [f32::NAN; 2]],
                vec![[11.0, 21.0], [5.0, 6.0]],
            ],
        };
        let json = serde_json::to_string(&MissionRecord::from(result.clone())).unwrap();
        let back: MissionRecord = serde_json::from_str(&json).unwrap();
        let back = back.into_result().unwrap();
        assert!(back.obstacle_track[0][1].iter().all(|v| v.is_nan()));
        assert_eq!(back.obstacle_track[0][0], result.obstacle_track[0][0]);
        assert_eq!(back.obstacle_track[1], result.obstacle_track[1]);
        assert_eq!((back.end, back.track), (result.end, result.track));
    }
}
