//! Criterion benches of each stage of the step, on realistic Halifax observations, for a
//! network of the default view layout (the v1 view's builder beside it):
//! `cargo bench -p vnplv-controller --features std --bench stages`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vnplv_controller::action_choice::{choose, safe_actions};
use vnplv_controller::interfaces::local_view::ViewLayout;
use vnplv_controller::interfaces::{LandGrid, Observation, RoutePlanner, WaypointTable};
use vnplv_controller::network::Family;
use vnplv_controller::onnx_writer::{random_tensors, write_onnx};
use vnplv_controller::policy::Policy;
use vnplv_controller::synthetic_walk::{WalkConfig, synthetic_missions};
use vnplv_controller::{
    Controller, ControllerConfig, Isa, QEngine, StaticQNet, ViewBits, build_local_view,
    build_view_bits, shadow_goal,
};

fn stages(c: &mut Criterion) {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/halifax");
    let map = std::fs::read(data.join("map.bin")).unwrap();
    let table = std::fs::read(data.join("waypoints.bin")).unwrap();
    let grid = LandGrid::from_bytes(&map).unwrap();
    let planner = RoutePlanner::new(WaypointTable::from_bytes(&table).unwrap(), grid).unwrap();
    let missions = synthetic_missions(&planner, 2_000, &WalkConfig::default());
    let obs: Vec<Observation> = missions
        .iter()
        .flat_map(|m| m.observations.iter().copied())
        .collect();
    let goals: Vec<[f32; 2]> = missions
        .iter()
        .flat_map(|m| m.observations.iter().map(move |_| m.destination))
        .collect();
    let layout = ViewLayout::DEFAULT;
    let family = Family::Vnplv(layout);
    let policy =
        Policy::from_onnx(write_onnx(family, &random_tensors(family, 1)).unwrap()).unwrap();
    let mut views = vec![vec![0.0f32; layout.len()]; obs.len()];
    for ((o, g), v) in obs.iter().zip(&goals).zip(views.iter_mut()) {
        build_local_view(&grid, o, *g, layout, v).unwrap();
    }
    let mut i = 0;
    let mut next = || {
        i = (i + 1) % obs.len();
        i
    };

    let mut out = vec![0.0f32; layout.len()];
    c.bench_function("shadow_goal", |b| {
        b.iter(|| {
            let k = next();
            let cell = grid
                .cell_at(obs[k].position[0], obs[k].position[1])
                .unwrap();
            black_box(shadow_goal(&grid, cell, goals[k]))
        })
    });
    c.bench_function("local_view", |b| {
        b.iter(|| {
            let k = next();
            black_box(build_local_view(&grid, &obs[k], goals[k], layout, &mut out).unwrap())
        })
    });
    for (name, l) in [
        ("local_view_bits", layout),
        ("local_view_bits_v1", ViewLayout::SNAPSHOT),
    ] {
        let mut bits_out = ViewBits::empty(l);
        c.bench_function(name, |b| {
            b.iter(|| {
                let k = next();
                black_box(build_view_bits(&grid, &obs[k], goals[k], l, &mut bits_out).unwrap())
            })
        });
    }
    c.bench_function("safety_mask", |b| {
        b.iter(|| black_box(safe_actions(&grid, obs[next()].position, 94.0)))
    });
    let mut q = [0.0f32; 8];
    for (name, isa) in [
        ("q_static_portable", Some(Isa::portable())),
        ("q_static_detected", None),
    ] {
        let mut net = policy.static_engine().unwrap();
        if let (Some(isa), StaticQNet::Vnplv(n)) = (isa, net.as_mut()) {
            n.set_isa(isa);
        }
        c.bench_function(name, |b| {
            b.iter(|| {
                net.q_values(&views[next()], &mut q).unwrap();
                black_box(q)
            })
        });
    }
    let bits: Vec<ViewBits> = obs
        .iter()
        .zip(&goals)
        .map(|(o, g)| {
            let mut v = ViewBits::empty(layout);
            build_view_bits(&grid, o, *g, layout, &mut v).unwrap();
            v
        })
        .collect();
    let mut net = policy.static_engine().unwrap();
    c.bench_function("q_static_bits", |b| {
        b.iter(|| {
            net.q_values_of_view(&bits[next()], &mut q).unwrap();
            black_box(q)
        })
    });
    let mut tract = policy.tract_engine().unwrap();
    c.bench_function("q_tract", |b| {
        b.iter(|| {
            tract.q_values(&views[next()], &mut q).unwrap();
            black_box(q)
        })
    });
    let allowed = [true, false, true, true, false, true, true, true];
    c.bench_function("argmax", |b| {
        b.iter(|| black_box(choose(black_box(&q), &allowed)))
    });
    let config = ControllerConfig::for_map(&grid);
    let mut ctl = Controller::<_>::new(planner, policy.static_engine().unwrap(), config).unwrap();
    let mut tick = 0u64;
    c.bench_function("step_static", |b| {
        b.iter(|| {
            let k = next();
            tick += 1;
            let o = Observation { tick, ..obs[k] };
            black_box(ctl.step(&o))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = stages
}
criterion_main!(benches);
