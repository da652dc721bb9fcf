//! `vnplv-controller`: the onboard controller as an iceoryx2 process, the other half of
//! `vnplv-sim`'s closed loop.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use vnplv_controller::interfaces::{LandGrid, RoutePlanner, WaypointTable};
use vnplv_controller::{Controller, ControllerConfig};
use vnplv_link::{
    ControllerExit, ControllerNodeOptions, RunId, SimLostPolicy, parse_millis, run_controller_node,
};

/// The onboard controller as an iceoryx2 process: answers each observation of the run's
/// simulator with a command, sends heartbeats, reports `sim_lost` when the simulator falls
/// silent. Exit status 0 when the simulator finished or on SIGINT/SIGTERM, 3 when the
/// simulator was lost with `--on-sim-lost exit`, 1 on error.
#[derive(Debug, Parser)]
#[command(name = "vnplv-controller", version, about, long_about = None)]
struct Cli {
    /// The run to join (services vnplv/RUN/...).
    #[arg(long, value_name = "RUN")]
    run_id: RunId,
    /// Map folder holding map.bin and waypoints.bin.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    map: PathBuf,
    /// Policy file (policy.onnx), run by the fixed-size kernel.
    #[arg(long, value_name = "FILE")]
    policy: PathBuf,
    /// When the simulator falls silent: keep waiting for it, or exit with status 3. A
    /// simulator that says it is stopping (its missions sailed, or Ctrl-C) ends the controller
    /// with status 0 either way: it is done, not lost.
    #[arg(long, value_enum, default_value_t = SimLostPolicy::Wait)]
    on_sim_lost: SimLostPolicy,
    /// Heartbeat interval, milliseconds (1 to an hour).
    #[arg(long, default_value_t = 10, value_name = "MS", value_parser = parse_millis)]
    heartbeat_ms: u64,
    /// Silence after which the simulator is lost, milliseconds (1 to an hour).
    #[arg(long, default_value_t = 500, value_name = "MS", value_parser = parse_millis)]
    sim_timeout_ms: u64,
    /// How long to wait for a first simulator before reporting it lost, milliseconds (1 to
    /// an hour).
    #[arg(long, default_value_t = 30_000, value_name = "MS", value_parser = parse_millis)]
    startup_timeout_ms: u64,
    #[command(flatten)]
    waiting: vnplv_link::WaitingArgs,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(ControllerExit::SimLost) => ExitCode::from(3),
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vnplv-controller: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ControllerExit> {
    let read = |name: &str| {
        let p = cli.map.join(name);
        std::fs::read(&p).with_context(|| p.display().to_string())
    };
    let (map, table) = (read("map.bin")?, read("waypoints.bin")?);
    let grid = LandGrid::from_bytes(&map).map_err(|e| anyhow!("map.bin: {e}"))?;
    let table = WaypointTable::from_bytes(&table).map_err(|e| anyhow!("waypoints.bin: {e}"))?;
    let planner = RoutePlanner::new(table, grid).map_err(|e| anyhow!("{e}"))?;
    let policy = vnplv_controller::load_policy(&cli.policy)?;
    let engine = policy.static_engine()?;
    let mut controller: Controller<'_, _> =
        Controller::new(planner, engine, ControllerConfig::for_map(&grid))
            .map_err(|e| anyhow!("controller: {e}"))?;
    let opts = ControllerNodeOptions {
        waiting: cli.waiting.waiting(),
        heartbeat: Duration::from_millis(cli.heartbeat_ms),
        sim_timeout: Duration::from_millis(cli.sim_timeout_ms),
        startup_timeout: Some(Duration::from_millis(cli.startup_timeout_ms)),
        on_sim_lost: cli.on_sim_lost,
        ..ControllerNodeOptions::new(cli.run_id)
    };
    let (exit, stats) = run_controller_node(&opts, &mut controller, &mut |e| {
        eprintln!("vnplv-controller: {e}")
    })?;
    eprintln!(
        "vnplv-controller: {exit:?}: {} commands, {} observations rejected, {} other messages rejected, simulator lost {} times",
        stats.commands, stats.rejected_observations, stats.rejected_other, stats.sim_lost
    );
    Ok(exit)
}
