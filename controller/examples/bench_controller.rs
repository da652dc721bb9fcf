//! `cargo run --release -p vnplv-controller --features std --example bench_controller -- [POLICY.onnx] [STEPS]`
//!
//! Runs [`bench_controller`] on the Halifax map and prints its JSON line; without a policy it
//! benchmarks a random-weight network of the default VNPLV family.

use vnplv_controller::alloc_count::CountingAllocator;
use vnplv_controller::bench::bench_controller;
use vnplv_controller::interfaces::{LandGrid, RoutePlanner, WaypointTable};
use vnplv_controller::network::Family;
use vnplv_controller::onnx_writer::{random_tensors, write_onnx};
use vnplv_controller::policy::{Policy, load_policy};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let policy = match args.first().filter(|a| *a != "-") {
        Some(path) => load_policy(path)?,
        None => Policy::from_onnx(write_onnx(
            Family::VNPLV_V1,
            &random_tensors(Family::VNPLV_V1, 1),
        )?)?,
    };
    let steps = args.get(1).map_or(Ok(100_000), |s| s.parse())?;
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/halifax");
    let map = std::fs::read(data.join("map.bin"))?;
    let table = std::fs::read(data.join("waypoints.bin"))?;
    let planner = RoutePlanner::new(
        WaypointTable::from_bytes(&table)?,
        LandGrid::from_bytes(&map)?,
    )?;
    let report = bench_controller(planner, &policy, steps, 1)?;
    println!("{}", report.to_json());
    Ok(())
}
