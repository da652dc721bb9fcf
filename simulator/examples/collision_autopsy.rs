//! Why the shielded greedy follower still meets other vessels: for every collision, how long
//! the vessel it met had been in sight, whether it had turned, and what clearance the shield
//! saw at the last decisions; then the RATD per bin. The shield's turn settings can be varied:
//! `cargo run --release -p vnplv-simulator --example collision_autopsy -- [per_bin] [seed]
//! [turn_lookahead_s] [turn_horizon_s] [margin_m]`.

use std::collections::BTreeMap;

use rayon::prelude::*;
use vnplv_controller::traffic_shield::TrafficShield;
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::env::Env;
use vnplv_simulator::eval::mission_seed;
use vnplv_simulator::interfaces::{Action, EpisodeEnd, Observation};
use vnplv_simulator::mission::{BINS_DEG, Mission, sample_missions};
use vnplv_simulator::policy::{Greedy, Policy};
use vnplv_simulator::scene::{MapData, Scene};
use vnplv_simulator::traffic::TrafficSource;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize| args.get(i).and_then(|s| s.parse::<f32>().ok());
    let per_bin = arg(1).map_or(100, |v| v as usize);
    let seed = arg(2).map_or(1, |v| v as u64);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/halifax");
    let data = MapData::load(&dir).expect("map");
    let scene = data.scene().expect("scene");
    let cfg = SimConfig::default();
    let mut shield = cfg.traffic_shield();
    shield.turn_lookahead_s = arg(3).unwrap_or(shield.turn_lookahead_s);
    shield.turn_horizon_s = arg(4).unwrap_or(shield.turn_horizon_s);
    shield.margin_m = arg(5).unwrap_or(shield.margin_m);
    eprintln!("{shield:?}");
    let (missions, _) = sample_missions(&scene, &BINS_DEG, per_bin, seed);
    let ends: Vec<(EpisodeEnd, Option<String>)> = missions
        .par_iter()
        .map_init(
            || Env::new(&scene, cfg, TrafficSource::Random),
            |env, m| autopsy(env, &scene, &cfg, &shield, m, seed),
        )
        .collect();
    println!(
        "bin mission tick seen_ticks first_dist_m turned turned_last last_clear best_clear \
         clear_moves earlier(clear/n)"
    );
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for (end, line) in &ends {
        *counts.entry(format!("{end:?}")).or_default() += 1;
        if let Some(l) = line {
            println!("{l}");
        }
    }
    println!("{counts:?}");
    for bin in BINS_DEG {
        let of_bin: Vec<_> = missions
            .iter()
            .zip(&ends)
            .filter(|(m, _)| m.bin_deg == bin)
            .collect();
        let arrived = of_bin
            .iter()
            .filter(|(_, e)| e.0 == EpisodeEnd::Arrived)
            .count();
        print!("{bin}: {arrived}/{}  ", of_bin.len());
    }
    println!();
}

/// Sails `m` with the shielded greedy follower; for a collision, the line describing it.
fn autopsy(
    env: &mut Env<'_>,
    scene: &Scene<'_>,
    cfg: &SimConfig,
    shield: &TrafficShield,
    m: &Mission,
    seed: u64,
) -> (EpisodeEnd, Option<String>) {
    let step_m = cfg.cruise_mps * cfg.decision_s;
    let target_m = (cfg.target_radius_deg * f64::from(scene.metres_per_degree)) as f32;
    let mut greedy = Greedy::new(scene, step_m, target_m).with_shield(Some(*shield));
    let mut obs = env.reset(m, mission_seed(seed, m.id)).expect("reset");
    greedy.begin(m, &obs);
    let mut history: Vec<(Observation, Option<Action>)> = Vec::new();
    let end = loop {
        let a = greedy.act(&obs);
        history.push((obs, a));
        let Ok(r) = env.step(a) else {
            break env.end().unwrap_or(EpisodeEnd::StepLimit);
        };
        obs = r.observation;
        if let Some(e) = r.end {
            break e;
        }
    };
    if end != EpisodeEnd::HitObstacle {
        return (end, None);
    }
    let here = env.position();
    let dist = |p: [f32; 2]| (p[0] - here[0]).hypot(p[1] - here[1]);
    let Some(hit) = env
        .traffic()
        .vessels
        .iter()
        .filter(|v| v.active)
        .min_by(|a, b| dist(a.position).total_cmp(&dist(b.position)))
    else {
        return (end, None);
    };
    let sightings: Vec<([f32; 2], f32)> = history
        .iter()
        .filter_map(|(o, _)| {
            o.contacts().iter().find(|c| c.id == hit.id).map(|c| {
                let d = (c.position[0] - o.position[0]).hypot(c.position[1] - o.position[1]);
                (c.velocity, d)
            })
        })
        .collect();
    let changed = |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).abs() + (a[1] - b[1]).abs() > 0.1;
    let turned_last = sightings.last().is_some_and(|s| changed(s.0, hit.velocity));
    let turned = turned_last || sightings.windows(2).any(|w| changed(w[0].0, w[1].0));
    let judge = |o: &Observation, a: Option<Action>| {
        let turning = shield.may_turn(&scene.grid, o);
        let chosen = a.map_or(f32::NAN, |a| shield.clearance(o, a, &turning));
        let best = Action::ALL
            .iter()
            .map(|&a| shield.clearance(o, a, &turning))
            .fold(f32::NEG_INFINITY, f32::max);
        let clear = Action::ALL
            .iter()
            .filter(|&&a| shield.is_clear(o, a, &turning))
            .count();
        (chosen, best, clear)
    };
    let Some(&(last_obs, last_a)) = history.last() else {
        return (end, None);
    };
    let (last_clear, best, clear_moves) = judge(&last_obs, last_a);
    let earlier: Vec<String> = history
        .iter()
        .rev()
        .skip(1)
        .take(3)
        .map(|(o, a)| {
            let (c, _, n) = judge(o, *a);
            format!("{c:.0}/{n}")
        })
        .collect();
    let line = format!(
        "{:.2} {} {} {} {:.0} {} {} {:.1} {:.1} {} {:?}",
        m.bin_deg,
        m.id,
        history.len(),
        sightings.len(),
        sightings.first().map_or(f32::NAN, |s| s.1),
        turned,
        turned_last,
        last_clear,
        best,
        clear_moves,
        earlier
    );
    (end, Some(line))
}
