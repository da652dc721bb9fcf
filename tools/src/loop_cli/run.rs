//! `vnplv run`: the closed loop — a simulator process and a controller process over iceoryx2 —
//! with the same report as `vnplv eval` plus the loop's statistics, and the same picture.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use vnplv_link::RunId;
use vnplv_simulator::eval::MissionResult;
use vnplv_simulator::ipc::RunRecord;
use vnplv_simulator::mission::parse_missions_per_bin;
use vnplv_simulator::scene::MapData;
use vnplv_tools::child::NodeChild;
use vnplv_tools::cpu_pin::{NodeCpus, check_cpu};
use vnplv_tools::eval_cmd::{ObstacleMode, PolicyChoice, draw_results};

use super::node::ModeArg;

/// `vnplv run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Map folder holding map.bin, waypoints.bin and land.geojson.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    pub map: PathBuf,
    /// greedy, random, or a policy file (default: the shipped data/halifax/policies/vnplv.onnx,
    /// from the repository root).
    #[arg(long)]
    pub policy: Option<String>,
    /// Missions per distance bin.
    #[arg(long, default_value_t = 3, value_name = "N", value_parser = parse_missions_per_bin)]
    pub missions_per_bin: usize,
    /// Seed of the missions and the traffic.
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
    /// lockstep (identical to `vnplv eval`) or realtime (a tick every --period-ms).
    #[arg(long, value_enum, default_value_t = ModeArg::Lockstep)]
    pub mode: ModeArg,
    /// Real-time period, milliseconds (1 to an hour), for --mode realtime [default: 20].
    #[arg(long, value_name = "MS", value_parser = vnplv_link::parse_millis)]
    pub period_ms: Option<u64>,
    /// The traffic shield of greedy and controller policies (as `vnplv eval --shield`)
    /// [default: on; not read with --policy random].
    #[arg(long, value_enum)]
    pub shield: Option<vnplv_tools::eval_cmd::Switch>,
    /// Run id (services vnplv/RUN/...); default: a fresh one.
    #[arg(long, value_name = "RUN")]
    pub run_id: Option<RunId>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Draw the map, routes and tracks (coloured by outcome) into this PNG.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    #[command(flatten)]
    pub waiting: vnplv_link::WaitingArgs,
    /// Run the nodes on these CPUs: `A` puts both on A (fastest with blocking waits, as they
    /// take turns), `A,B` the simulator on A and the controller on B (--busy-poll needs two);
    /// default: where the OS puts them.
    #[arg(long, value_name = "A[,B]")]
    pub cpus: Option<NodeCpus>,
    /// How long the simulator waits for a controller (at the start, or after losing one)
    /// before it gives up, seconds.
    #[arg(long, default_value_t = 30, value_name = "S")]
    pub controller_wait_s: u64,
}

/// What the two nodes are started with (shared with `soak` and `bench ipc`).
#[derive(Debug, Clone)]
pub struct LoopSpec {
    /// The run.
    pub run: RunId,
    /// Simulator arguments after `node sim`, less `--run-id` and `--record`.
    pub sim_args: Vec<String>,
    /// Controller arguments after `node controller`, less `--run-id`.
    pub controller_args: Vec<String>,
    /// Where the simulator writes its record, and the nodes their logs.
    pub dir: PathBuf,
}

/// The two running nodes.
pub struct Loop {
    /// The simulator.
    pub sim: NodeChild,
    /// The controller.
    pub controller: NodeChild,
    /// The simulator's record file.
    pub record: PathBuf,
}

impl LoopSpec {
    /// The nodes of `run`, with a scratch folder for it under the system's temporary folder;
    /// refused while another `vnplv` runs `run`.
    pub fn new(run: RunId, sim_args: Vec<String>, controller_args: Vec<String>) -> Result<Self> {
        remove_stale_run_dirs();
        let dir = std::env::temp_dir().join(format!("vnplv-run-{run}"));
        std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
        if let Some(stamp) = owner_stamp(std::process::id()) {
            claim(&dir, &stamp).with_context(|| format!("run id {run}"))?;
        }
        Ok(Self {
            run,
            sim_args,
            controller_args,
            dir,
        })
    }

    /// Starts the controller, then the simulator (which waits for it). From here, SIGINT and
    /// SIGTERM no longer end this process: [`Loop::finish`] passes them on.
    pub fn start(&self) -> Result<Loop> {
        super::stop_request::capture();
        let exe = std::env::current_exe().context("this executable")?;
        let record = self.dir.join("record.json");
        let _ = std::fs::remove_file(&record);
        let run = self.run.to_string();
        let mut c = vec![
            "node".into(),
            "controller".into(),
            "--run-id".into(),
            run.clone(),
        ];
        c.extend(self.controller_args.iter().cloned());
        let controller = NodeChild::spawn(
            "the controller process",
            &exe,
            &c,
            false,
            Some(self.dir.join("controller.log").as_path()),
        )?;
        let mut s = vec!["node".into(), "sim".into(), "--run-id".into(), run];
        s.extend(self.sim_args.iter().cloned());
        s.extend(["--record".into(), record.display().to_string()]);
        s.push("--progress-lines".into());
        let sim = NodeChild::spawn(
            "the simulator process",
            &exe,
            &s,
            true,
            Some(self.dir.join("sim.log").as_path()),
        )?;
        Ok(Loop {
            sim,
            controller,
            record,
        })
    }
}

/// The file in a run's scratch folder that names the `vnplv` owning it.
const OWNER_FILE: &str = "owner";

/// `PID START` of this process: its id and its start time in clock ticks since boot (which
/// tells a process from a later one that was given the same id).
fn owner_stamp(pid: u32) -> Option<String> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Field 22, counted after the command name, which ends at the last ')'.
    let start = stat.rsplit_once(')')?.1.split_whitespace().nth(19)?;
    Some(format!("{pid} {start}"))
}

/// Makes this process, stamped `stamp`, the owner of the run folder `dir`, unless a live one
/// is. Two runs of one id met on the same services and folder: one reported the other's
/// commands as rejected and sailed a wrong result with a zero exit, the other lost its logs to
/// the first one's clean-up.
fn claim(dir: &Path, stamp: &str) -> Result<()> {
    use std::io::Write;
    let owner = dir.join(OWNER_FILE);
    let created = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&owner);
    let mut file = match created {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            // A dead owner's folder was swept just before; an empty stamp is a claim being
            // written.
            let other = std::fs::read_to_string(&owner).unwrap_or_default();
            if other.trim() == stamp {
                return Ok(());
            }
            if other.trim().is_empty() || is_alive(&other) {
                let pid = other.split_whitespace().next().unwrap_or("?");
                bail!(
                    "in use by vnplv process {pid} (folder {}): give another --run-id, or none",
                    dir.display()
                );
            }
            std::fs::File::create(&owner).with_context(|| owner.display().to_string())?
        }
        Err(e) => return Err(e).with_context(|| owner.display().to_string()),
    };
    file.write_all(stamp.as_bytes())
        .with_context(|| owner.display().to_string())
}

/// Whether the process an owner stamp names still runs (the same id and start time).
fn is_alive(stamp: &str) -> bool {
    let pid = stamp.split_whitespace().next().and_then(|p| p.parse().ok());
    pid.and_then(owner_stamp)
        .is_some_and(|now| now == stamp.trim())
}

/// Removes the scratch folders of runs whose `vnplv` is gone (killed, or failed: a failed
/// run keeps its logs for the user to read, until the next run). Only folders with an owner
/// stamp are judged, and one is gone when no process has its id and start time.
fn remove_stale_run_dirs() {
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
        return;
    };
    for e in entries.flatten() {
        let is_run = e
            .file_name()
            .to_str()
            .is_some_and(|n| n.starts_with("vnplv-run-"));
        if !is_run {
            continue;
        }
        let Ok(stamp) = std::fs::read_to_string(e.path().join(OWNER_FILE)) else {
            continue;
        };
        if !is_alive(&stamp) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// The last lines of a node's log, for an error message.
pub fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(3)..].join(" | ")
}

/// What a finished loop leaves: the simulator's record, and how the controller ended.
pub struct Finished {
    /// The simulator's record (of the missions sailed until it stopped, if it stopped early).
    pub record: RunRecord,
    /// Why the controller process did not end as a run ends (by a signal or with a failure),
    /// if it did not.
    pub controller_crash: Option<String>,
    /// Why the run stopped before its last mission, if it did: the simulator gave up waiting
    /// for a controller, or failed. The caller reports the record and then fails with this.
    pub failure: Option<String>,
}

impl Loop {
    /// Follows the simulator's progress lines until it exits, then the controller's exit;
    /// returns the record and whether the controller crashed.
    pub fn finish(
        mut self,
        dir: &Path,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Finished> {
        let forward = super::stop_request::Forward::to(self.sim.id());
        if let Some(out) = self.sim.take_stdout() {
            for line in std::io::BufReader::new(out).lines().map_while(Result::ok) {
                let mut w = line.split_whitespace();
                if let (Some("progress"), Some(d), Some(t)) = (w.next(), w.next(), w.next()) {
                    progress(d.parse().unwrap_or(0), t.parse().unwrap_or(0));
                }
            }
        }
        let status = self.sim.wait()?;
        drop(forward);
        let mut controller_crash = None;
        if !status.success() {
            // A simulator that stopped early on purpose has written what it sailed; one that
            // crashed has not, and there is nothing to report.
            let record = read_record(&self.record)
                .ok()
                .filter(|r| r.ended_early.is_some());
            // One whose controller is gone waits for another (in real time sailing all-stop),
            // then gives up: the controller's end is the cause to name, a clean one (a SIGTERM
            // sent to it alone) too. One that stopped for its own reasons told the controller,
            // which then exited cleanly: no cause.
            let blame_controller = record.as_ref().is_none_or(|r| r.gave_up_on_controller);
            let sim_log = log_tail(&dir.join("sim.log"));
            let asked = super::stop_request::requested() && record.is_some();
            let why = match self.controller.wait_for(Duration::ZERO)? {
                _ if asked => format!(
                    "stopped by a signal; the simulator reported what it sailed (logs in {})",
                    dir.display()
                ),
                Some(c) if blame_controller || !c.success() => {
                    let how = if c.success() { "stopped" } else { "died" };
                    let tail = log_tail(&dir.join("controller.log"));
                    if !c.success() {
                        controller_crash = Some(format!("{c}: {tail}"));
                    }
                    format!(
                        "the controller process {how} ({c}: {tail}), and the simulator gave up waiting for another ({status}: {sim_log}); logs in {}",
                        dir.display()
                    )
                }
                _ => format!(
                    "the simulator process failed ({status}): {sim_log} (logs in {})",
                    dir.display()
                ),
            };
            match record {
                Some(record) => {
                    return Ok(Finished {
                        record,
                        controller_crash,
                        failure: Some(why),
                    });
                }
                None => bail!(why),
            }
        }
        // The simulator's last heartbeat says it is done; the controller exits on it.
        controller_crash = match self.controller.wait_for(Duration::from_secs(5))? {
            None => {
                eprintln!("note: the controller process did not exit after the run; stopped");
                None
            }
            Some(s) if s.success() => None,
            Some(s) => Some(format!("{s}: {}", log_tail(&dir.join("controller.log")))),
        };
        Ok(Finished {
            record: read_record(&self.record)?,
            controller_crash,
            failure: None,
        })
    }
}

fn read_record(path: &Path) -> Result<RunRecord> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    serde_json::from_str(&text).context("the simulator's record")
}

/// The node arguments shared by `run`, `soak` and `bench ipc`.
pub fn node_args(a: &RunArgs, policy: &str) -> (Vec<String>, Vec<String>) {
    let obstacles = match a.obstacles {
        ObstacleMode::Moving => "moving",
        ObstacleMode::Paper => "paper",
        ObstacleMode::Ais => "ais",
        ObstacleMode::None => "none",
    };
    let mode = match a.mode {
        ModeArg::Lockstep => "lockstep",
        ModeArg::Realtime => "realtime",
    };
    let shield = match a.shield {
        Some(vnplv_tools::eval_cmd::Switch::Off) => "off",
        _ => "on",
    };
    let map = a.map.display().to_string();
    let mut sim = vec![
        "--map".into(),
        map.clone(),
        "--missions-per-bin".into(),
        a.missions_per_bin.to_string(),
        "--seed".into(),
        a.seed.to_string(),
        "--obstacles".into(),
        obstacles.into(),
        "--mode".into(),
        mode.into(),
    ];
    if let Some(dir) = &a.paper_data {
        sim.extend(["--paper-data".into(), dir.display().to_string()]);
    }
    if let Some(p) = a.period_ms {
        sim.extend(["--period-ms".into(), p.to_string()]);
    }
    if let Some(ais) = &a.ais {
        sim.extend(["--ais".into(), ais.display().to_string()]);
    }
    let mut controller = vec![
        "--map".into(),
        map,
        "--policy".into(),
        policy.into(),
        "--seed".into(),
        a.seed.to_string(),
        "--shield".into(),
        shield.into(),
    ];
    if a.waiting.busy_poll {
        sim.push("--busy-poll".into());
        controller.push("--busy-poll".into());
    }
    if sails_direct(policy) {
        sim.push("--direct".into());
    }
    sim.extend([
        "--controller-wait-s".into(),
        a.controller_wait_s.to_string(),
    ]);
    if let Some(c) = a.cpus {
        sim.extend(["--cpu".into(), c.sim.to_string()]);
        controller.extend(["--cpu".into(), c.controller.to_string()]);
    }
    (sim, controller)
}

/// Whether `policy` is a VVN file: its missions are judged direct, as `vnplv eval` judges them.
fn sails_direct(policy: &str) -> bool {
    !matches!(policy, "greedy" | "random")
        && vnplv_tools::controller_policy::load_policy_file(Path::new(policy))
            .is_ok_and(|p| p.family() == vnplv_controller::Family::Vvn)
}

/// Checks what can be checked before any process starts, with one clear message.
pub fn check(a: &RunArgs, policy: &str) -> Result<()> {
    if !(1..=3600).contains(&a.controller_wait_s) {
        bail!("--controller-wait-s must be 1..=3600 (an hour)");
    }
    if a.period_ms.is_some() && a.mode != ModeArg::Realtime {
        bail!("--period-ms is only read with --mode realtime");
    }
    if a.paper_data.is_some() && a.obstacles != ObstacleMode::Paper {
        bail!("--paper-data is only read with --obstacles paper");
    }
    if let Some(c) = a.cpus
        && a.waiting.busy_poll
        && c.sim == c.controller
    {
        bail!(
            "--busy-poll needs two CPUs in --cpus (two spinners on one take turns by time slice)"
        );
    }
    if !matches!(policy, "greedy" | "random") {
        vnplv_tools::controller_policy::load_policy_file(Path::new(policy))?;
    }
    if a.ais.is_some() && a.obstacles != ObstacleMode::Ais {
        bail!("--ais is only read with --obstacles ais");
    }
    let choice: PolicyChoice = policy.parse().map_err(anyhow::Error::msg)?;
    vnplv_tools::eval_cmd::shield_of(&choice, a.shield)?;
    if let Some(p) = &a.png {
        let inputs = vnplv_tools::eval_cmd::run_inputs(&a.map, &choice, a.ais.as_deref());
        let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        crate::check_output_file(p, "--png", &inputs)?;
    }
    if a.obstacles == ObstacleMode::Ais && a.ais.is_none() {
        bail!("--obstacles ais needs --ais FILE");
    }
    // Read here as the simulator will: a bad traffic file failed only once both processes
    // had started, through the simulator's log, and left the run's folder behind.
    let data = MapData::load(&a.map)?;
    let scene = data.scene()?;
    vnplv_tools::eval_cmd::traffic_source(
        a.obstacles,
        a.paper_data.as_deref(),
        a.ais.as_deref(),
        &scene,
        &vnplv_simulator::config::SimConfig::default(),
    )?;
    if let Some(c) = a.cpus {
        check_cpu(c.sim).context("--cpus")?;
        check_cpu(c.controller).context("--cpus")?;
    }
    Ok(())
}

/// Runs `vnplv run`.
pub fn run(a: RunArgs) -> Result<()> {
    let policy = super::default_policy(a.policy.clone())?;
    check(&a, &policy)?;
    let run = a.run_id.clone().unwrap_or_else(RunId::fresh);
    let (mut sim_args, controller_args) = node_args(&a, &policy);
    if a.png.is_some() {
        sim_args.push("--record-obstacles".into());
    }
    let spec = LoopSpec::new(run, sim_args, controller_args)?;
    let dir = spec.dir.clone();
    let bar = crate::progress::Progress::new(
        "{msg} [{bar:30}] {pos}/{len} missions, {per_sec}, eta {eta}",
        format!("run ({policy}, {:?})", a.mode).to_lowercase(),
        "run",
    );
    let Finished {
        record,
        controller_crash,
        failure,
    } = spec
        .start()?
        .finish(&dir, &mut |done, total| bar.set(done, total))?;
    bar.finish();
    let results: Vec<MissionResult> = record
        .missions
        .iter()
        .cloned()
        .filter_map(|m| m.into_result())
        .collect();
    if a.json {
        let mut v = serde_json::to_value(&record.report)?;
        v["ipc"] = serde_json::to_value(record.ipc)?;
        v["policy"] = policy.clone().into();
        // As `soak --json`: a report of a run that stopped before its last mission says so
        // itself, not only through the exit status (its bins just looked short). A controller
        // that died while the simulator sailed every mission on is the exit status's to tell.
        v["ended_early"] = failure.clone().into();
        println!("{v}");
    } else {
        println!("policy: {policy}");
        crate::print_report(&record.report);
        let i = record.ipc;
        println!(
            "loop: {} ticks, round trip p50 {} ns, p99 {} ns, max {} ns (less the controller's {} ns p50); {} deadline misses, {} lost ticks, controller lost {} times, {} simulator overruns",
            i.ticks,
            i.rtt_ns.p50,
            i.rtt_ns.p99,
            i.rtt_ns.max,
            i.compute_ns.p50,
            i.deadline_misses,
            i.lost_ticks,
            i.controller_lost,
            i.overruns
        );
        if i.rejected > 0 || i.orders_refused > 0 {
            println!(
                "refused: {} commands by the simulator, {} mission orders by the controller",
                i.rejected, i.orders_refused
            );
        }
    }
    // Drawn after the report is out: a picture that fails loses nothing sailed.
    if let Some(png) = &a.png {
        draw_results(&a.map, &results, png)?;
        eprintln!("drew {}", png.display());
    }
    // The report is printed either way: it counts the missions as they ended without the
    // controller, or up to where the simulator gave up.
    if let Some(why) = failure {
        bail!("{why}");
    }
    if let Some(why) = controller_crash {
        bail!(
            "the controller process died during the run ({why}); logs in {}",
            dir.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
