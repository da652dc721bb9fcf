//! The DQN learner: an online network trained by gradient steps toward targets from a target
//! network, which is copied from the online one every few updates.

use burn::nn::loss::{HuberLossConfig, Reduction};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, RmsPropConfig};
use burn::prelude::*;
use rand::RngExt;
use vnplv_controller::interfaces::Action;
use vnplv_controller::network::ACTIONS;

use vnplv_controller::{QEngine, StaticQNet};

use crate::export::{self, ExportError};
use crate::preset::{Augment, Hyper, OptimizerKind};
use crate::qnet::QNetwork;
use crate::replay::{ReplayBuffer, Transition};
use crate::symmetry;

/// Online and target networks, and the optimiser's state.
pub struct Learner<M: QNetwork> {
    online: M,
    // The target network runs in the controller's fixed-size engine: batch targets cost a
    // millisecond there instead of two burn forward passes (most of an update's time).
    target: Box<StaticQNet>,
    // The target's weights as the engine was made from them, for a checkpoint: a resume that
    // copied the online network instead bootstrapped from other targets than the run it
    // continued until the next copy.
    target_weights: Vec<Vec<f32>>,
    optim: ModuleOptimizer,
    hyper: Hyper,
    train_device: Device,
    updates: u64,
}

/// Why a checkpoint could not be restored into a learner.
#[derive(Debug, thiserror::Error)]
pub enum RestoreError {
    /// The weights do not make an engine.
    #[error(transparent)]
    Weights(#[from] ExportError),
    /// The optimiser's saved state does not decode.
    #[error("the optimiser's state does not decode: {0}")]
    Optimizer(String),
}

/// A batch decoded from the replay buffer, augmented, as flat arrays.
struct Batch {
    states: Vec<f32>,
    nexts: Vec<f32>,
    actions: Vec<i64>,
    rewards: Vec<f32>,
    allowed: Vec<u8>,
    discounts: Vec<f32>,
}

/// The fixed-size engine over `net`'s weights.
fn engine_of<M: QNetwork>(net: &M) -> Result<Box<StaticQNet>, ExportError> {
    export::static_engine(net.family(), &net.tensors())
}

impl<M: QNetwork> Learner<M> {
    /// A learner starting from `online` (made on `device.autodiff()`).
    pub fn new(online: M, hyper: Hyper, device: Device) -> Result<Self, ExportError> {
        let optim = match hyper.optimizer {
            OptimizerKind::RmsProp => RmsPropConfig::new().with_momentum(0.0).init(),
            OptimizerKind::Adam => AdamConfig::new().init(),
        };
        let train_device = device.autodiff();
        // The same weights under fixed ids (see `QNetwork::with_tensors`).
        let weights = online.tensors();
        let target = export::static_engine(online.family(), &weights)?;
        let online = online.with_tensors(&weights, &train_device);
        Ok(Self {
            online,
            target,
            target_weights: weights,
            optim,
            hyper,
            train_device,
            updates: 0,
        })
    }

    /// Updates done.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The online network (on the autodiff device).
    pub fn online(&self) -> &M {
        &self.online
    }

    /// The target network's weights, for a checkpoint.
    pub fn target_tensors(&self) -> &[Vec<f32>] {
        &self.target_weights
    }

    /// Makes `weights` the target network, kept for a checkpoint beside its engine.
    fn set_target(&mut self, weights: Vec<Vec<f32>>) -> Result<(), ExportError> {
        self.target = export::static_engine(self.online.family(), &weights)?;
        self.target_weights = weights;
        Ok(())
    }

    /// The optimiser's state, for a checkpoint.
    pub fn optimizer_bytes(&self) -> Result<Vec<u8>, String> {
        self.optim
            .into_bytes()
            .map(|b| b.to_vec())
            .map_err(|e| format!("{e:?}"))
    }

    /// Restores a checkpoint: the online and target networks' weights, the optimiser's state
    /// and the update count. A state that does not decode is an error: ignored, the run went
    /// on with fresh moments and said nothing.
    pub fn restore(
        &mut self,
        tensors: &[Vec<f32>],
        target: &[Vec<f32>],
        optim: &[u8],
        updates: u64,
    ) -> Result<(), RestoreError> {
        self.online = self
            .online
            .clone()
            .with_tensors(tensors, &self.train_device);
        self.set_target(target.to_vec())?;
        let fresh = match self.hyper.optimizer {
            OptimizerKind::RmsProp => RmsPropConfig::new().with_momentum(0.0).init(),
            OptimizerKind::Adam => AdamConfig::new().init(),
        };
        self.optim = fresh
            .from_bytes(burn::tensor::Bytes::from_bytes_vec(optim.to_vec()))
            .map_err(|e| RestoreError::Optimizer(format!("{e:?}")))?;
        self.updates = updates;
        Ok(())
    }

    /// One gradient step on a batch drawn from `replay`; the batch's mean loss.
    pub fn update(
        &mut self,
        replay: &ReplayBuffer,
        rng: &mut impl rand::Rng,
    ) -> Result<f32, ExportError> {
        let batch = self.batch(replay, rng);
        let b = batch.actions.len();
        let n = replay.codec().len();
        let targets = self.targets(&batch, b, n)?;
        let x = Tensor::<2>::from_data(TensorData::new(batch.states, [b, n]), &self.train_device);
        let a =
            Tensor::<2, Int>::from_data(TensorData::new(batch.actions, [b, 1]), &self.train_device);
        let y = Tensor::<2>::from_data(TensorData::new(targets, [b, 1]), &self.train_device);
        let q = self.online.forward(x).gather(1, a);
        let loss = if self.hyper.huber {
            HuberLossConfig::new(1.0)
                .init()
                .forward(q, y, Reduction::Mean)
        } else {
            (q - y).powi_scalar(2).mean()
        };
        let value = loss
            .clone()
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .ok()
            .and_then(|v| v.first().copied())
            .unwrap_or(f32::NAN);
        let grads = GradientsParams::from_grads(loss.backward(), &self.online);
        self.online = self.optim.step(self.hyper.lr, self.online.clone(), grads);
        self.updates += 1;
        if self
            .updates
            .is_multiple_of(self.hyper.target_every.max(1) as u64)
        {
            self.set_target(self.online.tensors())?;
        }
        Ok(value)
    }

    fn batch(&self, replay: &ReplayBuffer, rng: &mut impl rand::Rng) -> Batch {
        let n = replay.codec().len();
        let idx = replay.sample(self.hyper.batch, rng);
        let mut out = Batch {
            states: Vec::with_capacity(idx.len() * n),
            nexts: Vec::with_capacity(idx.len() * n),
            actions: Vec::with_capacity(idx.len()),
            rewards: Vec::with_capacity(idx.len()),
            allowed: Vec::with_capacity(idx.len()),
            discounts: Vec::with_capacity(idx.len()),
        };
        let mut t = Transition::default();
        let mut turned = vec![0.0; n];
        for k in idx {
            replay.get(k, &mut t);
            let s = match self.hyper.augment {
                Augment::None => None,
                Augment::Rotations => Some(symmetry::ROTATIONS[rng.random_range(0..4)]),
                Augment::All => Some(symmetry::ALL[rng.random_range(0..8)]),
            };
            let mut action = Action::ALL[usize::from(t.action) % ACTIONS];
            let mut allowed = t.next_allowed;
            match s {
                Some(s) => {
                    s.view(&t.state, &mut turned);
                    out.states.extend_from_slice(&turned);
                    s.view(&t.next, &mut turned);
                    out.nexts.extend_from_slice(&turned);
                    action = s.action(action);
                    allowed = Action::ALL.iter().fold(0u8, |m, &a| {
                        if t.next_allowed >> a.index() & 1 == 1 {
                            m | 1 << s.action(a).index()
                        } else {
                            m
                        }
                    });
                }
                None => {
                    out.states.extend_from_slice(&t.state);
                    out.nexts.extend_from_slice(&t.next);
                }
            }
            out.actions.push(action.index() as i64);
            out.rewards.push(t.reward);
            out.allowed.push(allowed);
            out.discounts.push(t.discount);
        }
        out
    }

    /// `r + discount · Q_target(s', a*)`, with `a*` the best allowed action of the target
    /// network, or of the online network with Double DQN. With no action allowed (or the
    /// mask off) every action counts.
    fn targets(&mut self, batch: &Batch, b: usize, n: usize) -> Result<Vec<f32>, ExportError> {
        let q_of = |engine: &mut StaticQNet| -> Vec<f32> {
            let mut out = vec![0.0; b * ACTIONS];
            for (x, q) in batch.nexts.chunks(n).zip(out.chunks_mut(ACTIONS)) {
                let mut row = [0.0; ACTIONS];
                // The engine takes exactly the family's input, which every state is.
                if engine.q_values(x, &mut row).is_ok() {
                    q.copy_from_slice(&row);
                }
            }
            out
        };
        let q_target = q_of(&mut self.target);
        let q_pick = if self.hyper.double {
            q_of(&mut *engine_of(&self.online)?)
        } else {
            q_target.clone()
        };
        let targets = (0..b)
            .map(|i| {
                let mask = if self.hyper.masked && batch.allowed[i] != 0 {
                    batch.allowed[i]
                } else {
                    0xFF
                };
                let row =
                    |q: &[f32]| -> [f32; ACTIONS] { core::array::from_fn(|a| q[i * ACTIONS + a]) };
                let (pick, value) = (row(&q_pick), row(&q_target));
                let best = (0..ACTIONS)
                    .filter(|a| mask >> a & 1 == 1)
                    .max_by(|&x, &y| pick[x].total_cmp(&pick[y]).then(y.cmp(&x)))
                    .unwrap_or(0);
                batch.rewards[i] + batch.discounts[i] * value[best]
            })
            .collect::<Vec<f32>>();
        Ok(targets)
    }
}
