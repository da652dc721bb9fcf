//! [`Pilot`]: what a controller process steers with — the onboard controller (its impl lives
//! in `vnplv-controller`, feature `ipc`), or any other policy a test or an evaluation wants to
//! sail through the same loop.

use crate::interfaces::{Command, MissionMessage, Observation};

/// Turns mission orders and observations into commands.
pub trait Pilot {
    /// A mission order arrived (already validated): plan it.
    fn start(&mut self, mission: &MissionMessage);
    /// The command for a validated observation.
    fn step(&mut self, obs: &Observation) -> Command;
}
