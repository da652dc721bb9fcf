//! The step allocates nothing: 100,000 steps on Halifax, missions changing, contacts moving.

mod common;

use vnplv_controller::alloc_count::{CountingAllocator, is_installed, thread_allocations};
use vnplv_controller::interfaces::{ControllerStatus, Observation};
use vnplv_controller::network::Family;
use vnplv_controller::synthetic_walk::{WalkConfig, synthetic_missions};
use vnplv_controller::{Controller, ControllerConfig};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn no_allocation_in_100k_steps() {
    assert!(is_installed());
    let planner = common::halifax();
    let missions = synthetic_missions(
        &planner,
        101_000,
        &WalkConfig {
            seed: 9,
            ..WalkConfig::default()
        },
    );
    let obs: Vec<Observation> = missions
        .iter()
        .flat_map(|m| m.observations.iter().copied())
        .collect();
    assert!(obs.len() >= 101_000);
    let engine = common::random_policy(Family::VNPLV_V1, 4)
        .static_engine()
        .unwrap();
    let mut c =
        Controller::<_>::new(planner, engine, ControllerConfig::for_map(planner.grid())).unwrap();
    let (warm, timed) = obs.split_at(1_000);
    for o in warm {
        c.step(o);
    }
    let mut ok = 0usize;
    let before = thread_allocations();
    for o in timed {
        // Missions change inside the step here (no start_mission), so route queries count too.
        ok += usize::from(c.step(o).status == ControllerStatus::Ok as u8);
    }
    let allocations = thread_allocations() - before;
    assert_eq!(
        allocations,
        0,
        "{allocations} allocations in {} steps",
        timed.len()
    );
    assert!(ok > timed.len() * 9 / 10, "only {ok} steps steered");
}
