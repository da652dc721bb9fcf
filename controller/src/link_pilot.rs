//! The onboard [`Controller`] as the controller process's [`Pilot`] (feature `ipc`).

use vnplv_link::Pilot;

use crate::controller::Controller;
use crate::interfaces::{Command, MissionMessage, Observation};
use crate::q_engine::QEngine;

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
