//! `vnplv node sim|controller|pong` (hidden): one process of the loop, started by `vnplv run`,
//! `soak` and `bench ipc`, calling the same library entry points as `vnplv-sim` and
//! `vnplv-controller`.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Result, anyhow};
use clap::{Args, Subcommand};
use vnplv_controller::interfaces::{Command, ControllerStatus};
use vnplv_link::{
    ControllerExit, ControllerLink, ControllerNodeOptions, MAX_MS, RunId, SimLostPolicy,
    clean_dead_nodes, parse_millis, run_controller_node,
};
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::ipc::{LoopMode, PolicyPilot, SimNodeOptions, SimRunRequest, run_sim_process};
use vnplv_simulator::mission::parse_missions_per_bin;
use vnplv_simulator::policy::{Greedy, RandomPolicy};
use vnplv_simulator::scene::MapData;
use vnplv_tools::controller_policy::{ControllerPolicy, load_policy_file};
use vnplv_tools::cpu_pin::pin_current_thread;
use vnplv_tools::eval_cmd::{ObstacleMode, traffic_source};

/// Exit status of a controller that lost its simulator with `--on-sim-lost exit`.
pub const SIM_LOST_EXIT: u8 = 3;

/// One process of the loop.
#[derive(Debug, Subcommand)]
pub enum NodeCommand {
    /// The simulator process.
    Sim(SimArgs),
    /// The controller process.
    Controller(ControllerArgs),
    /// A bare echo of observations as commands, for `vnplv bench ipc`.
    Pong(PongArgs),
}

/// Lockstep or real time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Each tick waits for its command (identical to `vnplv eval`).
    Lockstep,
    /// A tick every --period-ms; a late command is a deadline miss.
    Realtime,
}

/// The simulator process.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// The run (services vnplv/RUN/...).
    #[arg(long, value_name = "RUN")]
    pub run_id: RunId,
    /// Map folder.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    pub map: PathBuf,
    /// Missions per distance bin.
    #[arg(long, default_value_t = 3, value_name = "N", value_parser = parse_missions_per_bin)]
    pub missions_per_bin: usize,
    /// Sail this many missions in all, cycling through those drawn (a soak).
    #[arg(long, value_name = "N")]
    pub total_missions: Option<usize>,
    /// Stop at the first mission boundary after this many seconds (a timed soak).
    #[arg(long, value_name = "S")]
    pub max_seconds: Option<f64>,
    /// Seed of missions and traffic.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Other vessels.
    #[arg(long, value_enum, default_value_t = ObstacleMode::Moving)]
    pub obstacles: ObstacleMode,
    /// The paper's data folder, for --obstacles paper [default: ../shared/data/paper-halifax].
    #[arg(long, value_name = "DIR")]
    pub paper_data: Option<PathBuf>,
    /// AIS CSV for --obstacles ais.
    #[arg(long, value_name = "FILE")]
    pub ais: Option<PathBuf>,
    /// Lockstep or real time.
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    /// Real-time period, milliseconds.
    #[arg(long, default_value_t = LoopMode::DEFAULT_PERIOD_MS, value_name = "MS", value_parser = parse_millis)]
    pub period_ms: u64,
    /// Lockstep: wait for a tick's command before sending it again, milliseconds.
    #[arg(long, default_value_t = 200, value_name = "MS", value_parser = parse_millis)]
    pub lockstep_timeout_ms: u64,
    /// Controller heartbeat silence after which it is lost, milliseconds.
    #[arg(long, default_value_t = 500, value_name = "MS", value_parser = parse_millis)]
    pub controller_timeout_ms: u64,
    /// How long to wait for a controller (first, or back after a loss), seconds.
    #[arg(long, default_value_t = 30, value_name = "S", value_parser = clap::value_parser!(u64).range(1..=MAX_MS / 1000))]
    pub controller_wait_s: u64,
    #[command(flatten)]
    pub waiting: vnplv_link::WaitingArgs,
    /// Keep other vessels' tracks (for pictures).
    #[arg(long)]
    pub record_obstacles: bool,
    /// Keep no trajectory, only counts (a soak: memory stays flat).
    #[arg(long)]
    pub counts_only: bool,
    /// Each mission's destination as its only goal, with the direct step limit (how a VVN
    /// policy, which has no planner, is judged).
    #[arg(long)]
    pub direct: bool,
    /// Write the record (report, statistics, events, trajectories) here as JSON.
    #[arg(long, value_name = "FILE")]
    pub record: PathBuf,
    /// Print `progress DONE TOTAL` lines on stdout.
    #[arg(long)]
    pub progress_lines: bool,
    /// Run on this CPU only (`vnplv run --cpus` passes it).
    #[arg(long, value_name = "CPU")]
    pub cpu: Option<usize>,
}

/// The controller process.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// The run (services vnplv/RUN/...).
    #[arg(long, value_name = "RUN")]
    pub run_id: RunId,
    /// Map folder.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    pub map: PathBuf,
    /// greedy, random, or a policy file (policy.onnx).
    #[arg(long, default_value = "greedy")]
    pub policy: String,
    /// Seed of the random policy.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The traffic shield of greedy and controller policies (as `vnplv eval --shield`).
    #[arg(long, value_enum, default_value_t = vnplv_tools::eval_cmd::Switch::On)]
    pub shield: vnplv_tools::eval_cmd::Switch,
    /// When the simulator falls silent.
    #[arg(long, value_enum, default_value_t = SimLostPolicy::Wait)]
    pub on_sim_lost: SimLostPolicy,
    /// Simulator heartbeat silence after which it is lost, milliseconds.
    #[arg(long, default_value_t = 500, value_name = "MS", value_parser = parse_millis)]
    pub sim_timeout_ms: u64,
    /// How long to wait for a first simulator before reporting it lost, milliseconds.
    #[arg(long, default_value_t = 30_000, value_name = "MS", value_parser = parse_millis)]
    pub startup_timeout_ms: u64,
    #[command(flatten)]
    pub waiting: vnplv_link::WaitingArgs,
    /// Run on this CPU only (`vnplv run --cpus` passes it).
    #[arg(long, value_name = "CPU")]
    pub cpu: Option<usize>,
}

/// The bare echo.
#[derive(Debug, Args)]
pub struct PongArgs {
    /// The run (services vnplv/RUN/...).
    #[arg(long, value_name = "RUN")]
    pub run_id: RunId,
    #[command(flatten)]
    pub waiting: vnplv_link::WaitingArgs,
    /// Exit after this long, seconds.
    #[arg(long, default_value_t = 60)]
    pub seconds: u64,
    /// Run on this CPU only (`vnplv run --cpus` passes it).
    #[arg(long, value_name = "CPU")]
    pub cpu: Option<usize>,
}

/// Runs one node; the process's exit status.
pub fn node(cmd: NodeCommand) -> Result<u8> {
    let cpu = match &cmd {
        NodeCommand::Sim(a) => a.cpu,
        NodeCommand::Controller(a) => a.cpu,
        NodeCommand::Pong(a) => a.cpu,
    };
    vnplv_tools::child::die_with_parent()?;
    // Before the node opens anything, so every thread it starts stays on the CPU too.
    if let Some(cpu) = cpu {
        pin_current_thread(cpu)?;
    }
    match cmd {
        NodeCommand::Sim(a) => sim(a).map(|()| 0),
        NodeCommand::Controller(a) => controller(a),
        NodeCommand::Pong(a) => pong(a).map(|()| 0),
    }
}

fn sim(a: SimArgs) -> Result<()> {
    let data = MapData::load(&a.map)?;
    let scene = data.scene()?;
    let cfg = SimConfig::default();
    let source = traffic_source(
        a.obstacles,
        a.paper_data.as_deref(),
        a.ais.as_deref(),
        &scene,
        &cfg,
    )?;
    let req = SimRunRequest {
        cfg,
        source,
        missions_per_bin: a.missions_per_bin,
        seed: a.seed,
        total_missions: a.total_missions,
        keep_missions: !a.counts_only,
        record_obstacles: a.record_obstacles,
        direct: a.direct,
    };
    let mode = match a.mode {
        ModeArg::Lockstep => LoopMode::Lockstep,
        ModeArg::Realtime => LoopMode::Realtime {
            period: Duration::from_millis(a.period_ms),
        },
    };
    let opts = SimNodeOptions {
        waiting: a.waiting.waiting(),
        lockstep_timeout: Duration::from_millis(a.lockstep_timeout_ms),
        controller_timeout: Duration::from_millis(a.controller_timeout_ms),
        controller_wait: Duration::from_secs(a.controller_wait_s),
        max_duration: a
            .max_seconds
            .map(Duration::try_from_secs_f64)
            .transpose()
            .map_err(|e| anyhow::anyhow!("--max-seconds: {e}"))?,
        ..SimNodeOptions::new(a.run_id, mode)
    };
    let progress_lines = a.progress_lines;
    let (record, ended_early) = run_sim_process(
        &scene,
        &req,
        &opts,
        &mut |done, total| {
            if progress_lines {
                let mut out = std::io::stdout().lock();
                let _ = writeln!(out, "progress {done} {total}");
                let _ = out.flush();
            }
        },
        &mut |e| {
            eprintln!(
                "vnplv-sim: {}",
                serde_json::to_string(e).unwrap_or_default()
            )
        },
    )?;
    let text = serde_json::to_string(&record)?;
    vnplv_tools::atomic_file::write_atomically(&a.record, text.as_bytes())?;
    match ended_early {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}

fn controller(a: ControllerArgs) -> Result<u8> {
    let data = MapData::load(&a.map)?;
    let scene = data.scene()?;
    let cfg = SimConfig::default();
    let shield = (a.shield == vnplv_tools::eval_cmd::Switch::On).then(|| cfg.traffic_shield());
    let opts = ControllerNodeOptions {
        waiting: a.waiting.waiting(),
        sim_timeout: Duration::from_millis(a.sim_timeout_ms),
        startup_timeout: Some(Duration::from_millis(a.startup_timeout_ms)),
        on_sim_lost: a.on_sim_lost,
        ..ControllerNodeOptions::new(a.run_id)
    };
    let mut log = |e: &str| eprintln!("vnplv-controller: {e}");
    let step_m = cfg.cruise_mps * cfg.decision_s;
    let target_m = (cfg.target_radius_deg * f64::from(scene.metres_per_degree)) as f32;
    let (exit, _) = match a.policy.as_str() {
        "greedy" => {
            let mut p = PolicyPilot::new(Greedy::new(&scene, step_m, target_m).with_shield(shield));
            run_controller_node(&opts, &mut p, &mut log)?
        }
        "random" => {
            let mut p = PolicyPilot::new(RandomPolicy::new(a.seed));
            run_controller_node(&opts, &mut p, &mut log)?
        }
        file => {
            let path = PathBuf::from(file);
            let policy = load_policy_file(&path)?;
            let engine = policy
                .static_engine()
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
            let mut p = ControllerPolicy::new(scene.planner, engine, shield)
                .map_err(|e| anyhow!("controller: {e}"))?;
            run_controller_node(&opts, &mut p, &mut log)?
        }
    };
    Ok(match exit {
        ControllerExit::SimLost => SIM_LOST_EXIT,
        ControllerExit::Finished | ControllerExit::Stopped => 0,
    })
}

/// Answers every observation at once with an all-stop of its tick: iceoryx2 and nothing else.
fn pong(a: PongArgs) -> Result<()> {
    clean_dead_nodes();
    let link = ControllerLink::open(&a.run_id, a.waiting.waiting())?;
    let until = std::time::Instant::now() + Duration::from_secs(a.seconds);
    while std::time::Instant::now() < until && !link.stop_requested() {
        link.wait(Duration::from_millis(50))?;
        while let Some(obs) = link.receive_observation()? {
            let c = Command::all_stop(obs.tick, obs.mission, ControllerStatus::Ok);
            link.send_command(&c, Default::default())?;
            link.wake_peer()?;
        }
    }
    Ok(())
}
