//! The learner learns: on a tiny fixed task, its loss falls and its greedy action becomes the
//! rewarded one.

use burn::prelude::*;
use rand::SeedableRng;
use vnplv_controller::network::Family;
use vnplv_trainer::dqn::Learner;
use vnplv_trainer::preset::Hyper;
use vnplv_trainer::qnet::{QNetwork, VvnNet};
use vnplv_trainer::replay::{ReplayBuffer, StateCodec, Transition};

/// One-step episodes: in state `s` (four coordinates), action `a` earns 1 if `a` is the
/// state's own best action `s` mod 8, else −1; nothing to bootstrap.
fn task() -> ReplayBuffer {
    task_discounted(0.0)
}

/// The same task, each step followed by the next state at `discount`: the targets depend on the
/// target network.
fn task_discounted(discount: f32) -> ReplayBuffer {
    let mut buf = ReplayBuffer::new(StateCodec::new(Family::Vvn), 4_096);
    for k in 0..4_096u32 {
        let s = (k / 8) % 8;
        let a = (k % 8) as u8;
        let x = s as f32 / 4.0 - 1.0;
        buf.push(&Transition {
            state: vec![x, -x, 0.5, 0.25],
            action: a,
            reward: if u32::from(a) == s { 1.0 } else { -1.0 },
            next: vec![-x, x, 0.25, 0.5],
            next_allowed: 0xFF,
            discount,
        });
    }
    buf
}

#[test]
fn the_loss_falls_on_a_tiny_fixed_task() {
    let device = Device::flex();
    device.seed(3);
    let mut hyper = Hyper::improved(Family::Vvn);
    hyper.batch = 64;
    hyper.lr = 3e-3;
    let net = VvnNet::new(&device.clone().autodiff());
    let mut learner = Learner::new(net, hyper, device.clone()).unwrap();
    let buf = task();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let first: f32 = (0..20)
        .map(|_| learner.update(&buf, &mut rng).unwrap())
        .sum::<f32>()
        / 20.0;
    for _ in 0..1_500 {
        learner.update(&buf, &mut rng).unwrap();
    }
    let last: f32 = (0..20)
        .map(|_| learner.update(&buf, &mut rng).unwrap())
        .sum::<f32>()
        / 20.0;
    assert!(last < first / 5.0, "loss {first} -> {last}");
    let net = learner.online().valid();
    for s in 0..8 {
        let x = s as f32 / 4.0 - 1.0;
        let q = net
            .forward(Tensor::<2>::from_data(
                TensorData::new(vec![x, -x, 0.5, 0.25], [1, 4]),
                &device,
            ))
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .unwrap();
        let best = (0..8).fold(0, |b, i| if q[i] > q[b] { i } else { b });
        assert_eq!(best, s, "state {s}: {q:?}");
    }
}

/// What a checkpoint keeps of a learner.
#[derive(Clone)]
struct Saved {
    online: Vec<Vec<f32>>,
    target: Vec<Vec<f32>>,
    state: Vec<u8>,
    updates: u64,
}

/// Trains a VVN learner (target copied every `target_every` updates) for 50 updates on
/// `buf`, then restores one learner from its checkpoint and one from `altered(checkpoint)`.
/// Returns the checkpoint and the three learners' weights five updates later: the one saved,
/// the restored, the altered.
fn resumed_two_ways(
    target_every: usize,
    buf: &ReplayBuffer,
    altered: impl Fn(Saved, &Learner<VvnNet>) -> Saved,
) -> (Saved, [Vec<Vec<f32>>; 3]) {
    let device = Device::flex();
    device.seed(3);
    let mut hyper = Hyper::improved(Family::Vvn);
    hyper.batch = 64;
    hyper.lr = 3e-3;
    hyper.target_every = target_every;
    let learner = || {
        let net = VvnNet::new(&device.clone().autodiff());
        Learner::new(net, hyper.clone(), device.clone()).unwrap()
    };
    // `n` updates, batches drawn from `seed`; the weights after.
    let train = |l: &mut Learner<VvnNet>, n, seed| {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        for _ in 0..n {
            l.update(buf, &mut rng).unwrap();
        }
        l.online().tensors()
    };
    let mut saved = learner();
    train(&mut saved, 50, 1);
    let ckpt = Saved {
        online: saved.online().tensors(),
        target: saved.target_tensors().to_vec(),
        state: saved.optimizer_bytes().unwrap(),
        updates: saved.updates(),
    };
    let restore = |c: &Saved| {
        let mut l = learner();
        l.restore(&c.online, &c.target, &c.state, c.updates)
            .unwrap();
        l
    };
    let (mut resumed, mut other) = (restore(&ckpt), restore(&altered(ckpt.clone(), &learner())));
    let after = [
        train(&mut saved, 5, 2),
        train(&mut resumed, 5, 2),
        train(&mut other, 5, 2),
    ];
    (ckpt, after)
}

#[test]
fn a_resumed_learner_continues_as_the_one_it_was_saved_from() {
    // burn keys the optimiser's state by each parameter's id, which it drew at random: the
    // state a checkpoint saved matched nothing in the resumed run, whose Adam moments all
    // started again from zero (restored with or without optimizer.bin, bit for bit the same).
    // The target is copied every update, so that only the optimiser's state can differ.
    let fresh_state = |c: Saved, fresh: &Learner<VvnNet>| Saved {
        state: fresh.optimizer_bytes().unwrap(),
        ..c
    };
    let (ckpt, [saved, resumed, forgetful]) = resumed_two_ways(1, &task(), fresh_state);
    assert_eq!(saved, resumed, "the resumed learner went its own way");
    assert_ne!(
        saved, forgetful,
        "the optimiser's state made no difference: the test shows nothing"
    );
    let net = VvnNet::new(&Device::flex().autodiff());
    let mut l = Learner::new(net, Hyper::improved(Family::Vvn), Device::flex()).unwrap();
    assert!(
        l.restore(&ckpt.online, &ckpt.target, b"not a state", 0)
            .is_err(),
        "a state that does not decode was ignored"
    );
}

#[test]
fn a_resumed_learner_bootstraps_from_the_saved_target_network() {
    // A resume copied the online network into the target: until the next copy it bootstrapped
    // from other targets than the run it continued.
    let copied_target = |c: Saved, _: &Learner<VvnNet>| Saved {
        target: c.online.clone(),
        ..c
    };
    let (ckpt, [saved, resumed, copied]) =
        resumed_two_ways(1_000, &task_discounted(0.9), copied_target);
    assert_ne!(
        ckpt.online, ckpt.target,
        "the target was copied: the test shows nothing"
    );
    assert_eq!(saved, resumed, "the resumed learner went its own way");
    assert_ne!(saved, copied, "the target network made no difference");
}
