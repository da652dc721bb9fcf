//! One environment: a mission in a rapier2d world, stepped one decision at a time.
//!
//! `reset(mission, seed)` builds the world — buffered land as one fixed polyline, the vessel
//! as a dynamic body, the other vessels as kinematic bodies — and returns the first
//! [`Observation`]. `step(order)` runs one decision (several physics steps) and returns the next
//! observation, the paper's outcome and reward, and how the plan ended, if it did.
//!
//! Episodes and plans are the paper's: a plan is the whole mission; its episodes lead to the
//! intermediary goals of the planner's route (the same land-safe route query the controller
//! makes). Reaching a goal is an `Arrive` and starts the next episode; reaching the last one,
//! the destination, ends the plan in success, even with goals before it passed by. Hitting land or a vessel, losing the goal (farther than the vanish
//! distance) or an episode running out of decisions ends it in failure.
//!
//! Everything random comes from the mission's seed, and every environment owns its world, so
//! a mission's trajectory does not depend on which thread runs it.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rapier2d::prelude::*;
use vnplv_interfaces::{
    Action, Contact, EpisodeEnd, MAX_CONTACTS, Observation, Outcome, RouteBuffers,
};

use crate::autopilot::{HullState, control};
use crate::config::SimConfig;
use crate::mission::Mission;
use crate::reward::reward;
use crate::scene::Scene;
use crate::sensor::sense;
use crate::traffic::{Traffic, TrafficContext, TrafficSource, dist};

/// Route points an environment can hold.
pub const ROUTE_CAPACITY: usize = 4096;

const LAND: Group = Group::GROUP_1;
const PROBE: Group = Group::GROUP_2;
const HULL: Group = Group::GROUP_3;
const OBSTACLE: Group = Group::GROUP_4;

/// Why a mission could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResetError {
    /// The origin is on (buffered) land or off the map.
    #[error("mission {0}: the origin is on land or off the map")]
    OriginOnLand(u32),
    /// The destination is on (buffered) land or off the map.
    #[error("mission {0}: the destination is on land or off the map")]
    DestinationOnLand(u32),
    /// No route joins them.
    #[error("mission {id}: no route ({why})")]
    NoRoute {
        /// The mission.
        id: u32,
        /// The planner's reason.
        why: String,
    },
    /// The mission's own goals are empty or not finite.
    #[error("mission {0}: its goals are empty or not finite")]
    BadGoals(u32),
}

/// Why the goals could not be planned again.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplanError {
    /// `reset` has not been called.
    #[error("no mission: call reset first")]
    NoMission,
    /// No route joins the vessel's position and the destination.
    #[error("mission {id}: no route from the vessel ({why})")]
    NoRoute {
        /// The mission.
        id: u32,
        /// The planner's reason.
        why: String,
    },
}

/// Why a step could not be taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StepError {
    /// `reset` has not been called.
    #[error("no mission: call reset first")]
    NoMission,
    /// The plan already ended.
    #[error("the mission already ended ({0:?})")]
    Ended(EpisodeEnd),
}

/// What one decision led to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// The observation after the decision.
    pub observation: Observation,
    /// The paper's outcome of the step (`Arrive` also for an intermediary goal).
    pub outcome: Outcome,
    /// The paper's reward.
    pub reward: f32,
    /// How the plan ended, if it did this step.
    pub end: Option<EpisodeEnd>,
    /// The goal steered for now (after any advance).
    pub goal_index: usize,
}

/// One environment. Borrowing a [`Scene`], it can run many missions one after the other.
pub struct Env<'s> {
    scene: &'s Scene<'s>,
    cfg: SimConfig,
    source: TrafficSource,
    world: PhysicsWorld,
    vessel: RigidBodyHandle,
    probe: ColliderHandle,
    hull: ColliderHandle,
    obstacles: Vec<(RigidBodyHandle, ColliderHandle)>,
    traffic: Traffic,
    rng: Pcg64Mcg,
    mission: Option<Mission>,
    goals: Vec<[f32; 2]>,
    goal: usize,
    tick: u64,
    time_s: f64,
    episode_steps: u32,
    end: Option<EpisodeEnd>,
    prev_goal_dist: f32,
    episode_start_dist: f32,
    prev_obstacle_dist: Option<f32>,
    track: Vec<[f32; 2]>,
    obstacle_track: Vec<Vec<[f32; 2]>>,
    record_obstacles: bool,
    route: Box<RouteBuffers<ROUTE_CAPACITY>>,
}

impl<'s> Env<'s> {
    /// An environment on `scene` with traffic from `source`.
    pub fn new(scene: &'s Scene<'s>, cfg: SimConfig, source: TrafficSource) -> Env<'s> {
        Env {
            scene,
            cfg,
            source,
            world: PhysicsWorld::default(),
            vessel: RigidBodyHandle::invalid(),
            probe: ColliderHandle::invalid(),
            hull: ColliderHandle::invalid(),
            obstacles: Vec::new(),
            traffic: Traffic::default(),
            rng: Pcg64Mcg::seed_from_u64(0),
            mission: None,
            goals: Vec::new(),
            goal: 0,
            tick: 0,
            time_s: 0.0,
            episode_steps: 0,
            end: None,
            prev_goal_dist: 0.0,
            episode_start_dist: 0.0,
            prev_obstacle_dist: None,
            track: Vec::new(),
            obstacle_track: Vec::new(),
            record_obstacles: false,
            route: Box::new(RouteBuffers::new()),
        }
    }

    /// Keep every obstacle's position at every decision (for pictures).
    pub fn record_obstacles(&mut self, on: bool) {
        self.record_obstacles = on;
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Starts `mission` with randomness from `seed`.
    pub fn reset(&mut self, mission: &Mission, seed: u64) -> Result<Observation, ResetError> {
        let grid = &self.scene.grid;
        let id = mission.id;
        if grid.is_land(mission.origin[0], mission.origin[1]) {
            return Err(ResetError::OriginOnLand(id));
        }
        if grid.is_land(mission.destination[0], mission.destination[1]) {
            return Err(ResetError::DestinationOnLand(id));
        }
        self.goals = match &mission.goals {
            Some(g) => {
                if g.is_empty() || !g.iter().flatten().all(|v| v.is_finite()) {
                    return Err(ResetError::BadGoals(id));
                }
                g.clone()
            }
            None => {
                self.scene
                    .planner
                    .route(mission.origin, mission.destination, &mut self.route)
                    .map_err(|e| ResetError::NoRoute {
                        id,
                        why: e.to_string(),
                    })?;
                self.route.waypoints().iter().skip(1).copied().collect()
            }
        };
        self.rng = Pcg64Mcg::seed_from_u64(seed);
        self.mission = Some(mission.clone());
        self.goal = 0;
        self.tick = 0;
        self.time_s = 0.0;
        self.episode_steps = 0;
        self.end = None;
        self.track.clear();
        self.track.push(mission.origin);
        self.obstacle_track.clear();
        self.build_world(mission);
        let ctx = TrafficContext {
            grid,
            route_ahead: &self.route_ahead(mission.origin),
            vessel: mission.origin,
        };
        self.traffic
            .reset(&self.source, &self.cfg.traffic, ctx, &mut self.rng);
        self.place_obstacles(true);
        self.prev_goal_dist = dist(mission.origin, self.goals[0]);
        self.episode_start_dist = self.prev_goal_dist;
        let obs = self.observe();
        self.prev_obstacle_dist = nearest(&obs);
        Ok(obs)
    }

    /// Plans the goals again from where the vessel is, as a pilot that takes over mid-mission
    /// (a restarted controller, resuming) plans its route, so that the mission is judged on the
    /// route being sailed and not on one the vessel may have left (judged on the old one, a
    /// resumed vessel could be far enough from its next goal to count as vanished). Missions
    /// with goals of their own keep them.
    pub fn replan_from_here(&mut self) -> Result<(), ReplanError> {
        let Some(mission) = &self.mission else {
            return Err(ReplanError::NoMission);
        };
        if mission.goals.is_some() {
            return Ok(());
        }
        let (id, destination) = (mission.id, mission.destination);
        let p = self.position();
        // From a shore cell of the raster the controller plans from the water beside it; the
        // route from the hull itself is refused as starting on land.
        let origin = vnplv_controller::way_out::way_out(&self.scene.grid, p).unwrap_or(p);
        self.scene
            .planner
            .route(origin, destination, &mut self.route)
            .map_err(|e| ReplanError::NoRoute {
                id,
                why: e.to_string(),
            })?;
        let goals: Vec<[f32; 2]> = self.route.waypoints().iter().skip(1).copied().collect();
        if goals.is_empty() {
            return Ok(());
        }
        self.goals = goals;
        self.goal = 0;
        self.episode_steps = 0;
        self.prev_goal_dist = dist(p, self.goals[0]);
        self.episode_start_dist = self.prev_goal_dist;
        Ok(())
    }

    fn build_world(&mut self, mission: &Mission) {
        let mut w = PhysicsWorld {
            gravity: Vector::ZERO,
            ..Default::default()
        };
        w.integration_parameters.dt = self.cfg.dt();
        if let Some(shape) = &self.scene.land {
            let land = w.insert_body(RigidBodyBuilder::fixed());
            let collider = ColliderBuilder::new(shape.clone()).collision_groups(
                InteractionGroups::new(LAND, PROBE, InteractionTestMode::And),
            );
            w.insert_collider(collider, Some(land));
        }
        let first = self.goals[0];
        let heading = (first[1] - mission.origin[1]).atan2(first[0] - mission.origin[0]);
        let r = self.cfg.vessel_radius_m;
        // A disc of water displacing its own area at 1 t/m²: a 10 m hull is ~314 t.
        let mass = std::f32::consts::PI * r * r * 1000.0;
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(mission.origin[0], mission.origin[1]))
            .rotation(heading)
            .ccd_enabled(true)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                mass,
                0.5 * mass * r * r,
            ));
        let vessel = w.insert_body(body);
        let hull = ColliderBuilder::ball(r)
            .density(0.0)
            .collision_groups(InteractionGroups::new(
                HULL,
                OBSTACLE,
                InteractionTestMode::And,
            ));
        let probe = ColliderBuilder::ball(self.cfg.land_probe_radius_m)
            .density(0.0)
            .collision_groups(InteractionGroups::new(
                PROBE,
                LAND,
                InteractionTestMode::And,
            ));
        self.hull = w.insert_collider(hull, Some(vessel));
        self.probe = w.insert_collider(probe, Some(vessel));
        self.vessel = vessel;
        self.obstacles.clear();
        self.world = w;
    }

    /// Adds kinematic bodies for new traffic slots and moves every body to its vessel.
    fn place_obstacles(&mut self, teleport: bool) {
        while self.obstacles.len() < self.traffic.vessels.len() {
            let v = self.traffic.vessels[self.obstacles.len()];
            let body = self.world.insert_body(
                RigidBodyBuilder::kinematic_position_based().translation(finite_or_far(v.position)),
            );
            let collider = ColliderBuilder::ball(v.radius).collision_groups(
                InteractionGroups::new(OBSTACLE, HULL, InteractionTestMode::And),
            );
            let c = self.world.insert_collider(collider, Some(body));
            self.obstacles.push((body, c));
        }
        for (v, (b, c)) in self.traffic.vessels.iter().zip(&self.obstacles) {
            let p = finite_or_far(v.position);
            if let Some(body) = self.world.bodies.get_mut(*b) {
                if teleport || !v.active {
                    body.set_translation(p, true);
                }
                body.set_next_kinematic_translation(p);
            }
            if let Some(col) = self.world.colliders.get_mut(*c) {
                col.set_enabled(v.active);
            }
        }
    }

    /// The route from `from` through the remaining goals.
    fn route_ahead(&self, from: [f32; 2]) -> Vec<[f32; 2]> {
        std::iter::once(from)
            .chain(
                self.goals[self.goal.min(self.goals.len())..]
                    .iter()
                    .copied(),
            )
            .collect()
    }

    /// Runs one decision: the vessel sails `order` (`None` is all-stop) for `decision_s`.
    pub fn step(&mut self, order: Option<Action>) -> Result<StepResult, StepError> {
        if self.mission.is_none() {
            return Err(StepError::NoMission);
        }
        if let Some(e) = self.end {
            return Err(StepError::Ended(e));
        }
        let last_goal = self.goals.len() - 1;
        let target_r =
            (self.cfg.target_radius_deg * f64::from(self.scene.metres_per_degree)) as f32;
        let goal_at_start = self.goals[self.goal];
        let here = self.position();
        let route_ahead = self.route_ahead(here);
        let ctx = TrafficContext {
            grid: &self.scene.grid,
            route_ahead: &route_ahead,
            vessel: here,
        };
        self.traffic
            .decide(&self.source, &self.cfg.traffic, ctx, &mut self.rng);
        let dt = self.cfg.dt();
        let mut outcome = Outcome::Normal;
        let mut end = None;
        for _ in 0..self.cfg.substeps.max(1) {
            self.time_s += f64::from(dt);
            self.traffic.advance(&self.source, self.time_s, dt);
            self.place_obstacles(false);
            self.drive(order);
            self.world.step();
            let p = self.position();
            self.track.push(p);
            // rapier finds contacts at the start of a step, before it moves the bodies: the
            // contacts read here are of the positions before it, and a hit was told one
            // physics step late (in 47 of 420 collisions the hulls overlapped at the end of
            // a decision told Normal, its −5 put on the next action). So the new positions
            // are tested too.
            if self.touching(self.hull) || self.overlaps_traffic(p) {
                (outcome, end) = (Outcome::HitObstacle, Some(EpisodeEnd::HitObstacle));
                break;
            }
            if self.touching(self.probe)
                || self.probe_on_land(p)
                || self.scene.grid.cell_at(p[0], p[1]).is_none()
            {
                (outcome, end) = (Outcome::HitLand, Some(EpisodeEnd::HitLand));
                break;
            }
            // The destination ends the mission even with intermediary goals left: a pilot
            // that planned again from where the vessel was (a restarted controller, resuming)
            // may follow a route that passes one of this plan's goals by.
            if self.goal < last_goal && dist(p, self.goals[last_goal]) <= target_r {
                self.goal = last_goal;
            }
            while dist(p, self.goals[self.goal]) <= target_r {
                outcome = Outcome::Arrive;
                self.episode_steps = 0;
                if self.goal == last_goal {
                    end = Some(EpisodeEnd::Arrived);
                    break;
                }
                self.goal += 1;
                self.episode_start_dist = dist(p, self.goals[self.goal]);
            }
            if end.is_some() {
                break;
            }
        }
        self.tick += 1;
        let p = self.position();
        let goal_dist = dist(p, self.goals[self.goal]);
        // The paper's threshold is twice its farthest new goal; a planner's leg can be longer
        // than that, so the threshold is also at least twice the leg's own start distance.
        let vanish_m = ((self.cfg.vanish_deg * f64::from(self.scene.metres_per_degree)) as f32)
            .max(2.0 * self.episode_start_dist);
        if end.is_none() && goal_dist > vanish_m {
            (outcome, end) = (Outcome::Vanish, Some(EpisodeEnd::Vanished));
        }
        if outcome == Outcome::Normal {
            self.episode_steps += 1;
            if self.episode_steps >= self.step_limit() {
                end = Some(EpisodeEnd::StepLimit);
            }
        }
        let observation = self.observe();
        let m = self.scene.metres_per_degree;
        let gained = (dist(here, goal_at_start) - dist(p, goal_at_start)) / m;
        let obstacle_now = nearest(&observation);
        let closed = match (self.prev_obstacle_dist, obstacle_now) {
            (Some(a), Some(b)) => (a - b) / m,
            _ => 0.0,
        };
        let r = reward(&self.cfg.reward, outcome, gained, closed);
        self.prev_goal_dist = goal_dist;
        self.prev_obstacle_dist = obstacle_now;
        if self.record_obstacles {
            self.obstacle_track
                .push(self.traffic.vessels.iter().map(|v| v.position).collect());
        }
        self.end = end;
        Ok(StepResult {
            observation,
            outcome,
            reward: r,
            end,
            goal_index: self.goal,
        })
    }

    /// Decisions allowed toward the current goal: the configured limit (the paper's 100), or,
    /// for a planner's leg too long to sail in it (an open-water leg of a coarse table), twice
    /// the decisions its start distance takes at cruise speed, as the vanish distance is
    /// twice it. Only a mission that reached the configured limit sails differently.
    fn step_limit(&self) -> u32 {
        let per_decision = self.cfg.cruise_mps * self.cfg.decision_s;
        let needed = if per_decision > 0.0 {
            2.0 * self.episode_start_dist / per_decision
        } else {
            0.0
        };
        // A float-to-int `as` saturates, and NaN gives 0: the configured limit stands.
        self.cfg.max_steps_per_episode.max(needed.ceil() as u32)
    }

    fn drive(&mut self, order: Option<Action>) {
        let Some(body) = self.world.bodies.get_mut(self.vessel) else {
            return;
        };
        let v = body.linvel();
        let mprops = body.mass_properties().local_mprops;
        let state = HullState {
            heading: body.rotation().angle(),
            velocity: [v.x, v.y],
            turn_rate: body.angvel(),
            mass: mprops.mass(),
            inertia: mprops.principal_inertia(),
        };
        let (f, t) = control(&self.cfg, order, state);
        body.reset_forces(true);
        body.reset_torques(true);
        body.add_force(Vector::new(f[0], f[1]), true);
        body.add_torque(t, true);
    }

    /// Whether our hull at `p` overlaps an active vessel where it now is.
    fn overlaps_traffic(&self, p: [f32; 2]) -> bool {
        let r = self.cfg.vessel_radius_m;
        self.traffic
            .vessels
            .iter()
            .any(|v| v.active && dist(p, v.position) < r + v.radius)
    }

    /// Whether the land probe at `p` touches the land shape.
    fn probe_on_land(&self, p: [f32; 2]) -> bool {
        let Some(land) = &self.scene.land else {
            return false;
        };
        let probe = Ball::new(self.cfg.land_probe_radius_m);
        rapier2d::parry::query::intersection_test(
            &Pose::IDENTITY,
            &**land,
            &Pose::translation(p[0], p[1]),
            &probe,
        )
        .is_ok_and(|i| i.intersecting)
    }

    fn touching(&self, c: ColliderHandle) -> bool {
        self.world
            .narrow_phase
            .contact_pairs_with(c)
            .any(|p| p.has_any_active_contact())
    }

    /// The vessel's position, metres.
    pub fn position(&self) -> [f32; 2] {
        self.world
            .bodies
            .get(self.vessel)
            .map_or([f32::NAN; 2], |b| {
                let t = b.translation();
                [t.x, t.y]
            })
    }

    /// The observation of the current state.
    pub fn observe(&self) -> Observation {
        let (position, velocity, heading) =
            self.world
                .bodies
                .get(self.vessel)
                .map_or(([f32::NAN; 2], [0.0; 2], 0.0), |b| {
                    let (t, v) = (b.translation(), b.linvel());
                    ([t.x, t.y], [v.x, v.y], b.rotation().angle())
                });
        let mut contacts = [Contact::default(); MAX_CONTACTS];
        let n = sense(
            position,
            &self.traffic.vessels,
            self.cfg.sensor_range_m,
            self.cfg.max_contacts,
            &mut contacts,
        );
        let (mission, origin, destination) = self
            .mission
            .as_ref()
            .map_or((0, [0.0; 2], [0.0; 2]), |m| (m.id, m.origin, m.destination));
        Observation {
            tick: self.tick,
            mission,
            contact_count: n as u32,
            position,
            velocity,
            heading,
            flags: 0,
            origin,
            destination,
            contacts,
        }
    }

    /// The intermediary goals of the plan, metres; the last is the destination.
    pub fn goals(&self) -> &[[f32; 2]] {
        &self.goals
    }

    /// The goal steered for now.
    pub fn goal_index(&self) -> usize {
        self.goal
    }

    /// How the plan ended, if it has.
    pub fn end(&self) -> Option<EpisodeEnd> {
        self.end
    }

    /// Decisions taken in this mission.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The vessel's position after every physics step, from the origin.
    pub fn track(&self) -> &[[f32; 2]] {
        &self.track
    }

    /// Every other vessel's position after every decision (when recording).
    pub fn obstacle_track(&self) -> &[Vec<[f32; 2]>] {
        &self.obstacle_track
    }

    /// The other vessels now.
    pub fn traffic(&self) -> &Traffic {
        &self.traffic
    }
}

fn nearest(obs: &Observation) -> Option<f32> {
    obs.contacts()
        .first()
        .map(|c| dist(c.position, obs.position))
}

/// Idle traffic slots park far outside any map, with their colliders off.
fn finite_or_far(p: [f32; 2]) -> Vector {
    if p[0].is_finite() && p[1].is_finite() {
        Vector::new(p[0], p[1])
    } else {
        Vector::new(1.0e7, 1.0e7)
    }
}
