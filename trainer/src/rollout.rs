//! The actor: sails training missions in the in-process simulator with the controller's own
//! view builder, engine and action rule, and turns what happens into n-step transitions.

use std::collections::VecDeque;

use rand::RngExt;
use rand_pcg::Pcg64Mcg;
use vnplv_controller::action_choice::{allowed_actions, choose, choose_safe};
use vnplv_controller::interfaces::{Action, EpisodeEnd, Observation, Outcome};
use vnplv_controller::local_view::build_local_view;
use vnplv_controller::network::{ACTIONS, Family, VVN_INPUTS};
use vnplv_controller::traffic_shield::TrafficShield;
use vnplv_controller::vvn_input::vvn_input;
use vnplv_controller::{QEngine, StaticQNet};
use vnplv_simulator::env::{Env, StepResult};
use vnplv_simulator::mission::Mission;
use vnplv_simulator::scene::Scene;

use crate::preset::{Hyper, ShieldTraining};
use crate::replay::{Transition, mask_bits};

/// The move the actor sails where no move is land-safe (a hull already inside the buffer).
const NO_SAFE_MOVE: Action = Action::N;

/// How a mission ended, for the running RATD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionEnd {
    /// The mission's bin, degrees.
    pub bin_deg: f64,
    /// How it ended.
    pub end: EpisodeEnd,
    /// Its summed reward.
    pub reward: f64,
}

/// What one environment step gave.
#[derive(Debug, Default)]
pub struct StepOutput {
    /// Transitions completed by this step (n-step returns folded in).
    pub transitions: Vec<Transition>,
    /// The mission that ended with this step, if one did.
    pub ended: Option<MissionEnd>,
    /// Whether the shield replaced the network's first choice ([`ShieldTraining::Penalised`]).
    pub overridden: bool,
}

struct Pending {
    state: Vec<f32>,
    action: u8,
    rewards: Vec<f32>,
}

/// The actor's state between steps.
pub struct Actor<'s> {
    scene: &'s Scene<'s>,
    env: Env<'s>,
    family: Family,
    missions: Vec<Mission>,
    next_mission: usize,
    seed: u64,
    rng: Pcg64Mcg,
    obs: Option<Observation>,
    state: Vec<f32>,
    pending: VecDeque<Pending>,
    reward_sum: f64,
    gamma: f32,
    n_step: usize,
    shield: Option<TrafficShield>,
    /// The penalty stored for a first choice the shield replaced ([`ShieldTraining::Penalised`]).
    override_penalty: Option<f32>,
    masked: bool,
    decision_m: f32,
    started: u64,
}

impl<'s> Actor<'s> {
    /// An actor sailing `missions` in turn (round and round) by `hyper`'s rules (discount,
    /// n-step, mask), its randomness from `seed`.
    pub fn new(
        scene: &'s Scene<'s>,
        env: Env<'s>,
        family: Family,
        missions: Vec<Mission>,
        seed: u64,
        hyper: &Hyper,
    ) -> Self {
        let (gamma, n_step, masked) = (hyper.gamma, hyper.n_step, hyper.masked);
        let cfg = env.config();
        let shield = (masked && hyper.shield.shielded()).then(|| cfg.traffic_shield());
        let override_penalty = (shield.is_some() && hyper.shield == ShieldTraining::Penalised)
            .then(|| -cfg.reward.terminal);
        // The controller's own move length for its mask (0.001° in the map's metres), not
        // the simulator's 100 m: the two masks differed at 1.5 % of Halifax's water cells,
        // those near land, and the policy learnt a rule the vessel does not sail by.
        let decision_m = vnplv_controller::ControllerConfig::for_map(&scene.grid).decision_m;
        Self {
            scene,
            env,
            family,
            missions,
            next_mission: 0,
            seed,
            rng: <Pcg64Mcg as rand::SeedableRng>::seed_from_u64(seed),
            obs: None,
            state: vec![0.0; family.input_len()],
            pending: VecDeque::new(),
            reward_sum: 0.0,
            gamma,
            n_step: n_step.max(1),
            shield,
            override_penalty,
            masked,
            decision_m,
            started: 0,
        }
    }

    /// Missions started so far.
    pub fn missions_started(&self) -> u64 {
        self.started
    }

    fn start_next(&mut self) {
        // A mission the simulator refuses (it cannot happen for sampled missions) is skipped.
        for _ in 0..self.missions.len().max(1) {
            let Some(m) = self
                .missions
                .get(self.next_mission % self.missions.len().max(1))
            else {
                return;
            };
            let m = m.clone();
            self.next_mission += 1;
            let seed =
                self.seed ^ (self.started.wrapping_add(1)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            self.started += 1;
            if let Ok(obs) = self.env.reset(&m, seed) {
                self.obs = Some(obs);
                self.reward_sum = 0.0;
                self.pending.clear();
                self.encode(&obs);
                return;
            }
        }
    }

    /// The goal the network steers for: the simulator's current intermediary goal.
    fn goal(&self) -> [f32; 2] {
        let goals = self.env.goals();
        goals
            .get(self.env.goal_index())
            .or(goals.last())
            .copied()
            .unwrap_or([0.0, 0.0])
    }

    fn encode(&mut self, obs: &Observation) {
        let goal = self.goal();
        match self.family {
            Family::Vnplv(layout) => {
                // Off the map the view cannot be built; the simulator has already ended the
                // mission by then (leaving the map is hitting land), so the state is unused.
                let _ = build_local_view(&self.scene.grid, obs, goal, layout, &mut self.state);
            }
            Family::Vvn => {
                let x: [f32; VVN_INPUTS] = vvn_input(&self.scene.grid, obs.position, goal);
                self.state.copy_from_slice(&x);
            }
        }
    }

    fn allowed(&self, obs: &Observation) -> [bool; ACTIONS] {
        if !self.masked {
            return [true; ACTIONS];
        }
        let traffic = self.shield.as_ref().map(|s| (s, obs));
        let allowed = allowed_actions(&self.scene.grid, obs.position, self.decision_m, traffic);
        if allowed.iter().any(|&ok| ok) {
            allowed
        } else {
            // No land-safe move at all: the actor sails north (see `step`), so that is the one
            // move a target may bootstrap from, not the best of all eight.
            core::array::from_fn(|i| i == NO_SAFE_MOVE.index())
        }
    }

    /// One environment step: ε-greedy with `engine` (the acting copy of the online network).
    pub fn step(&mut self, engine: &mut StaticQNet, epsilon: f64) -> StepOutput {
        if self.obs.is_none() {
            self.start_next();
        }
        let Some(obs) = self.obs else {
            return StepOutput::default();
        };
        let mut replaced = None;
        let action = if self.rng.random_bool(epsilon.clamp(0.0, 1.0)) {
            let allowed = self.allowed(&obs);
            let choices: Vec<usize> = (0..ACTIONS).filter(|&a| allowed[a]).collect();
            if choices.is_empty() {
                Action::ALL[self.rng.random_range(0..ACTIONS)]
            } else {
                Action::ALL[choices[self.rng.random_range(0..choices.len())]]
            }
        } else {
            let mut q = [0.0; ACTIONS];
            if engine.q_values(&self.state, &mut q).is_err() {
                q = [0.0; ACTIONS];
            }
            let choice = if self.masked {
                let grid = &self.scene.grid;
                let traffic = self.shield.as_ref().map(|s| (s, &obs));
                let shielded = choose_safe(&q, grid, obs.position, self.decision_m, traffic);
                if let Some(penalty) = self.override_penalty {
                    let own = choose_safe(&q, grid, obs.position, self.decision_m, None);
                    if let Some(own) = own.filter(|o| Some(o.action) != shielded.map(|c| c.action))
                    {
                        replaced = Some((own.action, penalty));
                    }
                }
                shielded
            } else {
                choose(&q, &[true; ACTIONS])
            };
            // No land-safe move at all (a hull already inside the buffer): any move is as good,
            // and the simulator will score what follows.
            choice.map_or(NO_SAFE_MOVE, |c| c.action)
        };
        let state = self.state.clone();
        // The first choice the shield replaced ends, as far as the learner is told, as a
        // collision would: nothing to bootstrap from.
        let refused = replaced.map(|(a, penalty)| Transition {
            state: state.clone(),
            action: a.index() as u8,
            reward: penalty,
            next: state.clone(),
            next_allowed: 0,
            discount: 0.0,
        });
        let Ok(r) = self.env.step(Some(action)) else {
            self.obs = None;
            return StepOutput::default();
        };
        let mut out = self.after_step(state, action, r);
        out.transitions.extend(refused);
        out.overridden = replaced.is_some();
        out
    }

    fn after_step(&mut self, state: Vec<f32>, action: Action, r: StepResult) -> StepOutput {
        let mut out = StepOutput::default();
        self.reward_sum += f64::from(r.reward);
        for p in &mut self.pending {
            p.rewards.push(r.reward);
        }
        self.pending.push_back(Pending {
            state,
            action: action.index() as u8,
            rewards: vec![r.reward],
        });
        // Arrival at a goal, a hit or a vanish end the goal's episode: nothing to bootstrap.
        // The step limit only truncates it: the value of where the vessel is still counts.
        let terminal = matches!(
            r.outcome,
            Outcome::Arrive | Outcome::HitLand | Outcome::HitObstacle | Outcome::Vanish
        );
        self.obs = Some(r.observation);
        self.encode(&r.observation);
        let allowed = mask_bits(&self.allowed(&r.observation));
        let flush_all = terminal || r.end.is_some();
        while let Some(front) = self.pending.front() {
            if !flush_all && front.rewards.len() < self.n_step {
                break;
            }
            let Some(p) = self.pending.pop_front() else {
                break;
            };
            let mut ret = 0.0;
            let mut g = 1.0;
            for &x in &p.rewards {
                ret += g * x;
                g *= self.gamma;
            }
            out.transitions.push(Transition {
                state: p.state,
                action: p.action,
                reward: ret,
                next: self.state.clone(),
                next_allowed: allowed,
                discount: if terminal { 0.0 } else { g },
            });
        }
        if let Some(end) = r.end {
            let bin_deg = self
                .missions
                .get((self.next_mission + self.missions.len() - 1) % self.missions.len().max(1))
                .map_or(0.0, |m| m.bin_deg);
            out.ended = Some(MissionEnd {
                bin_deg,
                end,
                reward: self.reward_sum,
            });
            self.obs = None;
        }
        out
    }
}
