//! `vnplv-sim`: the simulator as an iceoryx2 process, the other half of `vnplv-controller`'s
//! closed loop.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Parser;
use vnplv_link::{RunId, parse_millis};
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::ipc::{LoopMode, SimNodeOptions, SimRunRequest, run_sim_process};
use vnplv_simulator::mission::parse_missions_per_bin;
use vnplv_simulator::scene::MapData;
use vnplv_simulator::traffic::TrafficSource;

/// The simulator as an iceoryx2 process: sails missions drawn per distance bin (as `vnplv
/// eval` draws them) with the commands of the run's controller process, in lockstep or in real
/// time, and prints the evaluation report with the loop's statistics.
#[derive(Debug, Parser)]
#[command(name = "vnplv-sim", version, about, long_about = None)]
struct Cli {
    /// The run to open (services vnplv/RUN/...).
    #[arg(long, value_name = "RUN")]
    run_id: RunId,
    /// Map folder holding map.bin, waypoints.bin and land.geojson.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    map: PathBuf,
    /// Missions per distance bin.
    #[arg(long, default_value_t = 2, value_name = "N", value_parser = parse_missions_per_bin)]
    missions_per_bin: usize,
    /// Seed of the missions and the traffic.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Other vessels: none, or random vessels near the route (moving).
    #[arg(long, value_enum, default_value = "none")]
    obstacles: Obstacles,
    /// lockstep: each tick waits for its command; realtime: a tick every --period-ms.
    #[arg(long, value_enum, default_value = "lockstep")]
    mode: Mode,
    /// Real-time period, milliseconds (1 to an hour), for --mode realtime [default: 20].
    #[arg(long, value_name = "MS", value_parser = parse_millis)]
    period_ms: Option<u64>,
    /// Lockstep: how long a tick waits for its command before it is sent again, milliseconds
    /// (1 to an hour).
    #[arg(long, default_value_t = 200, value_name = "MS", value_parser = parse_millis)]
    lockstep_timeout_ms: u64,
    /// Controller heartbeat silence after which it is lost, milliseconds (1 to an hour).
    #[arg(long, default_value_t = 500, value_name = "MS", value_parser = parse_millis)]
    controller_timeout_ms: u64,
    /// Each mission's destination as its only goal, with the direct step limit: how `vnplv
    /// eval` and `vnplv run` judge a VVN policy, which has no planner.
    #[arg(long)]
    direct: bool,
    #[command(flatten)]
    waiting: vnplv_link::WaitingArgs,
    /// Write the whole record (report, loop statistics, events, trajectories) to this JSON file.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Obstacles {
    None,
    Moving,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Mode {
    Lockstep,
    Realtime,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vnplv-sim: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    if let Some(path) = &cli.record {
        // Checked before the missions, whose report a bad path lost after them.
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty());
        if folder.is_some_and(|f| !f.is_dir()) || path.is_dir() {
            anyhow::bail!(
                "--record {}: not a file that can be written",
                path.display()
            );
        }
    }
    let data = MapData::load(&cli.map)?;
    let scene = data.scene()?;
    let req = SimRunRequest {
        cfg: SimConfig::default(),
        source: match cli.obstacles {
            Obstacles::None => TrafficSource::None,
            Obstacles::Moving => TrafficSource::Random,
        },
        missions_per_bin: cli.missions_per_bin,
        seed: cli.seed,
        total_missions: None,
        keep_missions: cli.record.is_some(),
        record_obstacles: false,
        direct: cli.direct,
    };
    let mode = match cli.mode {
        Mode::Lockstep if cli.period_ms.is_some() => {
            anyhow::bail!("--period-ms is only read with --mode realtime")
        }
        Mode::Lockstep => LoopMode::Lockstep,
        Mode::Realtime => LoopMode::Realtime {
            period: Duration::from_millis(cli.period_ms.unwrap_or(LoopMode::DEFAULT_PERIOD_MS)),
        },
    };
    let opts = SimNodeOptions {
        waiting: cli.waiting.waiting(),
        lockstep_timeout: Duration::from_millis(cli.lockstep_timeout_ms),
        controller_timeout: Duration::from_millis(cli.controller_timeout_ms),
        ..SimNodeOptions::new(cli.run_id, mode)
    };
    let (record, ended_early) = run_sim_process(
        &scene,
        &req,
        &opts,
        &mut |done, total| eprintln!("vnplv-sim: mission {done}/{total}"),
        &mut |e| {
            eprintln!(
                "vnplv-sim: {}",
                serde_json::to_string(e).unwrap_or_default()
            )
        },
    )?;
    println!(
        "{}",
        serde_json::json!({ "report": record.report, "ipc": record.ipc })
    );
    if let Some(path) = &cli.record {
        let text = serde_json::to_string(&record)?;
        std::fs::write(path, text).with_context(|| path.display().to_string())?;
    }
    match ended_early {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
