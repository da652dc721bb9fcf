//! Where the controller step's time goes, and which steps make its tail: the step timed whole
//! (as `vnplv bench controller` does), then its stages timed again on the same observation.
//! `cargo run --release -p vnplv-tools --example step_breakdown -- [POLICY.onnx] [STEPS]`

use std::time::Instant;

use vnplv_controller::action_choice::choose_safe;
use vnplv_controller::interfaces::{LandGrid, RoutePlanner, WaypointTable};
use vnplv_controller::policy::load_policy;
use vnplv_controller::synthetic_walk::{WalkConfig, synthetic_missions};
use vnplv_controller::{Controller, ControllerConfig, QEngine, ViewBits, build_view_bits};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .map_or("data/halifax/policies/vnplv.onnx", |s| s.as_str());
    let steps: usize = args.get(1).map_or(Ok(100_000), |s| s.parse())?;
    let policy = load_policy(path)?;
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/halifax");
    let map = std::fs::read(data.join("map.bin"))?;
    let table = std::fs::read(data.join("waypoints.bin"))?;
    let grid = LandGrid::from_bytes(&map)?;
    let planner = RoutePlanner::new(WaypointTable::from_bytes(&table)?, grid)?;
    let missions = synthetic_missions(&planner, steps, &WalkConfig::default());
    let config = ControllerConfig::for_map(&grid);
    let mut ctl = Controller::<_>::new(planner, policy.static_engine()?, config)?;
    let mut engine = policy.static_engine()?;
    let layout = policy.family().view_layout().unwrap_or_default();
    let mut view = ViewBits::empty(layout);
    let mut rows: Vec<[u64; 5]> = Vec::with_capacity(steps);
    'all: for m in &missions {
        let _ = ctl.start_mission(m.origin, m.destination);
        for obs in &m.observations {
            if rows.len() == steps {
                break 'all;
            }
            let before = ctl.plan().waypoints().to_vec();
            let t = Instant::now();
            let cmd = ctl.step(obs);
            let step = t.elapsed().as_nanos() as u64;
            let replanned = u64::from(ctl.plan().waypoints() != before.as_slice());
            let t = Instant::now();
            let _ = build_view_bits(&grid, obs, cmd.goal, layout, &mut view);
            let view_ns = t.elapsed().as_nanos() as u64;
            let mut q = [0.0f32; 8];
            let t = Instant::now();
            let _ = engine.q_values_of_view(&view, &mut q);
            let q_ns = t.elapsed().as_nanos() as u64;
            let shield = config.traffic_shield;
            let t = Instant::now();
            let _ = choose_safe(
                &q,
                &grid,
                obs.position,
                config.decision_m,
                shield.as_ref().map(|s| (s, obs)),
            );
            let choose_ns = t.elapsed().as_nanos() as u64;
            rows.push([step, replanned, view_ns, q_ns, choose_ns]);
        }
    }
    let pct = |mut v: Vec<u64>| {
        if v.is_empty() {
            return "none".to_string();
        }
        v.sort_unstable();
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        format!("p50 {} p99 {} max {}", at(0.5), at(0.99), at(1.0))
    };
    let col = |i: usize| rows.iter().map(|r| r[i]).collect::<Vec<_>>();
    let replans = rows.iter().filter(|r| r[1] == 1).count();
    println!("steps {}  replanned or advanced {}", rows.len(), replans);
    println!("step           {}", pct(col(0)));
    println!(
        "step, no plan change {}",
        pct(rows.iter().filter(|r| r[1] == 0).map(|r| r[0]).collect())
    );
    println!(
        "step, plan changed   {}",
        pct(rows.iter().filter(|r| r[1] == 1).map(|r| r[0]).collect())
    );
    println!("view           {}", pct(col(2)));
    println!("q (kernel)     {}", pct(col(3)));
    println!("choose_safe    {}", pct(col(4)));
    // The same view again and again is the same work every time: its tail is what the machine
    // alone adds.
    let mut q = [0.0f32; 8];
    let same: Vec<u64> = (0..rows.len())
        .map(|_| {
            let t = Instant::now();
            let _ = engine.q_values_of_view(&view, &mut q);
            t.elapsed().as_nanos() as u64
        })
        .collect();
    println!("q, one view    {}", pct(same));
    Ok(())
}
