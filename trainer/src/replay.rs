//! The replay buffer: the last transitions, kept compactly and sampled uniformly.
//!
//! A VNPLV state is a local view of binary channels, so it is stored as its bits (2,601 bits a
//! channel: 1 KB for the three of a v1 view instead of 31 KB of `f32`), which lets the paper's
//! 100,000 transitions fit in 200 MB (270 MB with a motion channel). A VVN state (four coordinates) is stored as the bits of its
//! floats. Decoding is exact either way.

use rand::RngExt;
use vnplv_controller::network::{ACTIONS, Family};

/// How states of one family are packed into 64-bit words.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateCodec {
    family: Family,
}

impl StateCodec {
    /// The codec of `family`'s input.
    pub fn new(family: Family) -> Self {
        Self { family }
    }

    /// Values of a decoded state.
    pub fn len(&self) -> usize {
        self.family.input_len()
    }

    /// Whether a state has no values (never: both families have inputs).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Words of an encoded state.
    pub fn words(&self) -> usize {
        match self.family {
            Family::Vnplv(_) => self.len().div_ceil(64),
            Family::Vvn => self.len().div_ceil(2),
        }
    }

    /// Packs `state` into `out` (`words()` long). A view value counts as set above one half.
    pub fn encode(&self, state: &[f32], out: &mut [u64]) {
        out.fill(0);
        match self.family {
            Family::Vnplv(_) => {
                for (k, &v) in state.iter().enumerate() {
                    if v > 0.5 {
                        out[k / 64] |= 1 << (k % 64);
                    }
                }
            }
            Family::Vvn => {
                for (k, &v) in state.iter().enumerate() {
                    out[k / 2] |= u64::from(v.to_bits()) << (32 * (k % 2));
                }
            }
        }
    }

    /// Unpacks `words` into `out` (`len()` long).
    pub fn decode(&self, words: &[u64], out: &mut [f32]) {
        match self.family {
            Family::Vnplv(_) => {
                for (k, v) in out.iter_mut().enumerate() {
                    *v = if words[k / 64] >> (k % 64) & 1 == 1 {
                        1.0
                    } else {
                        0.0
                    };
                }
            }
            Family::Vvn => {
                for (k, v) in out.iter_mut().enumerate() {
                    *v = f32::from_bits((words[k / 2] >> (32 * (k % 2))) as u32);
                }
            }
        }
    }
}

/// One transition, as the learner sees it (n-step returns already folded in).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Transition {
    /// The state the action was taken in.
    pub state: Vec<f32>,
    /// The action's index in [`Action::ALL`](vnplv_controller::interfaces::Action::ALL).
    pub action: u8,
    /// The (discounted sum of) reward(s) received.
    pub reward: f32,
    /// The state the return bootstraps from.
    pub next: Vec<f32>,
    /// The actions allowed in `next`, bit `i` for action `i`.
    pub next_allowed: u8,
    /// The factor of the bootstrapped value: γⁿ, or 0 when the episode ended.
    pub discount: f32,
}

/// A ring of the last `capacity` transitions.
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    codec: StateCodec,
    capacity: usize,
    len: usize,
    head: usize,
    states: Vec<u64>,
    nexts: Vec<u64>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    allowed: Vec<u8>,
    discounts: Vec<f32>,
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions of `codec`'s states.
    pub fn new(codec: StateCodec, capacity: usize) -> Self {
        let capacity = capacity.max(1);
        let w = codec.words();
        Self {
            codec,
            capacity,
            len: 0,
            head: 0,
            states: vec![0; capacity * w],
            nexts: vec![0; capacity * w],
            actions: vec![0; capacity],
            rewards: vec![0.0; capacity],
            allowed: vec![0; capacity],
            discounts: vec![0.0; capacity],
        }
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is held yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The codec.
    pub fn codec(&self) -> StateCodec {
        self.codec
    }

    /// Adds `t`, replacing the oldest once full.
    pub fn push(&mut self, t: &Transition) {
        let w = self.codec.words();
        let k = self.head;
        self.codec
            .encode(&t.state, &mut self.states[k * w..(k + 1) * w]);
        self.codec
            .encode(&t.next, &mut self.nexts[k * w..(k + 1) * w]);
        self.actions[k] = t.action;
        self.rewards[k] = t.reward;
        self.allowed[k] = t.next_allowed;
        self.discounts[k] = t.discount;
        self.head = (k + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Decodes transition `k` (0 ≤ k < len, any order) into `out`.
    pub fn get(&self, k: usize, out: &mut Transition) {
        let w = self.codec.words();
        let n = self.codec.len();
        out.state.resize(n, 0.0);
        out.next.resize(n, 0.0);
        self.codec
            .decode(&self.states[k * w..(k + 1) * w], &mut out.state);
        self.codec
            .decode(&self.nexts[k * w..(k + 1) * w], &mut out.next);
        out.action = self.actions[k];
        out.reward = self.rewards[k];
        out.next_allowed = self.allowed[k];
        out.discount = self.discounts[k];
    }

    /// `n` indices drawn uniformly with replacement.
    pub fn sample(&self, n: usize, rng: &mut impl rand::Rng) -> Vec<usize> {
        (0..n)
            .map(|_| rng.random_range(0..self.len.max(1)))
            .collect()
    }
}

/// The allowed-action bits of `allowed`.
pub fn mask_bits(allowed: &[bool; ACTIONS]) -> u8 {
    allowed
        .iter()
        .enumerate()
        .fold(0, |m, (i, &ok)| if ok { m | 1 << i } else { m })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn transition(codec: StateCodec, seed: u64) -> Transition {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let n = codec.len();
        let value = |rng: &mut rand_pcg::Pcg64Mcg| match codec.family {
            Family::Vnplv(_) => f32::from(u8::from(rng.random_bool(0.3))),
            Family::Vvn => rng.random_range(-1.0..1.0),
        };
        Transition {
            state: (0..n).map(|_| value(&mut rng)).collect(),
            action: rng.random_range(0..8),
            reward: rng.random_range(-5.0..5.0),
            next: (0..n).map(|_| value(&mut rng)).collect(),
            next_allowed: rng.random(),
            discount: 0.95,
        }
    }

    #[test]
    fn transitions_come_back_exactly_and_the_oldest_go_first() {
        for family in [
            Family::VNPLV_V1,
            Family::Vnplv(vnplv_controller::interfaces::local_view::ViewLayout::DEFAULT),
            Family::Vvn,
        ] {
            let codec = StateCodec::new(family);
            let mut buf = ReplayBuffer::new(codec, 3);
            let ts: Vec<_> = (0..5).map(|s| transition(codec, s)).collect();
            for t in &ts {
                buf.push(t);
            }
            assert_eq!(buf.len(), 3);
            let mut out = transition(codec, 99);
            // Slots 0 and 1 were overwritten by transitions 3 and 4; slot 2 holds 2.
            for (slot, want) in [(0, 3), (1, 4), (2, 2)] {
                buf.get(slot, &mut out);
                assert_eq!(out, ts[want], "{family:?} slot {slot}");
            }
        }
    }

    #[test]
    fn mask_bits_follow_action_order() {
        let mut allowed = [false; ACTIONS];
        allowed[0] = true;
        allowed[7] = true;
        assert_eq!(mask_bits(&allowed), 0b1000_0001);
    }
}
