//! The simulator as an iceoryx2 process (feature `ipc`): the closed loop with a controller
//! process, over the transport of [`vnplv_link`].
//!
//! | module | what it holds |
//! | --- | --- |
//! | [`controller_presence`] | the simulator's view of its controller: awaited, present, lost, returned |
//! | [`sim_node`] | the simulator's loop: lockstep or real time, failsafes, statistics |
//! | [`policy_pilot`] | a simulator [`Policy`](crate::policy::Policy) as a controller-process pilot |
//! | [`kept_events`] | the first events of a run, for its record, and a count of the rest |
//! | [`run_record`] | what a simulator process hands back: results, statistics, events |
//! | [`sim_process`] | a simulator process's whole run: missions drawn, sailed, reported |

pub mod controller_presence;
pub mod kept_events;
pub mod policy_pilot;
pub mod run_record;
pub mod sim_node;
pub mod sim_process;

pub use controller_presence::ControllerPresence;
pub use kept_events::KeptEvents;
pub use policy_pilot::PolicyPilot;
pub use run_record::{MissionRecord, RunRecord};
pub use sim_node::{
    LoopMode, LoopStats, SimEvent, SimNodeError, SimNodeOptions, SimNodeRun, run_sim_node,
};
pub use sim_process::{MissionQueue, SimRunRequest, missions_of, run_sim_process};
