//! Realistic observations without a simulator: a vessel walking planner routes with traffic.
//!
//! For benchmarks and tests that need what the controller sees at sea (views near the shore,
//! contacts crossing, missions one after another) but must not depend on the simulator crate.
//! Deterministic for a seed.

use std::vec::Vec;

use crate::interfaces::{Contact, MAX_CONTACTS, Observation, RouteBuffers, RoutePlanner};
use crate::onnx_writer::unit;
use crate::rolling_plan::ROUTE_CAPACITY;

/// How the walk is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkConfig {
    /// Seed of the stream.
    pub seed: u64,
    /// Metres the vessel moves per observation.
    pub step_m: f32,
    /// Contacts around the vessel (≤ [`MAX_CONTACTS`]).
    pub contacts: usize,
    /// Shortest route length of a mission, metres.
    pub min_route_m: f32,
}

impl Default for WalkConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            step_m: 94.0,
            contacts: 6,
            min_route_m: 2_000.0,
        }
    }
}

/// One mission of the walk: where it goes and what the vessel sees on the way.
#[derive(Debug, Clone)]
pub struct Mission {
    /// Start, metres.
    pub origin: [f32; 2],
    /// End, metres.
    pub destination: [f32; 2],
    /// One observation per decision, ticks increasing across missions.
    pub observations: Vec<Observation>,
}

/// Missions whose observations add up to at least `count`; fewer (none at all) where the
/// map has too little routable water or `cfg.step_m` is not a positive length.
pub fn synthetic_missions(
    planner: &RoutePlanner<'_>,
    count: usize,
    cfg: &WalkConfig,
) -> Vec<Mission> {
    let grid = planner.grid();
    let o = grid.header().origin;
    let (w, h) = (
        grid.width() as f32 * grid.cell_m(),
        grid.height() as f32 * grid.cell_m(),
    );
    let mut rng = cfg.seed;
    let mut rand = move || unit(&mut rng) as f32;
    let mut buf = RouteBuffers::<ROUTE_CAPACITY>::new();
    let mut missions = Vec::new();
    let (mut total, mut tick, mut attempts) = (0usize, 1u64, 0u32);
    // A step that does not move would never leave its first leg.
    if !(cfg.step_m.is_finite() && cfg.step_m > 0.0) {
        return missions;
    }
    // Bounded: a map of land alone has no water to find.
    let water = |rand: &mut dyn FnMut() -> f32| {
        (0..WATER_TRIES).find_map(|_| {
            let p = [o[0] + rand() * w, o[1] + rand() * h];
            (!grid.is_land(p[0], p[1])).then_some(p)
        })
    };
    while total < count && attempts < 100_000 {
        attempts += 1;
        let (Some(a), Some(b)) = (water(&mut rand), water(&mut rand)) else {
            break;
        };
        let Ok(summary) = planner.route(a, b, &mut buf) else {
            continue;
        };
        if summary.length_m < cfg.min_route_m {
            continue;
        }
        let route = buf.waypoints().to_vec();
        let mission = missions.len() as u32 + 1;
        let mut contacts: Vec<(Contact, u32)> = Vec::new();
        let mut obs = Vec::new();
        let (mut leg, mut along) = (0usize, 0.0f32);
        let mut pos = a;
        while leg + 1 < route.len() {
            let (p, q) = (route[leg], route[leg + 1]);
            let len = libm::hypotf(q[0] - p[0], q[1] - p[1]);
            if along > len {
                along -= len;
                leg += 1;
                continue;
            }
            let t = if len > 0.0 { along / len } else { 1.0 };
            let exact = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
            // Some cross-track error, as a real vessel has; never onto land.
            let jittered = [
                exact[0] + (rand() - 0.5) * 40.0,
                exact[1] + (rand() - 0.5) * 40.0,
            ];
            let next = if grid.is_land(jittered[0], jittered[1]) {
                exact
            } else {
                jittered
            };
            let velocity = [(next[0] - pos[0]) / 20.0, (next[1] - pos[1]) / 20.0];
            pos = next;
            step_contacts(
                &mut contacts,
                pos,
                cfg.contacts.min(MAX_CONTACTS),
                &mut rand,
            );
            obs.push(observation(tick, mission, pos, velocity, a, b, &contacts));
            tick += 1;
            along += cfg.step_m;
        }
        total += obs.len();
        missions.push(Mission {
            origin: a,
            destination: b,
            observations: obs,
        });
    }
    missions
}

/// Random points tried for one in water before the map is taken to have none.
const WATER_TRIES: usize = 100_000;

/// Moves the contacts one decision (20 s) and replaces those that left the neighbourhood.
fn step_contacts(
    contacts: &mut Vec<(Contact, u32)>,
    vessel: [f32; 2],
    n: usize,
    rand: &mut impl FnMut() -> f32,
) {
    for (c, _) in contacts.iter_mut() {
        c.position[0] += c.velocity[0] * 20.0;
        c.position[1] += c.velocity[1] * 20.0;
    }
    contacts.retain(|(c, _)| {
        libm::hypotf(c.position[0] - vessel[0], c.position[1] - vessel[1]) < 800.0
    });
    while contacts.len() < n {
        let (bearing, range) = (rand() * core::f32::consts::TAU, 150.0 + rand() * 550.0);
        let (course, speed) = (rand() * core::f32::consts::TAU, 1.0 + rand() * 5.0);
        let id = rand().to_bits();
        contacts.push((
            Contact {
                position: [
                    vessel[0] + range * bearing.cos(),
                    vessel[1] + range * bearing.sin(),
                ],
                velocity: [speed * course.cos(), speed * course.sin()],
                radius: 8.0 + rand() * 25.0,
                id,
            },
            id,
        ));
    }
}

fn observation(
    tick: u64,
    mission: u32,
    position: [f32; 2],
    velocity: [f32; 2],
    origin: [f32; 2],
    destination: [f32; 2],
    contacts: &[(Contact, u32)],
) -> Observation {
    let mut sorted: Vec<Contact> = contacts.iter().map(|(c, _)| *c).collect();
    let d = |c: &Contact| libm::hypotf(c.position[0] - position[0], c.position[1] - position[1]);
    sorted.sort_by(|a, b| d(a).total_cmp(&d(b)));
    let mut obs = Observation {
        tick,
        mission,
        contact_count: sorted.len().min(MAX_CONTACTS) as u32,
        position,
        velocity,
        heading: libm::atan2f(velocity[1], velocity[0]),
        flags: 0,
        origin,
        destination,
        contacts: [Contact::default(); MAX_CONTACTS],
    };
    for (slot, c) in obs.contacts.iter_mut().zip(&sorted) {
        *slot = *c;
    }
    obs
}
