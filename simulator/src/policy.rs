//! Who decides: the policy trait every evaluated agent implements, and the two references —
//! `greedy`, the classical planner-follower, and `random`.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use vnplv_interfaces::{Action, Observation, RouteBuffers};

use vnplv_controller::action_choice::choose_safe;
use vnplv_controller::traffic_shield::TrafficShield;

use crate::env::ROUTE_CAPACITY;
use crate::mission::Mission;
use crate::scene::Scene;
use crate::traffic::dist;

/// An agent that turns observations into orders.
pub trait Policy {
    /// A new mission starts; `first` is its first observation.
    fn begin(&mut self, mission: &Mission, first: &Observation);
    /// The order for `obs`: a compass move, or `None` for all-stop.
    fn act(&mut self, obs: &Observation) -> Option<Action>;

    /// Whether the last order was the traffic shield's, not the policy's own first choice
    /// among land-safe moves (`vnplv eval`'s `shield_overrides`). A policy without a shield
    /// never says so.
    fn shield_overrode(&self) -> bool {
        false
    }
}

/// Follows the planner's route, waypoint by waypoint, with the compass move that ends nearest
/// the next waypoint among those the controller's safety mask allows — and, with a
/// [`TrafficShield`], among those that keep clear of other vessels. It is the classical
/// reference the learnt policies must beat.
pub struct Greedy<'s> {
    scene: &'s Scene<'s>,
    route: Box<RouteBuffers<ROUTE_CAPACITY>>,
    waypoints: Vec<[f32; 2]>,
    next: usize,
    step_m: f32,
    target_m: f32,
    shield: Option<TrafficShield>,
    overrode: bool,
}

impl<'s> Greedy<'s> {
    /// A greedy follower on `scene`; `step_m` is the length of one decision's move (for the
    /// land check) and `target_m` the radius at which a waypoint counts as reached.
    pub fn new(scene: &'s Scene<'s>, step_m: f32, target_m: f32) -> Self {
        Self {
            scene,
            route: Box::new(RouteBuffers::new()),
            waypoints: Vec::new(),
            next: 0,
            step_m,
            target_m,
            shield: None,
            overrode: false,
        }
    }

    /// The same follower, keeping clear of other vessels with `shield` (the controller's).
    pub fn with_shield(mut self, shield: Option<TrafficShield>) -> Self {
        self.shield = shield;
        self
    }
}

impl Policy for Greedy<'_> {
    fn begin(&mut self, mission: &Mission, _first: &Observation) {
        self.waypoints =
            match &mission.goals {
                Some(g) => g.clone(),
                None => match self.scene.planner.route(
                    mission.origin,
                    mission.destination,
                    &mut self.route,
                ) {
                    Ok(_) => self.route.waypoints()[1..].to_vec(),
                    Err(_) => vec![mission.destination],
                },
            };
        self.next = 0;
    }

    fn act(&mut self, obs: &Observation) -> Option<Action> {
        self.overrode = false;
        let p = obs.position;
        while self.next + 1 < self.waypoints.len()
            && dist(p, self.waypoints[self.next]) <= self.target_m
        {
            self.next += 1;
        }
        let goal = *self.waypoints.get(self.next)?;
        // The controller's own safety mask and shield: the reference plays by the agents'
        // rules. Nearest the waypoint is the highest "value"; ties go to the lowest index.
        let q = Action::ALL.map(|a| {
            let (ux, uy) = a.unit();
            -dist([p[0] + ux * self.step_m, p[1] + uy * self.step_m], goal)
        });
        let grid = &self.scene.grid;
        let traffic = self.shield.as_ref().map(|s| (s, obs));
        let chosen = choose_safe(&q, grid, p, self.step_m, traffic).map(|c| c.action);
        if traffic.is_some() {
            self.overrode = chosen != choose_safe(&q, grid, p, self.step_m, None).map(|c| c.action);
        }
        chosen
    }

    fn shield_overrode(&self) -> bool {
        self.overrode
    }
}

/// Uniformly random moves, seeded per mission.
pub struct RandomPolicy {
    seed: u64,
    rng: Pcg64Mcg,
}

impl RandomPolicy {
    /// A random policy whose moves in mission `m` come from `seed` and `m`'s number.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            rng: Pcg64Mcg::seed_from_u64(seed),
        }
    }
}

impl Policy for RandomPolicy {
    fn begin(&mut self, mission: &Mission, _first: &Observation) {
        self.rng = Pcg64Mcg::seed_from_u64(
            self.seed ^ u64::from(mission.id).wrapping_mul(0xA24B_AED4_963E_E407),
        );
    }

    fn act(&mut self, _obs: &Observation) -> Option<Action> {
        Action::ALL
            .get(self.rng.random_range(0..Action::COUNT))
            .copied()
    }
}
