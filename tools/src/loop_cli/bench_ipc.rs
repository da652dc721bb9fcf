//! `vnplv bench ipc`: a bare iceoryx2 ping-pong of the loop's own payloads, then the real
//! loop (simulator and controller processes, the controller's compute taken out), in the same
//! run, on the same machine.

use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;
use vnplv_controller::interfaces::Observation;
use vnplv_controller::ipc::{Latencies, LatencySummary, RunId, SimLink, Waiting, clean_dead_nodes};
use vnplv_tools::child::NodeChild;

use super::node::ModeArg;
use super::run::{LoopSpec, RunArgs, node_args};

/// `vnplv bench ipc`.
#[derive(Debug, Args)]
pub struct BenchIpcArgs {
    /// Round trips of the bare ping-pong.
    #[arg(long, default_value_t = 20_000)]
    pub round_trips: usize,
    /// Microseconds from one bare round trip's start to the next's. 0 sends each ping as soon
    /// as its pong is back; the loop's ticks are ~100 µs apart (the simulator's physics), so
    /// a paced ping-pong meets the machine's interrupts as often as the loop does.
    #[arg(long, default_value_t = 0, value_name = "US")]
    pub pace_us: u64,
    /// Missions per bin of the real loop (greedy, no traffic, lockstep).
    #[arg(long, default_value_t = 2, value_name = "N")]
    pub missions_per_bin: usize,
    /// Map folder.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    pub map: std::path::PathBuf,
    /// Spin instead of blocking on wake-ups, on both sides of both measures.
    #[arg(long)]
    pub busy_poll: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The result.
#[derive(Debug, Serialize)]
pub struct BenchIpc {
    /// Bare ping-pong round trips, ns.
    pub bare_rtt_ns: LatencySummary,
    /// The loop's round trips less the controller's compute, ns.
    pub loop_rtt_ns: LatencySummary,
    /// loop p99 / bare p99.
    pub ratio_p99: f64,
    /// Busy polling or blocking.
    pub busy_poll: bool,
    /// The bare ping-pong's pacing, µs (0: back to back).
    pub pace_us: u64,
}

fn bare(
    round_trips: usize,
    pace: Duration,
    waiting: Waiting,
    busy: bool,
) -> Result<LatencySummary> {
    clean_dead_nodes();
    let run = RunId::fresh();
    let exe = std::env::current_exe()?;
    let mut args = vec![
        "node".into(),
        "pong".into(),
        "--run-id".into(),
        run.to_string(),
    ];
    if busy {
        args.push("--busy-poll".into());
    }
    let _pong = NodeChild::spawn("the pong process", &exe, &args, false, None)?;
    let link = SimLink::open(&run, waiting)?;
    let mut lat = Latencies::default();
    let started = Instant::now();
    let mut obs = Observation::default();
    let warm_up = 200;
    let mut i = 0usize;
    while i < round_trips + warm_up {
        if started.elapsed() > Duration::from_secs(30) {
            bail!("the pong process did not answer within 30 s");
        }
        obs.tick = i as u64;
        // The clock starts before the send, as the loop's does: the wake-up call is part of
        // the round trip.
        let sent = Instant::now();
        link.send_observation(&obs)?;
        link.wake_peer()?;
        let mut answered = false;
        while sent.elapsed() < Duration::from_millis(100) && !answered {
            link.wait(Duration::from_millis(100))?;
            while let Some((c, _)) = link.receive_command()? {
                answered |= c.tick == obs.tick;
            }
        }
        if answered {
            if i >= warm_up {
                lat.record(sent.elapsed().as_nanos() as u64);
            }
            i += 1;
            let next = sent + pace;
            if busy {
                while Instant::now() < next {
                    std::hint::spin_loop();
                }
            } else {
                std::thread::sleep(next.saturating_duration_since(Instant::now()));
            }
        }
    }
    Ok(lat.summary())
}

/// Runs the benchmark.
pub fn bench_ipc(a: BenchIpcArgs) -> Result<BenchIpc> {
    let waiting = if a.busy_poll {
        Waiting::BusyPoll
    } else {
        Waiting::Blocking
    };
    eprintln!("bare ping-pong: {} round trips", a.round_trips);
    let bare_rtt_ns = bare(
        a.round_trips,
        Duration::from_micros(a.pace_us),
        waiting,
        a.busy_poll,
    )?;
    let run_args = RunArgs {
        map: a.map.clone(),
        policy: Some("greedy".into()),
        missions_per_bin: a.missions_per_bin,
        seed: 1,
        obstacles: vnplv_tools::eval_cmd::ObstacleMode::None,
        paper_data: "../shared/data/paper-halifax".into(),
        ais: None,
        mode: ModeArg::Lockstep,
        period_ms: 20,
        shield: vnplv_tools::eval_cmd::Switch::On,
        run_id: None,
        json: false,
        png: None,
    };
    let (mut sim_args, mut controller_args) = node_args(&run_args, "greedy");
    if a.busy_poll {
        sim_args.push("--busy-poll".into());
        controller_args.push("--busy-poll".into());
    }
    let spec = LoopSpec::new(RunId::fresh(), sim_args, controller_args)?;
    let dir = spec.dir.clone();
    eprintln!(
        "the loop: greedy, {} missions per bin, lockstep",
        a.missions_per_bin
    );
    let record = spec.start()?.finish(&dir, &mut |_, _| {})?;
    let _ = std::fs::remove_dir_all(&dir);
    let loop_rtt_ns = record.ipc.rtt_ns;
    Ok(BenchIpc {
        bare_rtt_ns,
        loop_rtt_ns,
        ratio_p99: loop_rtt_ns.p99 as f64 / bare_rtt_ns.p99.max(1) as f64,
        busy_poll: a.busy_poll,
        pace_us: a.pace_us,
    })
}
