//! `vnplv eval`: RATD of a policy over missions per distance bin, in-process.

use std::path::{Path, PathBuf};

use vnplv_controller::Family;
use vnplv_interfaces::EpisodeEnd;
use vnplv_simulator::ais::{TrafficFileError, read_ais, read_static};
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::eval::{EvalError, EvalOptions, MissionResult, Report, report, run_missions};
use vnplv_simulator::mission::{BINS_DEG, direct, sample_missions};
use vnplv_simulator::policy::{Greedy, RandomPolicy};
use vnplv_simulator::scene::{MapData, SceneError};
use vnplv_simulator::traffic::TrafficSource;

use crate::controller_policy::{ControllerPolicy, PolicyFileError, load_policy_file};
use crate::picture::{Canvas, PictureError};

/// Which other vessels sail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObstacleMode {
    /// Random vessels near the route ahead.
    Moving,
    /// The paper's scenario: its 34 static vessels and its AIS ferry.
    Paper,
    /// Replay of the AIS CSV given with --ais.
    Ais,
    /// No other vessels.
    None,
}

/// A setting that is on or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

/// Whether `policy` sails shielded, given `--shield` or not (on by default); `--shield` given
/// for `random`, which has no shield, is refused, as it would be ignored.
pub fn shield_of(policy: &PolicyChoice, shield: Option<Switch>) -> Result<bool, EvalCmdError> {
    match (policy, shield) {
        (PolicyChoice::Random, Some(_)) => Err(EvalCmdError::ShieldUnused),
        (PolicyChoice::Random, None) => Ok(false),
        (_, s) => Ok(s != Some(Switch::Off)),
    }
}

/// Which policy sails.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolicyChoice {
    /// Follow the planner's route (avoiding other vessels only with the shield).
    Greedy,
    /// Uniformly random moves.
    Random,
    /// A policy file.
    File(PathBuf),
}

impl std::str::FromStr for PolicyChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "greedy" => PolicyChoice::Greedy,
            "random" => PolicyChoice::Random,
            other => PolicyChoice::File(PathBuf::from(other)),
        })
    }
}

/// What to evaluate.
#[derive(Debug, Clone)]
pub struct EvalRequest {
    /// The map folder.
    pub map: PathBuf,
    /// The policy.
    pub policy: PolicyChoice,
    /// Missions per bin.
    pub missions_per_bin: usize,
    /// The seed of missions and traffic.
    pub seed: u64,
    /// Other vessels.
    pub obstacles: ObstacleMode,
    /// The paper's data folder (static_vessels.csv, ais_ferry_simple.csv) for `paper`
    /// (`None`: [`PAPER_DATA`]); refused with other obstacles.
    pub paper_data: Option<PathBuf>,
    /// The AIS CSV for `ais`.
    pub ais: Option<PathBuf>,
    /// Whether greedy and controller policies keep clear of other vessels with the traffic
    /// shield.
    pub shield: bool,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Where the missions will be drawn ([`draw_results`], once the report is out): other
    /// vessels' tracks are recorded for it.
    pub png: Option<PathBuf>,
}

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalCmdError {
    /// The map folder could not be loaded.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A traffic file was refused.
    #[error(transparent)]
    Traffic(#[from] TrafficFileError),
    /// More worker threads than any machine here could use (thousands only thrash).
    #[error("--threads {0} is more than {MAX_THREADS}")]
    TooManyThreads(usize),
    /// `--obstacles ais` without `--ais FILE`.
    #[error("--obstacles ais needs --ais FILE")]
    NoAisFile,
    /// `--shield` with the random policy, which has none.
    #[error("--shield is not read with --policy random (its moves are never shielded)")]
    ShieldUnused,
    /// `--ais FILE` with other obstacles, where it would be silently ignored.
    #[error("--ais is only read with --obstacles ais")]
    AisUnused,
    /// `--paper-data DIR` with other obstacles, where it would be silently ignored.
    #[error("--paper-data is only read with --obstacles paper")]
    PaperDataUnused,
    /// The policy file was refused.
    #[error(transparent)]
    PolicyFile(#[from] PolicyFileError),
    /// The controller could not be configured for this map.
    #[error("controller: {0}")]
    Controller(String),
    /// The run failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The picture failed.
    #[error(transparent)]
    Picture(#[from] PictureError),
    /// `--missions-per-bin 0`.
    #[error("--missions-per-bin must be at least 1")]
    NoMissions,
}

/// The most worker threads `--threads` may ask for.
pub const MAX_THREADS: usize = 1024;

/// Runs the evaluation; `progress(done, total)` is told as missions finish.
pub fn evaluate(
    req: &EvalRequest,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Report, Vec<MissionResult>), EvalCmdError> {
    if req.missions_per_bin == 0 {
        return Err(EvalCmdError::NoMissions);
    }
    if req.threads > MAX_THREADS {
        return Err(EvalCmdError::TooManyThreads(req.threads));
    }
    let data = MapData::load(&req.map)?;
    let scene = data.scene()?;
    let cfg = SimConfig::default();
    let source = traffic_source(
        req.obstacles,
        req.paper_data.as_deref(),
        req.ais.as_deref(),
        &scene,
        &cfg,
    )?;
    let (missions, fills) = sample_missions(&scene, &BINS_DEG, req.missions_per_bin, req.seed);
    let total = missions.len();
    let opts = EvalOptions {
        seed: req.seed,
        threads: req.threads,
        record_obstacles: req.png.is_some(),
    };
    let step_m = cfg.cruise_mps * cfg.decision_s;
    let target_m = (cfg.target_radius_deg * f64::from(scene.metres_per_degree)) as f32;
    let shield = req.shield.then(|| cfg.traffic_shield());
    let done = |n: usize| progress(n, total);
    let results = match &req.policy {
        PolicyChoice::Greedy => run_missions(
            &scene,
            cfg,
            &source,
            &missions,
            || Greedy::new(&scene, step_m, target_m).with_shield(shield),
            opts,
            &done,
        )?,
        PolicyChoice::Random => run_missions(
            &scene,
            cfg,
            &source,
            &missions,
            || RandomPolicy::new(req.seed),
            opts,
            &done,
        )?,
        PolicyChoice::File(path) => {
            let policy = load_policy_file(path)?;
            let engine = policy
                .static_engine()
                .map_err(|e| PolicyFileError::new(path, e))?;
            let vvn = policy.family() == Family::Vvn;
            let direct_missions;
            let (missions, cfg) = if vvn {
                direct_missions = direct(&missions);
                (&direct_missions, cfg.for_direct_missions())
            } else {
                (&missions, cfg)
            };
            // One controller checked here, cloned for each worker: a bad file fails before the
            // pool starts, with its name.
            let prototype = ControllerPolicy::new(scene.planner, engine, shield)
                .map_err(|e| EvalCmdError::Controller(e.to_string()))?;
            let make = || prototype.clone();
            run_missions(&scene, cfg, &source, missions, make, opts, &done)?
        }
    };
    Ok((report(req.seed, &fills, &results), results))
}

/// The files of map folder `map` a command reads (none of which its outputs may replace).
pub fn map_files(map: &Path) -> Vec<PathBuf> {
    ["map.bin", "land.geojson", "waypoints.bin", "map.png"]
        .iter()
        .map(|f| map.join(f))
        .collect()
}

/// The files a run of `policy` (a file, or `greedy` / `random`) on map folder `map`, with
/// traffic from `ais`, reads: those its picture may not replace.
pub fn run_inputs(map: &Path, policy: &PolicyChoice, ais: Option<&Path>) -> Vec<PathBuf> {
    let mut inputs = map_files(map);
    if let PolicyChoice::File(f) = policy {
        inputs.push(f.clone());
    }
    inputs.extend(ais.map(Path::to_path_buf));
    inputs
}

/// Draws `results` over the map in folder `map` into `png`. Called once the report is out, so
/// a picture that cannot be written loses nothing sailed.
pub fn draw_results(map: &Path, results: &[MissionResult], png: &Path) -> Result<(), EvalCmdError> {
    let data = MapData::load(map)?;
    let scene = data.scene()?;
    Ok(draw(&scene.grid, map, results, png)?)
}

/// Colour of a mission's track by how it ended.
pub fn end_colour(e: EpisodeEnd) -> [u8; 4] {
    match e {
        EpisodeEnd::Arrived => [30, 150, 60, 230],
        EpisodeEnd::HitLand => [200, 30, 30, 230],
        EpisodeEnd::HitObstacle => [240, 130, 0, 230],
        EpisodeEnd::Vanished => [140, 60, 180, 230],
        EpisodeEnd::StepLimit => [90, 90, 90, 230],
    }
}

/// Draws `results` over the map of `map`: routes, tracks coloured by outcome, other vessels.
pub fn draw(
    grid: &vnplv_interfaces::LandGrid<'_>,
    map: &Path,
    results: &[MissionResult],
    png: &Path,
) -> Result<(), PictureError> {
    let mut c = Canvas::for_map(grid, Some(&map.join("map.png")))?;
    for r in results {
        let n = r.obstacle_track.first().map_or(0, Vec::len);
        for k in 0..n {
            // A vessel left behind reappears ahead: a jump, not a voyage, so the line breaks.
            let mut run: Vec<[f32; 2]> = Vec::new();
            for p in r.obstacle_track.iter().filter_map(|s| s.get(k).copied()) {
                let jump = run
                    .last()
                    .is_some_and(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 200.0);
                if !p[0].is_finite() || jump {
                    c.line(&run, [40, 40, 40, 90], 0.8);
                    run.clear();
                }
                if p[0].is_finite() {
                    run.push(p);
                }
            }
            c.line(&run, [40, 40, 40, 90], 0.8);
        }
    }
    for r in results {
        let mut route = vec![r.mission.origin];
        route.extend_from_slice(&r.goals);
        c.line(&route, [255, 255, 255, 160], 1.0);
        c.line(&r.track, end_colour(r.end), 1.6);
        if let Some(last) = r.track.last() {
            c.dot(*last, 2.5, end_colour(r.end));
        }
    }
    c.save(png)
}

/// Where the paper's data are read from when no `--paper-data` is given (a path relative to
/// the repository root).
pub const PAPER_DATA: &str = "../shared/data/paper-halifax";

/// The other vessels of `obstacles` on `scene`: the paper's files are read from `paper_data`
/// (default [`PAPER_DATA`]), an AIS replay from `ais`; either given for other obstacles is
/// refused, as it would be ignored.
pub fn traffic_source(
    obstacles: ObstacleMode,
    paper_data: Option<&Path>,
    ais: Option<&Path>,
    scene: &vnplv_simulator::scene::Scene<'_>,
    cfg: &SimConfig,
) -> Result<TrafficSource, EvalCmdError> {
    if ais.is_some() && obstacles != ObstacleMode::Ais {
        return Err(EvalCmdError::AisUnused);
    }
    if paper_data.is_some() && obstacles != ObstacleMode::Paper {
        return Err(EvalCmdError::PaperDataUnused);
    }
    let paper_data = paper_data.unwrap_or(Path::new(PAPER_DATA));
    let bbox = scene.grid.header().bbox;
    Ok(match obstacles {
        ObstacleMode::None => TrafficSource::None,
        ObstacleMode::Moving => TrafficSource::Random,
        ObstacleMode::Paper => TrafficSource::Replay {
            statics: read_static(
                &paper_data.join("static_vessels.csv"),
                &scene.frame,
                bbox,
                scene.metres_per_degree,
            )?,
            tracks: read_ais(&paper_data.join("ais_ferry_simple.csv"), &scene.frame, bbox)?,
            track_radius_m: cfg.traffic.radius_m,
        },
        ObstacleMode::Ais => TrafficSource::Replay {
            statics: Vec::new(),
            tracks: read_ais(ais.ok_or(EvalCmdError::NoAisFile)?, &scene.frame, bbox)?,
            track_radius_m: cfg.traffic.radius_m,
        },
    })
}
