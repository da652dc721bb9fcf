//! One physics step and one decision on Halifax with 20 random vessels:
//! `cargo bench -p vnplv-simulator --bench step`.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use vnplv_interfaces::Action;
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::env::Env;
use vnplv_simulator::mission::sample_missions;
use vnplv_simulator::scene::MapData;
use vnplv_simulator::traffic::TrafficSource;

fn steps(c: &mut Criterion) {
    let data = MapData::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax"))
        .expect("data/halifax");
    let scene = data.scene().expect("scene");
    let (missions, _) = sample_missions(&scene, &[0.16], 1, 3);
    let m = &missions[0];
    for (name, substeps) in [
        ("physics_step_20_obstacles", 1u32),
        ("decision_20_obstacles", 10),
    ] {
        let mut cfg = SimConfig::default();
        cfg.traffic.count = 20;
        // One physics step is a decision of one 2 s substep.
        cfg.decision_s = cfg.dt() * substeps as f32;
        cfg.substeps = substeps;
        cfg.max_steps_per_episode = u32::MAX;
        let mut env = Env::new(&scene, cfg, TrafficSource::Random);
        env.reset(m, 1).expect("reset");
        c.bench_function(name, |b| {
            b.iter(|| {
                // All-stop keeps the vessel afloat in open water for as long as the bench runs.
                if env.end().is_some() {
                    env.reset(m, 1).expect("reset");
                }
                black_box(env.step(black_box(None::<Action>)))
            })
        });
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
