//! The onboard controller as an evaluation policy, in-process: what `vnplv eval --policy
//! FILE.onnx` sails with, step for step the same code the vessel runs.

use std::path::{Path, PathBuf};

use vnplv_controller::traffic_shield::TrafficShield;
use vnplv_controller::{
    Controller, ControllerConfig, Policy as PolicyFile, PolicyError, StaticQNet,
};
use vnplv_interfaces::{Action, Observation, Order, RoutePlanner};
use vnplv_simulator::mission::Mission;
use vnplv_simulator::policy::Policy;

/// A controller with the fixed-size engine, behind the simulator's policy trait.
#[derive(Debug, Clone)]
pub struct ControllerPolicy<'a> {
    controller: Controller<'a, Box<StaticQNet>>,
}

impl<'a> ControllerPolicy<'a> {
    /// A controller on `planner` running `engine`, configured for its map, with `shield` (or
    /// none) against other vessels.
    pub fn new(
        planner: RoutePlanner<'a>,
        engine: Box<StaticQNet>,
        shield: Option<TrafficShield>,
    ) -> Result<Self, vnplv_controller::ConfigError> {
        let config = ControllerConfig {
            traffic_shield: shield,
            ..ControllerConfig::for_map(planner.grid())
        };
        Ok(Self {
            controller: Controller::new(planner, engine, config)?,
        })
    }
}

impl Policy for ControllerPolicy<'_> {
    fn begin(&mut self, mission: &Mission, _first: &Observation) {
        // Each mission's ticks start again at 0: without this, a worker's second mission would
        // open with a stale-tick all-stop, and results would depend on the worker schedule.
        self.controller.reset_ticks();
        // A failed plan is not lost: the controller answers with an all-stop and NoRoute, which
        // the mission then counts, just as the vessel would report it.
        let _ = self
            .controller
            .start_mission(mission.origin, mission.destination);
    }

    fn act(&mut self, obs: &Observation) -> Option<Action> {
        match self.controller.step(obs).validate() {
            Ok((Order::Move(a), _)) => Some(a),
            Ok((Order::AllStop, _)) | Err(_) => None,
        }
    }

    fn shield_overrode(&self) -> bool {
        self.controller.shield_overrode()
    }
}

/// A policy file that could not be used, with its name once.
#[derive(Debug, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct PolicyFileError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

impl PolicyFileError {
    /// The error of `path`, worded without repeating the path the controller's error may hold.
    pub fn new(path: &Path, e: PolicyError) -> Self {
        let reason = match e {
            PolicyError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
                format!("{source} (--policy takes greedy, random or an ONNX policy file)")
            }
            PolicyError::Io { source, .. } => source.to_string(),
            other => other.to_string(),
        };
        Self {
            path: path.to_path_buf(),
            reason,
        }
    }
}

/// Reads and checks a policy file (see [`vnplv_controller::load_policy`]).
pub fn load_policy_file(path: &Path) -> Result<PolicyFile, PolicyFileError> {
    vnplv_controller::load_policy(path).map_err(|e| PolicyFileError::new(path, e))
}

impl vnplv_link::Pilot for ControllerPolicy<'_> {
    fn start(&mut self, m: &vnplv_interfaces::MissionMessage) {
        vnplv_link::Pilot::start(&mut self.controller, m);
    }

    fn step(&mut self, obs: &Observation) -> vnplv_interfaces::Command {
        self.controller.step(obs)
    }
}
