//! The training settings: the paper's, and the improved ones this project ships.

use vnplv_controller::network::Family;

/// Which gradient method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum OptimizerKind {
    /// RMSprop (the paper's).
    RmsProp,
    /// Adam.
    Adam,
}

/// Which symmetries augment a sampled batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Augment {
    /// None (VVN: its inputs are map coordinates, not a view).
    None,
    /// The four rotations (the paper's code).
    Rotations,
    /// All eight symmetries of the square.
    All,
}

/// How the traffic shield takes part in training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ShieldTraining {
    /// No shield: a move toward a vessel is sailed, and a collision ends the mission with its
    /// penalty, so the network learns what its moves lead to (the paper's setting, and this
    /// project's since the network has to avoid vessels itself).
    Off,
    /// The shield replaces every move it finds unsafe, as onboard: the network never meets a
    /// collision it could have caused, and learns nothing of avoiding.
    On,
    /// The shield replaces unsafe moves, and each first choice it replaced is also stored as a
    /// transition that ends with a collision's penalty: the network is taught to avoid what
    /// the shield would refuse, without the collisions.
    Penalised,
}

impl ShieldTraining {
    /// Whether the actor sails with the shield.
    pub fn shielded(self) -> bool {
        self != ShieldTraining::Off
    }
}

/// Every setting of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hyper {
    /// Discount.
    pub gamma: f32,
    /// Learning rate.
    pub lr: f64,
    /// Gradient method.
    pub optimizer: OptimizerKind,
    /// Transitions per update.
    pub batch: usize,
    /// Replay capacity.
    pub replay: usize,
    /// Environment steps between updates.
    pub train_every: usize,
    /// Updates between copies into the target network.
    pub target_every: usize,
    /// Transitions gathered before the first update.
    pub warmup: usize,
    /// Exploration at the start and after the decay.
    pub epsilon: [f64; 2],
    /// Fraction of the run over which exploration decays linearly.
    pub epsilon_decay_fraction: f64,
    /// Double DQN targets (the online network picks, the target network values).
    pub double: bool,
    /// Huber loss (else squared error).
    pub huber: bool,
    /// Steps folded into each return.
    pub n_step: usize,
    /// Batch augmentation.
    pub augment: Augment,
    /// Train (and act) with the controller's safety mask (no move into land).
    pub masked: bool,
    /// How the traffic shield takes part (only with the mask).
    pub shield: ShieldTraining,
    /// Environment steps between refreshes of the acting network from the online one.
    pub sync_every: usize,
}

impl Hyper {
    /// The paper's DQN: γ 0.95, replay 100,000, RMSprop 2.5e-4, batch 32, an update every 100
    /// steps, the target copied every 200 updates, exploration 0.9 → 0.1, no mask.
    pub fn paper(family: Family) -> Self {
        Self {
            gamma: 0.95,
            lr: 2.5e-4,
            optimizer: OptimizerKind::RmsProp,
            batch: 32,
            replay: 100_000,
            train_every: 100,
            target_every: 200,
            warmup: 1_000,
            epsilon: [0.9, 0.1],
            epsilon_decay_fraction: 0.5,
            double: false,
            huber: false,
            n_step: 1,
            augment: match family {
                Family::Vnplv(_) => Augment::Rotations,
                Family::Vvn => Augment::None,
            },
            masked: false,
            shield: ShieldTraining::Off,
            sync_every: 100,
        }
    }

    /// What this project trains with, and why each change (measured in the README):
    /// an update every 4 steps (the paper's every 100 wastes 99% of what is sailed), Double
    /// DQN against Q over-estimation, Huber loss against the ±5 terminal rewards' large
    /// errors, Adam, 3-step returns to carry arrival back faster, all 8 symmetries, and
    /// training under the controller's safety mask so that what is learnt is what the vessel
    /// will do, but without the traffic shield: under it the network never met a collision
    /// and learnt nothing of avoiding vessels (`docs/ablation.md`).
    pub fn improved(family: Family) -> Self {
        Self {
            gamma: 0.95,
            lr: 5e-4,
            optimizer: OptimizerKind::Adam,
            batch: 64,
            replay: 100_000,
            train_every: 4,
            target_every: 500,
            warmup: 2_000,
            epsilon: [0.9, 0.05],
            epsilon_decay_fraction: 0.4,
            double: true,
            huber: true,
            n_step: 3,
            augment: match family {
                Family::Vnplv(_) => Augment::All,
                Family::Vvn => Augment::None,
            },
            masked: true,
            shield: ShieldTraining::Off,
            sync_every: 20,
        }
    }

    /// Exploration after `step` of `total` environment steps.
    pub fn epsilon_at(&self, step: u64, total: u64) -> f64 {
        let span = (self.epsilon_decay_fraction * total as f64).max(1.0);
        let f = (step as f64 / span).min(1.0);
        self.epsilon[0] + (self.epsilon[1] - self.epsilon[0]) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exploration_falls_linearly_then_holds() {
        let h = Hyper::paper(Family::VNPLV_V1);
        assert_eq!(h.epsilon_at(0, 1000), 0.9);
        assert!((h.epsilon_at(250, 1000) - 0.5).abs() < 1e-12);
        assert!((h.epsilon_at(500, 1000) - 0.1).abs() < 1e-12);
        assert!((h.epsilon_at(900, 1000) - 0.1).abs() < 1e-12);
    }
}
