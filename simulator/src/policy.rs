//! Who decides: the policy trait every evaluated agent implements, and the two references —
//! `greedy`, the classical planner-follower, and `random`.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use vnplv_interfaces::{Action, Observation, RouteBuffers};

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
}

/// Follows the planner's route, waypoint by waypoint, with the compass move that ends nearest
/// the next waypoint among those whose move stays in water. It does not see other vessels: it
/// is the classical reference the learnt policies must beat.
pub struct Greedy<'s> {
    scene: &'s Scene<'s>,
    route: Box<RouteBuffers<ROUTE_CAPACITY>>,
    waypoints: Vec<[f32; 2]>,
    next: usize,
    step_m: f32,
    target_m: f32,
    margin_m: f32,
}

impl<'s> Greedy<'s> {
    /// A greedy follower on `scene`; `step_m` is the length of one decision's move (for the
    /// land check) and `target_m` the radius at which a waypoint counts as reached. It prefers
    /// moves with a corridor of half a cell of water either side ahead of the hull — it settles
    /// onto a new heading with a few metres of drift — then a quarter cell, and takes a bare
    /// straight move only when no move has any room.
    pub fn new(scene: &'s Scene<'s>, step_m: f32, target_m: f32) -> Self {
        let margin_m = 0.5 * scene.grid.cell_m();
        Self {
            scene,
            route: Box::new(RouteBuffers::new()),
            waypoints: Vec::new(),
            next: 0,
            step_m,
            target_m,
            margin_m,
        }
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
        let p = obs.position;
        while self.next + 1 < self.waypoints.len()
            && dist(p, self.waypoints[self.next]) <= self.target_m
        {
            self.next += 1;
        }
        let goal = *self.waypoints.get(self.next)?;
        let grid = &self.scene.grid;
        let on_land = grid.is_land(p[0], p[1]);
        let best = |margin: f32| {
            Action::ALL
                .iter()
                .filter_map(|&a| {
                    let (ux, uy) = a.unit();
                    let q = [p[0] + ux * self.step_m, p[1] + uy * self.step_m];
                    // The room is judged ahead of the hull, not around where it already is: a
                    // vessel hugging a wall may always sail away from it.
                    let ahead = [p[0] + ux * margin, p[1] + uy * margin];
                    // A hull already in a cell the raster counts as land (its edge grazes the
                    // buffer) may leave it: the move is checked from the next cell on.
                    let c = grid.cell_m();
                    let from = if on_land {
                        [p[0] + ux * c, p[1] + uy * c]
                    } else {
                        p
                    };
                    let safe = grid.segment_is_water((from[0], from[1]), (q[0], q[1]))
                        && grid.corridor_is_water((ahead[0], ahead[1]), (q[0], q[1]), margin);
                    safe.then(|| (dist(q, goal), a))
                })
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, a)| a)
        };
        // As much room to drift as the water gives: half a cell, a quarter, or none.
        best(self.margin_m)
            .or_else(|| best(0.5 * self.margin_m))
            .or_else(|| best(0.0))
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
