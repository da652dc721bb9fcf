//! [`Pilot`]: what a controller process steers with — the onboard [`Controller`], or any
//! other policy a test or an evaluation wants to sail through the same loop.

use crate::controller::Controller;
use crate::interfaces::{Command, MissionMessage, Observation};
use crate::q_engine::QEngine;

/// Turns mission orders and observations into commands.
pub trait Pilot {
    /// A mission order arrived (already validated): plan it.
    fn start(&mut self, mission: &MissionMessage);
    /// The command for a validated observation.
    fn step(&mut self, obs: &Observation) -> Command;
}

impl<E: QEngine, const N: usize> Pilot for Controller<'_, E, N> {
    fn start(&mut self, mission: &MissionMessage) {
        // A failed plan is not lost: the next step answers with an all-stop and NoRoute.
        let _ = self.start_numbered_mission(
            mission.mission,
            mission.tick,
            mission.origin,
            mission.destination,
        );
    }

    fn step(&mut self, obs: &Observation) -> Command {
        Controller::step(self, obs)
    }
}
