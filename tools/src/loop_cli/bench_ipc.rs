//! `vnplv bench ipc`: a bare iceoryx2 ping-pong of the loop's own payloads, the real loop
//! (simulator and controller processes, the controller's compute taken out), and the ping-pong
//! again spaced like the loop's ticks, in the same run, on the same machine, beside the
//! machine's own hiccups.

use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;
use vnplv_controller::interfaces::Observation;
use vnplv_link::{Latencies, LatencySummary, RunId, SimLink, Waiting, clean_dead_nodes};
use vnplv_simulator::mission::parse_missions_per_bin;
use vnplv_tools::child::NodeChild;
use vnplv_tools::cpu_pin::{NodeCpus, pin_current_thread};
use vnplv_tools::hiccups::{self, Hiccups};

use super::node::ModeArg;
use super::run::{LoopSpec, RunArgs, check, node_args};

/// `vnplv bench ipc`.
#[derive(Debug, Args)]
pub struct BenchIpcArgs {
    /// Round trips of each bare ping-pong.
    #[arg(long, default_value_t = 20_000)]
    pub round_trips: usize,
    /// Microseconds from one round trip's start to the next's in the paced ping-pong [default:
    /// the loop's own mean tick interval]. Spaced like the loop's ticks, the paced ping-pong
    /// meets the machine's hiccups as often per round trip as the loop does; back to back, a
    /// long hiccup spoils one round trip, not the several ticks it would overlap.
    #[arg(long, value_name = "US")]
    pub pace_us: Option<u64>,
    /// Missions per bin of the real loop (greedy, no traffic, lockstep).
    #[arg(long, default_value_t = 2, value_name = "N", value_parser = parse_missions_per_bin)]
    pub missions_per_bin: usize,
    /// Map folder.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    pub map: std::path::PathBuf,
    #[command(flatten)]
    pub waiting: vnplv_link::WaitingArgs,
    /// Milliseconds to measure the machine's hiccups for, one spinning thread per CPU, before
    /// the round trips (0: not measured).
    #[arg(long, default_value_t = 500, value_name = "MS")]
    pub hiccup_ms: u64,
    /// Run the two sides on these CPUs: `A` both on A, `A,B` the simulator (and the ping) on A,
    /// the controller (and the pong) on B, as `vnplv run --cpus`.
    #[arg(long, value_name = "A[,B]")]
    pub cpus: Option<NodeCpus>,
    /// Services of the loop under this prefix, as `vnplv run --run-id` [default: a fresh one].
    /// The ping-pongs always take fresh ones.
    #[arg(long, value_name = "RUN")]
    pub run_id: Option<RunId>,
    /// How long the loop's simulator waits for a controller before it gives up, seconds.
    #[arg(long, default_value_t = 30, value_name = "S")]
    pub controller_wait_s: u64,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The result.
#[derive(Debug, Serialize)]
pub struct BenchIpc {
    /// Bare ping-pong round trips, back to back, ns.
    pub bare_rtt_ns: LatencySummary,
    /// The loop's round trips less the controller's compute, ns.
    pub loop_rtt_ns: LatencySummary,
    /// loop p99 / bare p99.
    pub ratio_p99: f64,
    /// Bare ping-pong round trips spaced `pace_ns` apart, measured right after the loop, ns.
    pub paced_bare_rtt_ns: LatencySummary,
    /// loop p99 / paced bare p99.
    pub ratio_p99_paced: f64,
    /// The paced ping-pong's spacing, ns.
    pub pace_ns: u64,
    /// The loop's mean tick interval (its physics, the controller, the round trip), ns.
    pub loop_tick_ns: u64,
    /// Busy polling or blocking.
    pub busy_poll: bool,
    /// The simulator's and the controller's CPUs, if pinned.
    pub cpus: Option<[usize; 2]>,
    /// The machine's hiccups, measured just before (`None` with `--hiccup-ms 0`).
    pub machine: Option<Hiccups>,
}

fn bare(
    round_trips: usize,
    pace: Duration,
    waiting: Waiting,
    busy: bool,
    pong_cpu: Option<usize>,
) -> Result<LatencySummary> {
    clean_dead_nodes();
    let run = RunId::fresh();
    let exe = std::env::current_exe()?;
    let warm_up = 200;
    // The pong outlives the pacing by a minute (and is killed on drop if it is still there).
    let paced_s = pace.as_secs_f64() * (round_trips + warm_up) as f64;
    let mut args = vec![
        "node".into(),
        "pong".into(),
        "--run-id".into(),
        run.to_string(),
        "--seconds".into(),
        (paced_s.ceil() as u64 + 60).to_string(),
    ];
    if busy {
        args.push("--busy-poll".into());
    }
    if let Some(cpu) = pong_cpu {
        args.extend(["--cpu".into(), cpu.to_string()]);
    }
    let mut pong = NodeChild::spawn("the pong process", &exe, &args, false, None)?;
    let link = SimLink::open(&run, waiting)?;
    let mut lat = Latencies::default();
    let mut last_answer = Instant::now();
    let mut obs = Observation::default();
    let mut i = 0usize;
    while i < round_trips + warm_up {
        if last_answer.elapsed() > Duration::from_secs(30) {
            bail!("the pong process did not answer for 30 s");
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
        if !answered && let Some(status) = pong.wait_for(Duration::ZERO)? {
            bail!("the pong process exited ({status})");
        }
        if answered {
            last_answer = Instant::now();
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

fn ratio(num: &LatencySummary, den: &LatencySummary) -> f64 {
    num.p99 as f64 / den.p99.max(1) as f64
}

/// The most round trips a ping-pong may be asked for.
const MAX_ROUND_TRIPS: usize = 10_000_000;
/// The longest hiccup measure, ms.
const MAX_HICCUP_MS: u64 = 60_000;
/// The longest paced ping-pong, µs.
const MAX_PACED_US: u64 = 3_600_000_000;

/// Runs the benchmark: the machine's hiccups, the back-to-back ping-pong, the loop, then the
/// ping-pong paced like the loop.
pub fn bench_ipc(a: BenchIpcArgs) -> Result<BenchIpc> {
    let waiting = a.waiting.waiting();
    if !(1..=MAX_ROUND_TRIPS).contains(&a.round_trips) {
        bail!("--round-trips must be 1..={MAX_ROUND_TRIPS}");
    }
    if a.hiccup_ms > MAX_HICCUP_MS {
        bail!("--hiccup-ms must be at most {MAX_HICCUP_MS} (a minute)");
    }
    // A paced ping-pong of many slow round trips sat silent for half an hour.
    if let Some(us) = a.pace_us
        && us.saturating_mul(a.round_trips as u64) > MAX_PACED_US
    {
        bail!(
            "--pace-us {us} × --round-trips {} is more than an hour of ping-pong",
            a.round_trips
        );
    }
    let run_args = RunArgs {
        map: a.map.clone(),
        policy: Some("greedy".into()),
        missions_per_bin: a.missions_per_bin,
        seed: 1,
        obstacles: vnplv_tools::eval_cmd::ObstacleMode::None,
        paper_data: None,
        ais: None,
        mode: ModeArg::Lockstep,
        period_ms: None,
        shield: None,
        run_id: None,
        json: false,
        png: None,
        waiting: a.waiting,
        cpus: a.cpus,
        controller_wait_s: a.controller_wait_s,
    };
    check(&run_args, "greedy")?;
    let machine = (a.hiccup_ms > 0).then(|| {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        eprintln!(
            "machine hiccups: {} ms, {cpus} spinning threads",
            a.hiccup_ms
        );
        hiccups::measure(cpus, Duration::from_millis(a.hiccup_ms))
    });
    // After the hiccups, whose threads must spread over every CPU.
    if let Some(c) = a.cpus {
        pin_current_thread(c.sim)?;
    }
    let pong_cpu = a.cpus.map(|c| c.controller);
    eprintln!("bare ping-pong: {} round trips back to back", a.round_trips);
    let bare_rtt_ns = bare(
        a.round_trips,
        Duration::ZERO,
        waiting,
        a.waiting.busy_poll,
        pong_cpu,
    )?;
    let (sim_args, controller_args) = node_args(&run_args, "greedy");
    let run = a.run_id.clone().unwrap_or_else(RunId::fresh);
    let spec = LoopSpec::new(run, sim_args, controller_args)?;
    let dir = spec.dir.clone();
    eprintln!(
        "the loop: greedy, {} missions per bin, lockstep",
        a.missions_per_bin
    );
    let finished = spec.start()?.finish(&dir, &mut |_, _| {})?;
    if let Some(why) = finished.controller_crash {
        bail!(
            "the loop's controller process died ({why}); logs in {}",
            dir.display()
        );
    }
    // A loop that stopped early has no figures to compare: its wait for a controller is in
    // the sailing time, which sets the paced ping-pong's interval.
    if let Some(why) = finished.failure {
        bail!("the loop stopped early ({why}); logs in {}", dir.display());
    }
    let record = finished.record;
    let _ = std::fs::remove_dir_all(&dir);
    let ipc = record.ipc;
    let loop_tick_ns = ipc.sailing_ns / ipc.ticks.max(1);
    let pace_ns = a
        .pace_us
        .map_or(loop_tick_ns, |us| us.saturating_mul(1_000));
    eprintln!(
        "paced ping-pong: {} round trips, one every {:.1} µs",
        a.round_trips,
        pace_ns as f64 / 1e3
    );
    let paced_bare_rtt_ns = bare(
        a.round_trips,
        Duration::from_nanos(pace_ns),
        waiting,
        a.waiting.busy_poll,
        pong_cpu,
    )?;
    Ok(BenchIpc {
        bare_rtt_ns,
        loop_rtt_ns: ipc.rtt_ns,
        ratio_p99: ratio(&ipc.rtt_ns, &bare_rtt_ns),
        paced_bare_rtt_ns,
        ratio_p99_paced: ratio(&ipc.rtt_ns, &paced_bare_rtt_ns),
        pace_ns,
        loop_tick_ns,
        busy_poll: a.waiting.busy_poll,
        cpus: a.cpus.map(|c| [c.sim, c.controller]),
        machine,
    })
}
