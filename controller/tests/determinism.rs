//! The same observations give byte-identical commands, run after run.

mod common;

use vnplv_controller::interfaces::{Command, Observation};
use vnplv_controller::network::Family;
use vnplv_controller::synthetic_walk::{WalkConfig, synthetic_missions};
use vnplv_controller::{Controller, ControllerConfig};

fn bytes(c: &Command) -> Vec<u8> {
    let mut b = Vec::with_capacity(32);
    b.extend_from_slice(&c.tick.to_le_bytes());
    b.extend_from_slice(&c.mission.to_le_bytes());
    b.extend_from_slice(&[c.action, c.status, c.flags, c.reserved]);
    for v in [c.goal[0], c.goal[1], c.q] {
        b.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    b.extend_from_slice(&c.reserved2.to_le_bytes());
    b
}

fn run(family: Family, obs: &[Observation]) -> Vec<u8> {
    let planner = common::halifax();
    let engine = common::random_policy(family, 8).static_engine().unwrap();
    let mut c =
        Controller::<_>::new(planner, engine, ControllerConfig::for_map(planner.grid())).unwrap();
    obs.iter().flat_map(|o| bytes(&c.step(o))).collect()
}

#[test]
fn two_runs_give_identical_bytes() {
    let planner = common::halifax();
    let missions = synthetic_missions(
        &planner,
        5_000,
        &WalkConfig {
            seed: 2,
            ..WalkConfig::default()
        },
    );
    let mut obs: Vec<Observation> = missions
        .iter()
        .flat_map(|m| m.observations.iter().copied())
        .collect();
    // Some faults in the stream, so the stop paths are replayed too.
    obs[100].position[0] = f32::NAN;
    obs[200].tick = obs[199].tick;
    for family in [Family::VNPLV_V1, Family::Vvn] {
        let (a, b) = (run(family, &obs), run(family, &obs));
        assert_eq!(a.len(), obs.len() * 32);
        assert!(a == b, "{family:?}: runs differ");
        let moves = a.chunks(32).filter(|c| c[12] != 0xFF).count();
        assert!(moves > obs.len() / 2, "{family:?}: only {moves} moves");
    }
}

#[test]
fn a_walk_with_nowhere_to_go_ends_instead_of_looping() {
    // On a map of land alone the search for water never ended; such a map no longer makes a
    // planner (its table's nodes lie on land), which is the walk's only way to a map. Nor did
    // a walk whose steps do not move.
    use vnplv_controller::interfaces::{LandGrid, RoutePlanner, RouteSetupError, WaypointTable};
    let land = common::map(40, 40, |_, _| true);
    let table = common::one_node_table(&land, [10.0, 10.0]);
    let grid = LandGrid::from_bytes(&land).unwrap();
    let table = WaypointTable::from_bytes(&table).unwrap();
    assert_eq!(
        RoutePlanner::new(table, grid).unwrap_err(),
        RouteSetupError::NodeOnLand { node: 0 }
    );
    for step_m in [0.0, -1.0, f32::NAN] {
        let cfg = WalkConfig {
            step_m,
            ..WalkConfig::default()
        };
        assert!(synthetic_missions(&common::halifax(), 100, &cfg).is_empty());
    }
}
