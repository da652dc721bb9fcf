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
    let mut buf = ReplayBuffer::new(StateCodec::new(Family::Vvn), 4_096);
    for k in 0..4_096u32 {
        let s = (k / 8) % 8;
        let a = (k % 8) as u8;
        let x = s as f32 / 4.0 - 1.0;
        buf.push(&Transition {
            state: vec![x, -x, 0.5, 0.25],
            action: a,
            reward: if u32::from(a) == s { 1.0 } else { -1.0 },
            next: vec![0.0; 4],
            next_allowed: 0xFF,
            discount: 0.0,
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
