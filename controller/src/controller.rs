//! [`Controller`]: one observation in, one command out, with every failure an explicit stop.

use crate::action_choice::{choose, choose_safe};
use crate::config::{ConfigError, ControllerConfig};
use crate::interfaces::{
    Command, ControllerStatus, Observation, RouteError, RoutePlanner, RouteSummary,
};
use crate::local_view::{ViewBits, build_view_bits};
use crate::network::{ACTIONS, Family, VVN_INPUTS};
use crate::q_engine::QEngine;
use crate::rolling_plan::{Progress, ROUTE_CAPACITY, RollingPlan};
use crate::shadow_goal::ShadowGoal;
use crate::vvn_input::vvn_input;
use crate::way_out::way_out;

/// Which mission the plan belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mission {
    /// No plan.
    None,
    /// Planned by [`Controller::start_mission`] (`None`: the next observation's mission number
    /// is adopted) or [`Controller::start_numbered_mission`] (only that number's observations
    /// sail this plan); either way only observations with the plan's destination.
    Pending(Option<u32>),
    /// Planned for this mission number.
    Active(u32),
}

/// The onboard controller.
///
/// Each [`Controller::step`]:
/// 1. refuses a tick not greater than the last valid one (`StaleObservation`), then an observation
///    that fails [`Observation::validate`] (`InvalidObservation`), a vessel off the map or
///    aground, in a land cell with land all around (`OffMap`), mission 0 (`NoMission`);
/// 2. plans the observation's mission if it is new, or its destination is not the plan's (from
///    the vessel to `obs.destination`; `NoRoute` if none), advances the rolling-wave plan,
///    stops with `Arrived` within the target radius of the destination, and plans again from
///    the vessel if it is more than the replanning distance from its leg (`NoRoute` if that
///    fails). A vessel in a shore cell of the raster plans from the water next to it
///    ([`way_out`]);
/// 3. builds the network's input (the local view around the shadow goal for VNPLV, the four
///    coordinates for VVN), runs the engine, and picks the best safe action (`NoSafeAction` if
///    none, or if the engine fails). With the traffic shield on, a command whose action is not
///    the one the network would have taken among land-safe moves says so
///    ([`Command::SHIELD_OVERRODE`]).
///
/// Every stop is [`Command::all_stop`] with its status. The step allocates nothing, reads no
/// clock and draws no random number: its output is a function of the observations so far.
#[derive(Debug, Clone)]
pub struct Controller<'a, E: QEngine, const N: usize = ROUTE_CAPACITY> {
    planner: RoutePlanner<'a>,
    engine: E,
    config: ControllerConfig,
    plan: RollingPlan<N>,
    mission: Mission,
    last_tick: Option<u64>,
    view: ViewBits,
    state: [f32; VVN_INPUTS],
    q: [f32; ACTIONS],
    shadow: Option<ShadowGoal>,
    overrode: bool,
}

impl<'a, E: QEngine, const N: usize> Controller<'a, E, N> {
    /// A controller over a map and its waypoint table, running `engine`.
    pub fn new(
        planner: RoutePlanner<'a>,
        engine: E,
        config: ControllerConfig,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        let layout = engine.family().view_layout().unwrap_or_default();
        Ok(Self {
            planner,
            config,
            plan: RollingPlan::new(),
            mission: Mission::None,
            last_tick: None,
            view: ViewBits::empty(layout),
            engine,
            state: [0.0; VVN_INPUTS],
            q: [f32::NAN; ACTIONS],
            shadow: None,
            overrode: false,
        })
    }

    /// Plans a mission from `origin` to `destination` (metres); the next observation with a
    /// non-zero mission number and this destination sails it (another destination is planned
    /// on its own). On error no mission is held.
    pub fn start_mission(
        &mut self,
        origin: [f32; 2],
        destination: [f32; 2],
    ) -> Result<RouteSummary, RouteError> {
        self.mission = Mission::None;
        let s = self.plan.plan(&self.planner, origin, destination)?;
        self.mission = Mission::Pending(None);
        Ok(s)
    }

    /// Plans mission number `mission`, whose observations begin at tick `first_tick`, as a
    /// simulator orders it: an observation of another mission is planned on its own, and one
    /// older than `first_tick` is stale, even if the ticks went backwards (a restarted
    /// simulator counts from 0 again). On error no mission is held.
    pub fn start_numbered_mission(
        &mut self,
        mission: u32,
        first_tick: u64,
        origin: [f32; 2],
        destination: [f32; 2],
    ) -> Result<RouteSummary, RouteError> {
        self.last_tick = first_tick.checked_sub(1);
        let s = self.start_mission(origin, destination)?;
        self.mission = Mission::Pending(Some(mission));
        Ok(s)
    }

    /// Forgets the tick history, as after a restart of the peer.
    pub fn reset_ticks(&mut self) {
        self.last_tick = None;
    }

    /// The command for one observation.
    pub fn step(&mut self, obs: &Observation) -> Command {
        let stop = |s: ControllerStatus| Command::all_stop(obs.tick, obs.mission, s);
        if self.last_tick.is_some_and(|t| obs.tick <= t) {
            return stop(ControllerStatus::StaleObservation);
        }
        self.q = [f32::NAN; ACTIONS];
        self.shadow = None;
        self.overrode = false;
        if obs.validate().is_err() {
            return stop(ControllerStatus::InvalidObservation);
        }
        // Only a valid observation moves the tick on: a corrupt one stamped u64::MAX would
        // make every later tick stale.
        self.last_tick = Some(obs.tick);
        let pos = obs.position;
        let Some(origin) = way_out(self.planner.grid(), pos) else {
            return stop(ControllerStatus::OffMap);
        };
        if obs.mission == 0 {
            return stop(ControllerStatus::NoMission);
        }
        let family = self.engine.family();
        let goal = match family {
            Family::Vnplv(_) => match self.follow_plan(obs, origin) {
                Ok(Some(goal)) => goal,
                Ok(None) => return stop(ControllerStatus::Arrived),
                Err(status) => return stop(status),
            },
            Family::Vvn => {
                // The baseline has no planner: it steers for the destination itself. One off
                // the map or on land is never reached (it was steered for with `Ok` for ever,
                // where the planner says `NoRoute`).
                let d = obs.destination;
                if self.planner.grid().is_land(d[0], d[1]) {
                    return stop(ControllerStatus::NoRoute);
                }
                if self.within_target(pos, d) {
                    return stop(ControllerStatus::Arrived);
                }
                d
            }
        };
        let mut q = [f32::NAN; ACTIONS];
        let computed = match family {
            Family::Vnplv(layout) => {
                match build_view_bits(self.planner.grid(), obs, goal, layout, &mut self.view) {
                    Ok(shadow) => self.shadow = Some(shadow),
                    Err(_) => return stop(ControllerStatus::OffMap),
                }
                self.engine.q_values_of_view(&self.view, &mut q)
            }
            Family::Vvn => {
                self.state = vvn_input(self.planner.grid(), pos, goal);
                self.engine.q_values(&self.state, &mut q)
            }
        };
        if computed.is_err() {
            return stop(ControllerStatus::NoSafeAction);
        }
        self.q = q;
        let choice = if self.config.safety_mask {
            let grid = self.planner.grid();
            let decision_m = self.config.decision_m;
            let traffic = self.config.traffic_shield.as_ref().map(|s| (s, obs));
            let shielded = choose_safe(&q, grid, pos, decision_m, traffic);
            if traffic.is_some() {
                // The network's own first choice is the best land-safe move: the mask is not
                // the shield.
                let own = choose_safe(&q, grid, pos, decision_m, None);
                self.overrode = shielded.map(|c| c.action) != own.map(|c| c.action);
            }
            shielded
        } else {
            choose(&q, &[true; ACTIONS])
        };
        match choice {
            Some(c) => Command {
                tick: obs.tick,
                mission: obs.mission,
                action: c.action as u8,
                status: ControllerStatus::Ok as u8,
                flags: if self.overrode {
                    Command::SHIELD_OVERRODE
                } else {
                    0
                },
                reserved: 0,
                goal,
                q: c.q,
                reserved2: 0,
            },
            None => stop(ControllerStatus::NoSafeAction),
        }
    }

    /// Whether the last step's action was the traffic shield's, not the network's first
    /// choice among land-safe moves (false where it stopped, or sailed without the shield).
    pub fn shield_overrode(&self) -> bool {
        self.overrode
    }

    /// Whether `pos` is within the target radius of `d`: the destination is reached.
    fn within_target(&self, pos: [f32; 2], d: [f32; 2]) -> bool {
        libm::hypotf(pos[0] - d[0], pos[1] - d[1]) <= self.config.target_radius_m
    }

    /// Brings the plan up to date with `obs`, planning from `origin` (the vessel, or the water
    /// next to it); the goal to steer for, `None` on arrival, or the status of the stop.
    fn follow_plan(
        &mut self,
        obs: &Observation,
        origin: [f32; 2],
    ) -> Result<Option<[f32; 2]>, ControllerStatus> {
        let pos = obs.position;
        // The destination too: a mission number may be reused (a restarted simulator numbers
        // from 1 again), and following the old plan would steer for the old destination.
        let same_destination = self.plan.destination() == obs.destination;
        match self.mission {
            Mission::Pending(None) if same_destination => {
                self.mission = Mission::Active(obs.mission);
            }
            Mission::Pending(Some(m)) | Mission::Active(m)
                if m == obs.mission && same_destination =>
            {
                self.mission = Mission::Active(m);
            }
            _ => {
                self.mission = Mission::None;
                if self
                    .plan
                    .plan(&self.planner, origin, obs.destination)
                    .is_err()
                {
                    return Err(ControllerStatus::NoRoute);
                }
                self.mission = Mission::Active(obs.mission);
            }
        }
        // Within the target radius of the destination the mission is done, whatever goals are
        // left: a route round a shore can lead away from a destination 80 m off, and the plan
        // steered for its next node before it said `Arrived`.
        let d = self.plan.destination();
        if self.within_target(pos, d) {
            return Ok(None);
        }
        match self.plan.advance(pos, self.config.target_radius_m) {
            Progress::Arrived => return Ok(None),
            Progress::Idle => return Err(ControllerStatus::NoRoute),
            Progress::Goal(_) => {}
        }
        if self.plan.distance_to_leg(pos) > self.config.replan_distance_m {
            let destination = self.plan.destination();
            if self.plan.plan(&self.planner, origin, destination).is_err() {
                // Retried on the next observation of this mission, from wherever it then is.
                self.mission = Mission::None;
                return Err(ControllerStatus::NoRoute);
            }
            if let Progress::Arrived = self.plan.advance(pos, self.config.target_radius_m) {
                return Ok(None);
            }
        }
        self.plan.goal().map(Some).ok_or(ControllerStatus::NoRoute)
    }

    /// The plan being followed.
    pub fn plan(&self) -> &RollingPlan<N> {
        &self.plan
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The route planner (map and table).
    pub fn planner(&self) -> &RoutePlanner<'a> {
        &self.planner
    }

    /// The engine.
    pub fn engine(&self) -> &E {
        &self.engine
    }

    /// The engine, mutably (to swap weights between episodes).
    pub fn engine_mut(&mut self) -> &mut E {
        &mut self.engine
    }

    /// The local view of the last step that built one (VNPLV).
    pub fn last_view(&self) -> &ViewBits {
        &self.view
    }

    /// The four inputs of the last step that ran the network (VVN).
    pub fn last_state(&self) -> &[f32; VVN_INPUTS] {
        &self.state
    }

    /// The Q-values of the last step (NaN where the step stopped before the network).
    pub fn last_q(&self) -> &[f32; ACTIONS] {
        &self.q
    }

    /// Where the last step drew the goal (VNPLV only).
    pub fn last_shadow(&self) -> Option<ShadowGoal> {
        self.shadow
    }
}
