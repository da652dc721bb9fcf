//! Simulator throughput: decisions per second on one core, the measure `vnplv bench sim` prints.

use std::time::Instant;

use serde::Serialize;

use crate::config::SimConfig;
use crate::env::{Env, ResetError};
use crate::eval::mission_seed;
use crate::mission::{BINS_DEG, sample_missions};
use crate::policy::{Greedy, Policy};
use crate::scene::Scene;
use crate::traffic::TrafficSource;

/// What `vnplv bench sim --json` prints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimBench {
    /// Decisions per second, one thread.
    pub decisions_per_s: f64,
    /// Physics steps per second, one thread (those run: a decision that ends its mission runs
    /// fewer than `substeps`).
    pub physics_steps_per_s: f64,
    /// Decisions timed.
    pub decisions: u64,
    /// Other vessels sailing.
    pub obstacles: usize,
    /// Physics steps per decision.
    pub substeps: u32,
}

/// Sails greedy missions of every bin among `obstacles` random vessels on this thread until
/// `decisions` decisions are done, resetting as missions end; the policy's own time is
/// excluded.
pub fn bench_sim(
    scene: &Scene<'_>,
    obstacles: usize,
    decisions: u64,
    seed: u64,
) -> Result<SimBench, ResetError> {
    let mut cfg = SimConfig::default();
    cfg.traffic.count = obstacles;
    let (missions, _) = sample_missions(scene, &BINS_DEG, 4, seed);
    let step = cfg.cruise_mps * cfg.decision_s;
    let target = (cfg.target_radius_deg * f64::from(scene.metres_per_degree)) as f32;
    let mut policy = Greedy::new(scene, step, target);
    let mut env = Env::new(scene, cfg, TrafficSource::Random);
    let mut done = 0u64;
    let mut physics = 0u64;
    let mut busy = std::time::Duration::ZERO;
    for (k, m) in missions.iter().cycle().enumerate() {
        if done >= decisions || missions.is_empty() {
            break;
        }
        let mut obs = env.reset(m, mission_seed(seed, k as u32))?;
        policy.begin(m, &obs);
        loop {
            let order = policy.act(&obs);
            let before = env.track().len();
            let t = Instant::now();
            let Ok(r) = env.step(order) else { break };
            busy += t.elapsed();
            done += 1;
            // A decision that ends the mission stops at the physics step that ended it.
            physics += (env.track().len() - before) as u64;
            obs = r.observation;
            if r.end.is_some() || done >= decisions {
                break;
            }
        }
    }
    let s = busy.as_secs_f64().max(1e-9);
    Ok(SimBench {
        decisions_per_s: done as f64 / s,
        physics_steps_per_s: physics as f64 / s,
        decisions: done,
        obstacles,
        substeps: cfg.substeps,
    })
}
