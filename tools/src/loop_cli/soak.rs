//! `vnplv soak`: the loop for long — many missions or many minutes — sampling both processes'
//! memory, reporting crashes, lost ticks, deadline misses and memory growth.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;
use vnplv_link::RunId;
use vnplv_simulator::ipc::LoopStats;
use vnplv_tools::child::rss_kib;

use super::node::ModeArg;
use super::rss_track::{Rss, RssTrack};
use super::run::{LoopSpec, RunArgs, node_args};

/// The longest soak asked for in minutes: a year.
const MAX_MINUTES: f64 = 525_600.0;

/// `vnplv soak`.
#[derive(Debug, Args)]
pub struct SoakArgs {
    /// Missions to sail: 20 are drawn a bin, sailed bin by bin from the shortest (0.01°) and
    /// then cycled under new numbers, so fewer than 120 leave the longest bins unsailed.
    #[arg(long, value_name = "N", conflicts_with = "minutes")]
    pub missions: Option<usize>,
    /// Or: sail for this many minutes (fractions allowed); the mission under way ends first.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub minutes: Option<f64>,
    /// Map folder.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    pub map: std::path::PathBuf,
    /// greedy, random, or a policy file.
    #[arg(long, default_value = "greedy")]
    pub policy: String,
    /// Other vessels.
    #[arg(long, value_enum, default_value_t = vnplv_tools::eval_cmd::ObstacleMode::None)]
    pub obstacles: vnplv_tools::eval_cmd::ObstacleMode,
    /// The paper's data folder, for --obstacles paper [default: ../shared/data/paper-halifax].
    #[arg(long, value_name = "DIR")]
    pub paper_data: Option<std::path::PathBuf>,
    /// AIS CSV for --obstacles ais.
    #[arg(long, value_name = "FILE")]
    pub ais: Option<std::path::PathBuf>,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// lockstep or realtime.
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    /// Real-time period, milliseconds (1 to an hour), for --mode realtime [default: 20].
    #[arg(long, value_name = "MS", value_parser = vnplv_link::parse_millis)]
    pub period_ms: Option<u64>,
    #[command(flatten)]
    pub waiting: vnplv_link::WaitingArgs,
    /// Run the nodes on these CPUs: `A` both on A, `A,B` the simulator on A and the controller
    /// on B (as `vnplv run --cpus`).
    #[arg(long, value_name = "A[,B]")]
    pub cpus: Option<vnplv_tools::cpu_pin::NodeCpus>,
    /// How long the simulator waits for a controller (at the start, or after losing one)
    /// before the soak stops, seconds.
    #[arg(long, default_value_t = 30, value_name = "S")]
    pub controller_wait_s: u64,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The result.
#[derive(Debug, Serialize)]
pub struct Soak {
    /// Missions sailed.
    pub missions: usize,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// Processes that exited abnormally.
    pub crashes: u32,
    /// The loop's statistics.
    pub ipc: LoopStats,
    /// Simulator memory.
    pub sim_rss: Rss,
    /// Controller memory.
    pub controller_rss: Rss,
    /// Missions that arrived.
    pub arrived: usize,
    /// Why the soak stopped before its last mission, if it did (the figures above are up to
    /// there).
    pub ended_early: Option<String>,
}

/// Runs the soak; `progress(done, total)` as missions end.
pub fn soak(a: SoakArgs, progress: &mut dyn FnMut(usize, usize)) -> Result<Soak> {
    if a.missions.is_none() && a.minutes.is_none() {
        bail!("give --missions N or --minutes M");
    }
    if a.missions == Some(0) {
        bail!("--missions must be at least 1");
    }
    if let Some(m) = a.minutes
        && !(m.is_finite() && m > 0.0 && m <= MAX_MINUTES)
    {
        bail!("--minutes must be above 0 and at most {MAX_MINUTES} (a year), not {m}");
    }
    let run_args = RunArgs {
        map: a.map.clone(),
        policy: Some(a.policy.clone()),
        missions_per_bin: 20,
        seed: a.seed,
        obstacles: a.obstacles,
        paper_data: a.paper_data.clone(),
        ais: a.ais.clone(),
        mode: a.mode,
        period_ms: a.period_ms,
        shield: None,
        run_id: None,
        json: false,
        png: None,
        waiting: a.waiting,
        cpus: a.cpus,
        controller_wait_s: a.controller_wait_s,
    };
    super::run::check(&run_args, &a.policy)?;
    let (mut sim_args, controller_args) = node_args(&run_args, &a.policy);
    sim_args.push("--counts-only".into());
    let total = a.missions.unwrap_or(usize::MAX / 2);
    sim_args.extend(["--total-missions".into(), total.to_string()]);
    if let Some(m) = a.minutes {
        sim_args.extend(["--max-seconds".into(), (m * 60.0).to_string()]);
    }
    let spec = LoopSpec::new(RunId::fresh(), sim_args, controller_args)?;
    let dir = spec.dir.clone();
    let started = Instant::now();
    let lp = spec.start()?;
    let (sim_pid, ctl_pid) = (lp.sim.id(), lp.controller.id());
    let done_frac = Arc::new(AtomicU32::new(0));
    let done = Arc::new(AtomicUsize::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let sampler = {
        let (done_frac, done, stop) = (done_frac.clone(), done.clone(), stop.clone());
        std::thread::spawn(move || {
            let (mut s, mut c) = (RssTrack::default(), RssTrack::default());
            while !stop.load(Ordering::Relaxed) {
                let warm = done_frac.load(Ordering::Relaxed) >= 100;
                let missions = done.load(Ordering::Relaxed);
                s.sample(rss_kib(sim_pid), missions, warm);
                c.sample(rss_kib(ctl_pid), missions, warm);
                // /proc/PID/status costs tens of µs; often enough for a soak of a second.
                std::thread::sleep(Duration::from_millis(50));
            }
            (s.finish(), c.finish())
        })
    };
    let minutes = a.minutes;
    let result = lp.finish(&dir, &mut |d, t| {
        let frac = match minutes {
            Some(m) => (started.elapsed().as_secs_f64() / (m * 60.0) * 1000.0) as u32,
            None => (d as f64 / t.max(1) as f64 * 1000.0) as u32,
        };
        done_frac.store(frac, Ordering::Relaxed);
        done.store(d, Ordering::Relaxed);
        progress(d, if minutes.is_some() { 0 } else { t });
    });
    stop.store(true, Ordering::Relaxed);
    let (sim_rss, controller_rss) = sampler.join().unwrap_or_default();
    let finished = result?;
    let record = finished.record;
    // A simulator that crashes leaves no record (the soak fails above). A controller that
    // dies is counted here, whether the simulator sailed on without it (real time, near the
    // end) or gave up waiting for another (`ended_early`, reported with the figures so far).
    let crash = finished.controller_crash;
    if let Some(why) = &crash {
        eprintln!(
            "the controller process died during the soak ({why}); logs in {}",
            dir.display()
        );
    } else if finished.failure.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let o = record.report.outcomes;
    Ok(Soak {
        missions: o.arrive + o.land + o.obstacle + o.vanish + o.step_limit,
        wall_s: started.elapsed().as_secs_f64(),
        crashes: u32::from(crash.is_some()),
        ipc: record.ipc,
        sim_rss,
        controller_rss,
        arrived: o.arrive,
        ended_early: finished.failure,
    })
}
