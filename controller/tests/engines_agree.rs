//! The fixed-size kernel and tract agree on random and real inputs: same argmax, Q-values
//! within 1e-4 relative; and every instruction level of the kernel gives identical values.

mod common;

use vnplv_controller::interfaces::local_view::ViewLayout;
use vnplv_controller::network::Family;
use vnplv_controller::synthetic_walk::{WalkConfig, synthetic_missions};
use vnplv_controller::{Isa, QEngine, StaticQNet, ViewBits, build_local_view, build_view_bits};

/// Every view layout: the v1 view, each motion channel alone and together.
fn layouts() -> impl Iterator<Item = ViewLayout> {
    (0..=ViewLayout::ALL_BITS).filter_map(ViewLayout::from_bits)
}

fn argmax(q: &[f32; 8]) -> usize {
    let mut best = 0;
    for i in 1..8 {
        if q[i] > q[best] {
            best = i;
        }
    }
    best
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn compare(family: Family, inputs: &[Vec<f32>], seed: u64) {
    let policy = common::random_policy(family, seed);
    let mut fast = policy.static_engine().unwrap();
    let mut tract = policy.tract_engine().unwrap();
    let (mut worst, mut argmax_diff, mut near_ties) = (0.0f32, 0, 0);
    for x in inputs {
        let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
        fast.q_values(x, &mut a).unwrap();
        tract.q_values(x, &mut b).unwrap();
        let scale = b.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
        for (u, v) in a.iter().zip(&b) {
            worst = worst.max((u - v).abs() / scale);
        }
        if argmax(&a) != argmax(&b) {
            // Only a tie within the tolerance may flip; count to make sure it never happens.
            argmax_diff += 1;
            let mut s = b;
            s.sort_by(|x, y| y.total_cmp(x));
            if (s[0] - s[1]).abs() <= 1e-4 * scale {
                near_ties += 1;
            }
        }
    }
    assert!(worst <= 1e-4, "{family:?}: max relative |ΔQ| {worst}");
    assert_eq!(
        argmax_diff, 0,
        "{family:?}: {argmax_diff} argmax differ ({near_ties} near ties)"
    );
}

#[test]
fn on_random_views() {
    for layout in layouts() {
        on_random_views_of(layout);
    }
}

fn on_random_views_of(layout: ViewLayout) {
    let mut r = Lcg(11 + u64::from(layout.bits()));
    let mut views = Vec::new();
    for k in 0..1_500 {
        // Dense random values, and random binary views of every density, the sparse ones
        // several times: the kernel skips the windows and taps they leave empty.
        let density = [0.0, 0.01, 0.05, 0.09, 0.1, 0.2, 0.4, 0.6, 0.8, 0.95][k % 10];
        let v: Vec<f32> = (0..layout.len())
            .map(|_| {
                if k % 3 == 0 {
                    r.next()
                } else if r.next() < density {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        views.push(v);
    }
    compare(Family::Vnplv(layout), &views, 21);
}

#[test]
fn on_real_halifax_views() {
    let planner = common::halifax();
    let missions = synthetic_missions(
        &planner,
        7_000,
        &WalkConfig {
            seed: 5,
            ..WalkConfig::default()
        },
    );
    for layout in [ViewLayout::SNAPSHOT, ViewLayout::DEFAULT] {
        let mut views = Vec::new();
        let mut marked = 0;
        for m in &missions {
            for o in &m.observations {
                let mut v = vec![0.0f32; layout.len()];
                build_local_view(planner.grid(), o, m.destination, layout, &mut v).unwrap();
                marked += v[3 * 2601..].iter().filter(|&&x| x == 1.0).count();
                views.push(v);
            }
        }
        assert!(views.len() >= 7_000);
        // The walk's contacts draw motion channels for the kernel to read.
        assert!(
            layout == ViewLayout::SNAPSHOT || marked > 10_000,
            "{marked} cells"
        );
        compare(Family::Vnplv(layout), &views, 22);
    }
}

#[test]
fn on_random_vvn_states() {
    let mut r = Lcg(3);
    let states: Vec<Vec<f32>> = (0..10_000)
        .map(|_| (0..4).map(|_| r.next() * 2.0 - 1.0).collect())
        .collect();
    compare(Family::Vvn, &states, 23);
}

#[test]
fn instruction_levels_agree_and_each_repeats_bit_for_bit() {
    for layout in [ViewLayout::SNAPSHOT, ViewLayout::DEFAULT] {
        instruction_levels_agree_on(layout);
    }
}

fn instruction_levels_agree_on(layout: ViewLayout) {
    let policy = common::random_policy(Family::Vnplv(layout), 9);
    let mut detected = policy.static_engine().unwrap();
    let mut again = policy.static_engine().unwrap();
    let mut portable = policy.static_engine().unwrap();
    if let StaticQNet::Vnplv(n) = portable.as_mut() {
        n.set_isa(Isa::portable());
    }
    let mut r = Lcg(4);
    for _ in 0..500 {
        let x: Vec<f32> = (0..layout.len())
            .map(|_| if r.next() < 0.3 { 1.0 } else { 0.0 })
            .collect();
        let (mut a, mut b, mut c) = ([0.0; 8], [0.0; 8], [0.0; 8]);
        detected.q_values(&x, &mut a).unwrap();
        again.q_values(&x, &mut b).unwrap();
        portable.q_values(&x, &mut c).unwrap();
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
        let scale = c.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
        for (u, v) in a.iter().zip(&c) {
            assert!((u - v).abs() <= 1e-5 * scale, "{a:?} vs portable {c:?}");
        }
        assert_eq!(argmax(&a), argmax(&c));
    }
}

/// The step hands the kernel the view as bits; the trainer and tract see its tensor. Both
/// must give the same Q-values bit for bit, with the shipped policy and a random one, and the
/// default (expanding) path of an engine without a bits reader must match its tensor path.
#[test]
fn the_kernel_reads_the_bits_as_it_reads_the_tensor() {
    let planner = common::halifax();
    let missions = synthetic_missions(
        &planner,
        3_000,
        &WalkConfig {
            seed: 8,
            ..WalkConfig::default()
        },
    );
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/halifax/policies/vnplv.onnx");
    let policies = [
        vnplv_controller::policy::load_policy(&shipped).unwrap(),
        common::random_policy(Family::VNPLV_V1, 31),
        common::random_policy(Family::Vnplv(ViewLayout::DEFAULT), 32),
    ];
    let mut views = 0;
    for policy in &policies {
        let layout = policy.family().view_layout().unwrap();
        let mut fast = policy.static_engine().unwrap();
        let mut tract = policy.tract_engine().unwrap();
        let mut tensor = vec![0.0f32; layout.len()];
        let mut bits = ViewBits::empty(layout);
        for (k, (m, o)) in missions
            .iter()
            .flat_map(|m| m.observations.iter().map(move |o| (m, o)))
            .enumerate()
        {
            let a =
                build_local_view(planner.grid(), o, m.destination, layout, &mut tensor).unwrap();
            let b = build_view_bits(planner.grid(), o, m.destination, layout, &mut bits).unwrap();
            assert_eq!(a, b);
            let (mut qt, mut qb) = ([0.0; 8], [0.0; 8]);
            fast.q_values(tensor.as_slice(), &mut qt).unwrap();
            fast.q_values_of_view(&bits, &mut qb).unwrap();
            assert_eq!(qt.map(f32::to_bits), qb.map(f32::to_bits), "view {k}");
            if k % 20 == 0 {
                tract.q_values(tensor.as_slice(), &mut qt).unwrap();
                tract.q_values_of_view(&bits, &mut qb).unwrap();
                assert_eq!(
                    qt.map(f32::to_bits),
                    qb.map(f32::to_bits),
                    "tract, view {k}"
                );
            }
            views += 1;
        }
    }
    assert!(views >= 9_000);
}
