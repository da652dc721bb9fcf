//! A run's checkpoint: the online and target networks, the optimiser's state and the counters,
//! replaced as one set.
//!
//! The four files are written into `checkpoint.partial/` and made durable; then the folder
//! takes the place of `checkpoint/`, the old one stepping aside as `checkpoint.prev/` until the
//! new one is in. A run killed at any point leaves one complete set: written one by one into
//! `checkpoint/`, a kill between two files paired new weights with an older optimiser state,
//! and the resume went on from a state no run had been in.
//!
//! The replay buffer and the actor's missions are not kept: a resume refills the buffer and
//! draws its randomness afresh from the step it resumes at.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use vnplv_controller::onnx_reader::read_onnx;
use vnplv_controller::onnx_writer::write_onnx;

use crate::dqn::Learner;
use crate::export::ExportError;
use crate::preset::Hyper;
use crate::qnet::QNetwork;
use crate::train::{TrainError, TrainRequest, family_name, io};

/// The folder of the checkpoint in use.
const CURRENT: &str = "checkpoint";
/// Where the previous checkpoint waits while a new one takes its place.
const PREVIOUS: &str = "checkpoint.prev";
/// Where a checkpoint is written before it is complete.
const PARTIAL: &str = "checkpoint.partial";
/// The file whose presence makes a folder a checkpoint; written last.
const STATE: &str = "state.json";

/// The checkpoint's counters.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct CheckpointState {
    family: String,
    step: u64,
    updates: u64,
    seed: u64,
    /// Absent in checkpoints written before it was recorded.
    #[serde(default)]
    preset: Option<String>,
    /// Absent in checkpoints written before they were recorded.
    #[serde(default)]
    run: Option<RunSettings>,
    /// The checksum of the `map.bin` trained on (absent in checkpoints written before it was
    /// recorded): resumed on another map, the run went on there under this one's name.
    #[serde(default)]
    map_checksum: Option<u32>,
}

/// What a resumed run must share with the run it continues, beyond family, seed and preset:
/// changed in the middle, they made another run under this one's name (its summary showing the
/// last invocation's settings as the whole run's).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct RunSettings {
    hyper: Hyper,
    traffic: bool,
    missions_per_bin: usize,
    /// The steps ε decays over: the first invocation's `--steps`, kept by every resume (a
    /// later, longer `--steps` raised ε again: 0.05 to 0.12 at a 10k run extended to 30k).
    epsilon_steps: u64,
}

impl RunSettings {
    fn of(req: &TrainRequest, epsilon_steps: u64) -> Self {
        Self {
            hyper: req.hyper.clone(),
            traffic: req.traffic,
            missions_per_bin: req.missions_per_bin,
            epsilon_steps,
        }
    }
}

/// Where a run resumed from: its step and the steps its ε decays over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Resumed {
    /// The environment step the checkpoint was taken at.
    pub step: u64,
    /// The first invocation's `--steps`.
    pub epsilon_steps: u64,
}

/// The complete checkpoint in the output folder `out`, if there is one.
///
/// `checkpoint/` unless a run was killed while it was being replaced, which leaves the one
/// before it as `checkpoint.prev/`.
pub fn find(out: &Path) -> Option<PathBuf> {
    [CURRENT, PREVIOUS]
        .into_iter()
        .map(|name| out.join(name))
        .find(|dir| dir.join(STATE).is_file())
}

/// The path a checkpoint's counters would be found at, for a message saying there are none.
pub fn state_path(out: &Path) -> PathBuf {
    out.join(CURRENT).join(STATE)
}

/// Writes `bytes` to `path` and waits until they are on disk.
fn write_durably(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    let mut f = File::create(path).map_err(io(path))?;
    f.write_all(bytes).map_err(io(path))?;
    f.sync_all().map_err(io(path))
}

/// Makes a folder's entries (files created or renamed in it) durable.
fn sync_dir(dir: &Path) -> Result<(), TrainError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

fn remove_if_there(dir: &Path) -> Result<(), TrainError> {
    match std::fs::remove_dir_all(dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(dir)(e)),
        _ => Ok(()),
    }
}

/// Saves the learner at `step` of a run on the map with checksum `map_checksum` in `out`,
/// replacing the checkpoint there as one set.
pub fn save<M: QNetwork>(
    out: &Path,
    req: &TrainRequest,
    map_checksum: u32,
    step: u64,
    epsilon_steps: u64,
    learner: &Learner<M>,
) -> Result<(), TrainError> {
    let family = req.family;
    let partial = out.join(PARTIAL);
    remove_if_there(&partial)?;
    std::fs::create_dir_all(&partial).map_err(io(&partial))?;
    let onnx = |tensors: &[Vec<f32>]| {
        write_onnx(family, tensors).map_err(|e| ExportError::Write(e.to_string()))
    };
    write_durably(
        &partial.join("weights.onnx"),
        &onnx(&learner.online().tensors())?,
    )?;
    write_durably(
        &partial.join("target.onnx"),
        &onnx(learner.target_tensors())?,
    )?;
    let bytes = learner
        .optimizer_bytes()
        .map_err(|why| TrainError::Checkpoint {
            path: partial.clone(),
            why: format!("the optimiser's state: {why}"),
        })?;
    write_durably(&partial.join("optimizer.bin"), &bytes)?;
    let state = CheckpointState {
        family: family_name(family).into(),
        step,
        updates: learner.updates(),
        seed: req.seed,
        preset: Some(req.preset.clone()),
        run: Some(RunSettings::of(req, epsilon_steps)),
        map_checksum: Some(map_checksum),
    };
    let json = serde_json::to_string(&state).unwrap_or_default();
    write_durably(&partial.join(STATE), json.as_bytes())?;
    sync_dir(&partial)?;
    let (current, previous) = (out.join(CURRENT), out.join(PREVIOUS));
    // A `checkpoint.prev/` left with no `checkpoint/` beside it is the only complete set.
    if current.exists() {
        remove_if_there(&previous)?;
        std::fs::rename(&current, &previous).map_err(io(&current))?;
    }
    std::fs::rename(&partial, &current).map_err(io(&partial))?;
    sync_dir(out)?;
    remove_if_there(&previous)
}

/// Restores the checkpoint in `dir` into `learner`, after checking that `req` on the map with
/// checksum `map_checksum` continues the run it was taken from.
pub fn restore<M: QNetwork>(
    dir: &Path,
    req: &TrainRequest,
    map_checksum: u32,
    learner: &mut Learner<M>,
) -> Result<Resumed, TrainError> {
    let family = req.family;
    let bad = |why: String| TrainError::Checkpoint {
        path: dir.to_path_buf(),
        why,
    };
    let path = dir.join(STATE);
    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
    let state: CheckpointState = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if state.family != family_name(family) {
        return Err(bad(format!("it is a {} run", state.family)));
    }
    // Another seed or preset would continue a different run under this one's name.
    if state.seed != req.seed {
        return Err(bad(format!(
            "it was trained with --seed {}, not {}",
            state.seed, req.seed
        )));
    }
    if let Some(m) = state.map_checksum.filter(|&m| m != map_checksum) {
        return Err(bad(format!(
            "it was trained on the map with checksum {m:#010x}, not this one ({map_checksum:#010x})"
        )));
    }
    if let Some(p) = state.preset.filter(|p| *p != req.preset) {
        return Err(bad(format!(
            "it was trained with --preset {p}, not {}",
            req.preset
        )));
    }
    let epsilon_steps = match &state.run {
        Some(run) => {
            let now = RunSettings::of(req, run.epsilon_steps);
            if *run != now {
                let (a, b) = (
                    serde_json::to_value(run).unwrap_or_default(),
                    serde_json::to_value(&now).unwrap_or_default(),
                );
                let changed = changed_settings(&a, &b, "");
                return Err(bad(format!(
                    "it was trained with other settings ({}): resume with the same options",
                    changed.join(", ")
                )));
            }
            run.epsilon_steps
        }
        None => req.steps,
    };
    let weights = |name: &str| {
        let path = dir.join(name);
        let onnx = match std::fs::read(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && name == "target.onnx" => {
                return Err(bad(
                    "it holds no target.onnx: it was written before the target network was \
                     checkpointed, and a resume would bootstrap from other targets"
                        .into(),
                ));
            }
            read => read.map_err(io(&path))?,
        };
        let w = read_onnx(&onnx).map_err(|e| bad(format!("{name}: {e}")))?;
        if w.family != family {
            return Err(bad(format!("{name} holds weights of the other family")));
        }
        Ok(w.tensors)
    };
    let (online, target) = (weights("weights.onnx")?, weights("target.onnx")?);
    // Missing, the run went on with fresh moments and said nothing.
    let path = dir.join("optimizer.bin");
    let optim = std::fs::read(&path).map_err(io(&path))?;
    learner
        .restore(&online, &target, &optim, state.updates)
        .map_err(|e| bad(e.to_string()))?;
    Ok(Resumed {
        step: state.step,
        epsilon_steps,
    })
}

/// The paths of the leaves where two JSON values differ (`hyper.batch`, `traffic`).
fn changed_settings(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Vec<String> {
    match (a, b) {
        (serde_json::Value::Object(x), serde_json::Value::Object(y)) => x
            .iter()
            .flat_map(|(k, v)| {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                changed_settings(v, y.get(k).unwrap_or(&serde_json::Value::Null), &path)
            })
            .collect(),
        _ if a == b => Vec::new(),
        _ => vec![at.to_string()],
    }
}
