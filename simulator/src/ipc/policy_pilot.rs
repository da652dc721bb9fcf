//! [`PolicyPilot`]: any simulator [`Policy`] (greedy, random) steering from a controller
//! process, so that the references sail the same loop as the onboard controller.

use vnplv_controller::ipc::Pilot;
use vnplv_interfaces::{Command, ControllerStatus, MissionMessage, Observation};

use crate::mission::Mission;
use crate::policy::Policy;

/// A policy behind the controller process's [`Pilot`] trait.
pub struct PolicyPilot<P: Policy> {
    policy: P,
}

impl<P: Policy> PolicyPilot<P> {
    /// Wraps `policy`.
    pub fn new(policy: P) -> Self {
        Self { policy }
    }
}

impl<P: Policy> Pilot for PolicyPilot<P> {
    fn start(&mut self, m: &MissionMessage) {
        let mission = Mission {
            id: m.mission,
            origin: m.origin,
            destination: m.destination,
            bin_deg: 0.0,
            path_length_m: 0.0,
            goals: None,
        };
        self.policy.begin(&mission, &Observation::default());
    }

    fn step(&mut self, obs: &Observation) -> Command {
        match self.policy.act(obs) {
            Some(a) => Command {
                action: a as u8,
                ..Command::all_stop(obs.tick, obs.mission, ControllerStatus::Ok)
            },
            None => Command::all_stop(obs.tick, obs.mission, ControllerStatus::NoSafeAction),
        }
    }
}
