//! One training run: the actor sails, the learner learns, the log and checkpoints are written,
//! and the policy is exported once both controller engines reproduce it.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64Mcg;
use vnplv_controller::interfaces::EpisodeEnd;
use vnplv_controller::network::Family;
use vnplv_controller::onnx_writer::random_tensors;
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::env::Env;
use vnplv_simulator::mission::{BINS_DEG, Mission, direct, sample_training_missions};
use vnplv_simulator::scene::Scene;
use vnplv_simulator::traffic::TrafficSource;

use crate::checkpoint;
use crate::curves::{self, CsvLog, Row};
use crate::dqn::Learner;
use crate::export::{self, Agreement, ExportError};
use crate::preset::Hyper;
use crate::qnet::{QNetwork, VnplvNet, VvnNet};
use crate::replay::{ReplayBuffer, StateCodec, Transition};
use crate::rollout::Actor;

/// What to train.
#[derive(Debug, Clone)]
pub struct TrainRequest {
    /// The network family.
    pub family: Family,
    /// The preset's name, for the log.
    pub preset: String,
    /// Its settings.
    pub hyper: Hyper,
    /// Environment steps in all (a resumed run continues up to this).
    pub steps: u64,
    /// Seed of the network, the missions, the traffic and exploration.
    pub seed: u64,
    /// Output folder.
    pub out: PathBuf,
    /// Random traffic on the training missions.
    pub traffic: bool,
    /// Training missions per distance bin.
    pub missions_per_bin: usize,
    /// Steps between log rows.
    pub log_every: u64,
    /// Steps between checkpoints.
    pub checkpoint_every: u64,
    /// Continue from the checkpoint in `out` (see [`checkpoint`]).
    pub resume: bool,
    /// Inputs on which the export is checked.
    pub check_inputs: usize,
}

/// What a run produced.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrainSummary {
    /// Family, as named on the command line.
    pub algo: String,
    /// Preset.
    pub preset: String,
    /// Seed.
    pub seed: u64,
    /// Steps done in all.
    pub steps: u64,
    /// Updates done in all.
    pub updates: u64,
    /// Wall time of this invocation, seconds.
    pub wall_s: f64,
    /// Steps per second of this invocation.
    pub steps_per_s: f64,
    /// Rayon threads.
    pub threads: usize,
    /// The export's check.
    pub agreement: Agreement,
    /// The policy file.
    pub policy: PathBuf,
    /// The settings.
    pub hyper: Hyper,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file could not be written or read.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (not named `source`: as the error's source, `{e:#}` printed it twice).
        err: std::io::Error,
    },
    /// The checkpoint is unusable.
    #[error("checkpoint {path}: {why}")]
    Checkpoint {
        /// The folder.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The map has no missions to train on.
    #[error("the map yields no training missions")]
    NoMissions,
    /// An update's loss is not finite: the network diverged.
    #[error(
        "training diverged at step {step}: an update's loss is {loss} (a lower --lr, or another seed)"
    )]
    Diverged {
        /// The environment step.
        step: u64,
        /// The loss.
        loss: f32,
    },
    /// A new run would overwrite the one already in the folder.
    #[error(
        "{0} already holds a run (checkpoint/state.json): pass --resume to continue it, or another --out"
    )]
    WouldOverwrite(PathBuf),
    /// `--out` names a file, not a folder.
    #[error("--out {0}: is a file; the run's outputs go in a folder")]
    OutIsAFile(PathBuf),
    /// `--resume` with no checkpoint to resume from.
    #[error("nothing to resume: {0} does not exist")]
    NothingToResume(PathBuf),
    /// `--resume` of a finished run at `--steps`, or of a checkpoint past `--steps`: nothing
    /// would be trained, and the run's export and summary would be replaced by ones of no
    /// training.
    #[error("the checkpoint is at step {at}; --steps {steps} must exceed it to train on")]
    NothingLeft {
        /// The checkpoint's step.
        at: u64,
        /// `--steps`.
        steps: u64,
    },
    /// The export failed its check.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// The curves could not be drawn.
    #[error("curves: {0}")]
    Curves(String),
}

/// The error of an I/O failure on `path`.
/// The file a finished run writes last.
const SUMMARY: &str = "summary.json";

/// The steps the summary in `out` says its run trained, if there is one to read.
fn summary_steps(out: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(out.join(SUMMARY)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("steps")?.as_u64()
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |err| TrainError::Io {
        path: path.to_path_buf(),
        err,
    }
}

/// Family name as on the command line.
pub fn family_name(f: Family) -> &'static str {
    f.name()
}

/// The training missions: every bin of the map, from the training half of the node pairs
/// (none is ever evaluated) and a seed of its own, in a seeded shuffled order. VVN has no
/// planner: it sails straight for the destination.
pub fn training_missions(
    scene: &Scene<'_>,
    family: Family,
    per_bin: usize,
    seed: u64,
) -> Vec<Mission> {
    let (mut missions, _) =
        sample_training_missions(scene, &BINS_DEG, per_bin, seed ^ 0x7EA1_7EA1_0000_0000);
    if family == Family::Vvn {
        missions = direct(&missions);
    }
    missions.shuffle(&mut Pcg64Mcg::seed_from_u64(seed));
    missions
}

/// Runs a training; `progress(step, total, message)` is told as it goes.
pub fn train(
    scene: &Scene<'_>,
    req: &TrainRequest,
    progress: &dyn Fn(u64, u64, &str),
) -> Result<TrainSummary, TrainError> {
    let device = Device::flex();
    let train = device.clone().autodiff();
    // The first weights come from the run's own seed (He-uniform, the controller's generator),
    // not burn's device-wide random state, which other work in the process may draw from.
    let first = random_tensors(req.family, req.seed);
    match req.family {
        Family::Vnplv(layout) => {
            let net = VnplvNet::new(&train, layout).with_tensors(&first, &train);
            run(scene, req, net, device, progress)
        }
        Family::Vvn => {
            let net = VvnNet::new(&train).with_tensors(&first, &train);
            run(scene, req, net, device, progress)
        }
    }
}

struct Window {
    per_bin: Vec<VecDeque<bool>>,
    returns: Vec<f64>,
    losses: Vec<f64>,
}

const RATD_WINDOW: usize = 50;

impl Window {
    fn ratd(&self) -> [f64; BINS_DEG.len()] {
        core::array::from_fn(|b| {
            let w = &self.per_bin[b];
            if w.is_empty() {
                f64::NAN
            } else {
                w.iter().filter(|&&a| a).count() as f64 / w.len() as f64
            }
        })
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn run<M: QNetwork>(
    scene: &Scene<'_>,
    req: &TrainRequest,
    net: M,
    device: Device,
    progress: &dyn Fn(u64, u64, &str),
) -> Result<TrainSummary, TrainError> {
    let out = &req.out;
    if out.exists() && !out.is_dir() {
        return Err(TrainError::OutIsAFile(out.clone()));
    }
    let map_checksum = scene.grid.checksum();
    let found = checkpoint::find(out);
    let dir = match (&found, req.resume) {
        (Some(dir), true) => Some(dir),
        (None, false) => None,
        (Some(_), false) => return Err(TrainError::WouldOverwrite(out.clone())),
        (None, true) => return Err(TrainError::NothingToResume(checkpoint::state_path(out))),
    };
    std::fs::create_dir_all(out).map_err(io(out))?;
    let family = req.family;
    let hyper = &req.hyper;
    let mut learner = Learner::new(net, hyper.clone(), device.clone())?;
    let (start, epsilon_steps) = match dir {
        Some(dir) => {
            let r = checkpoint::restore(dir, req, map_checksum, &mut learner)?;
            // A checkpoint at --steps without a summary of that step is a run stopped between
            // its last checkpoint and its export (a summary there may be an earlier, shorter
            // invocation's): resuming finishes the export.
            let finished = r.step == req.steps && summary_steps(out) == Some(r.step);
            if r.step > req.steps || finished {
                return Err(TrainError::NothingLeft {
                    at: r.step,
                    steps: req.steps,
                });
            }
            (r.step, r.epsilon_steps)
        }
        None => (0, req.steps),
    };
    let missions = training_missions(scene, family, req.missions_per_bin, req.seed);
    if missions.is_empty() {
        return Err(TrainError::NoMissions);
    }
    let mut cfg = SimConfig::default();
    if family == Family::Vvn {
        // One episode from origin to destination, as it is evaluated.
        cfg = cfg.for_direct_missions();
    }
    let source = if req.traffic {
        TrafficSource::Random
    } else {
        TrafficSource::None
    };
    let env = Env::new(scene, cfg, source);
    // A resumed run starts its randomness afresh from the step it resumes at.
    let stream = req.seed ^ start.wrapping_mul(0xD134_2543_DE82_EF95);
    let mut actor = Actor::new(scene, env, family, missions, stream, hyper);
    let mut replay = ReplayBuffer::new(StateCodec::new(family), hyper.replay);
    let mut rng = Pcg64Mcg::seed_from_u64(stream ^ 0x5EED);
    let mut engine = export::static_engine(family, &learner.online().tensors())?;
    let csv_path = out.join("train.csv");
    let mut log = CsvLog::open(&csv_path, req.resume.then_some(start)).map_err(io(&csv_path))?;
    let mut window = Window {
        per_bin: vec![VecDeque::new(); BINS_DEG.len()],
        returns: Vec::new(),
        losses: Vec::new(),
    };
    let began = Instant::now();
    let mut last_report = (Instant::now(), start);
    let mut step = start;
    while step < req.steps {
        let epsilon = hyper.epsilon_at(step, epsilon_steps);
        let result = actor.step(&mut engine, epsilon);
        for t in &result.transitions {
            replay.push(t);
        }
        if let Some(end) = result.ended {
            if let Some(b) = BINS_DEG.iter().position(|&x| x == end.bin_deg) {
                let w = &mut window.per_bin[b];
                w.push_back(end.end == EpisodeEnd::Arrived);
                if w.len() > RATD_WINDOW {
                    w.pop_front();
                }
            }
            window.returns.push(end.reward);
        }
        step += 1;
        if replay.len() >= hyper.warmup.min(hyper.replay)
            && step.is_multiple_of(hyper.train_every.max(1) as u64)
        {
            let loss = learner.update(&replay, &mut rng)?;
            // A NaN ran on to the next engine refresh, which failed with a writer's refusal,
            // or to the end, which failed as an export mismatch: neither said why.
            if !loss.is_finite() {
                return Err(TrainError::Diverged { step, loss });
            }
            window.losses.push(f64::from(loss));
        }
        if step.is_multiple_of(hyper.sync_every.max(1) as u64) {
            engine = export::static_engine(family, &learner.online().tensors())?;
        }
        if step.is_multiple_of(req.log_every.max(1)) || step == req.steps {
            let dt = last_report.0.elapsed().as_secs_f64().max(1e-9);
            let row = Row {
                step,
                updates: learner.updates(),
                epsilon,
                loss: mean(&window.losses),
                mission_return: mean(&window.returns),
                ratd: window.ratd(),
                steps_per_s: (step - last_report.1) as f64 / dt,
                elapsed_s: began.elapsed().as_secs_f64(),
            };
            log.write(&row).map_err(io(&csv_path))?;
            let ratd: Vec<String> = row
                .ratd
                .iter()
                .map(|v| {
                    if v.is_finite() {
                        format!("{:.0}", v * 100.0)
                    } else {
                        "-".into()
                    }
                })
                .collect();
            progress(
                step,
                req.steps,
                &format!(
                    "{:.0} steps/s  ε {:.2}  loss {:.4}  RATD% {}",
                    row.steps_per_s,
                    epsilon,
                    row.loss,
                    ratd.join("/")
                ),
            );
            window.returns.clear();
            window.losses.clear();
            last_report = (Instant::now(), step);
        }
        if step.is_multiple_of(req.checkpoint_every.max(1)) && step < req.steps {
            checkpoint::save(out, req, map_checksum, step, epsilon_steps, &learner)?;
        }
    }
    checkpoint::save(out, req, map_checksum, step, epsilon_steps, &learner)?;
    // A resume that only finishes an export has sailed nothing: its buffer is empty, and
    // the check then takes random inputs alone.
    let real: Vec<Vec<f32>> = if replay.is_empty() {
        Vec::new()
    } else {
        let mut t = Transition::default();
        replay
            .sample(req.check_inputs / 2, &mut rng)
            .into_iter()
            .map(|k| {
                replay.get(k, &mut t);
                t.state.clone()
            })
            .collect()
    };
    let inputs = export::check_inputs(family, &real, req.check_inputs, req.seed);
    let plain = learner.online().valid();
    let (onnx, agreement) = export::export_checked(&plain, &inputs, &device, 1e-4)?;
    let policy = out.join("policy.onnx");
    export::write_atomically(&policy, &onnx)?;
    let rows = curves::read(&csv_path).map_err(io(&csv_path))?;
    curves::draw(&rows, &out.join("curves.png")).map_err(TrainError::Curves)?;
    let wall_s = began.elapsed().as_secs_f64();
    let summary = TrainSummary {
        algo: family_name(family).into(),
        preset: req.preset.clone(),
        seed: req.seed,
        steps: step,
        updates: learner.updates(),
        wall_s,
        steps_per_s: (step - start) as f64 / wall_s.max(1e-9),
        threads: rayon::current_num_threads(),
        agreement,
        policy,
        hyper: hyper.clone(),
    };
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    let path = out.join(SUMMARY);
    export::write_atomically(&path, json.as_bytes())?;
    Ok(summary)
}
