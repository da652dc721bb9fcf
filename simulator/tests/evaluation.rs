//! Evaluation on the real Halifax map: the greedy reference arrives, traffic is counted,
//! runs are deterministic across runs and thread counts, bad traffic files are refused.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use rand::SeedableRng;
use vnplv_controller::traffic_shield::TrafficShield;
use vnplv_simulator::ais::{Track, TrafficFileError, read_ais, read_static};
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::eval::{EvalOptions, Report, report, run_missions};
use vnplv_simulator::mission::{BIN_TOLERANCE, BINS_DEG, Mission, sample_missions};
use vnplv_simulator::policy::{Greedy, RandomPolicy};
use vnplv_simulator::scene::{MapData, Scene};
use vnplv_simulator::traffic::{Traffic, TrafficContext, TrafficSource};

fn data() -> &'static MapData {
    static D: OnceLock<MapData> = OnceLock::new();
    D.get_or_init(|| {
        MapData::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax")).unwrap()
    })
}

fn paper_data() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/paper-halifax");
    p.join("static_vessels.csv").is_file().then_some(p)
}

fn greedy_run(
    scene: &Scene<'_>,
    source: &TrafficSource,
    missions: &[Mission],
    seed: u64,
    threads: usize,
    shield: Option<TrafficShield>,
) -> Report {
    let cfg = SimConfig::default();
    let step = cfg.cruise_mps * cfg.decision_s;
    let target = (cfg.target_radius_deg * f64::from(scene.metres_per_degree)) as f32;
    let opts = EvalOptions {
        seed,
        threads,
        record_obstacles: false,
    };
    let results = run_missions(
        scene,
        cfg,
        source,
        missions,
        || Greedy::new(scene, step, target).with_shield(shield),
        opts,
        &|_| {},
    )
    .unwrap();
    let bins: Vec<_> = BINS_DEG
        .iter()
        .map(|&b| vnplv_simulator::mission::BinFill {
            bin_deg: b,
            requested: missions.iter().filter(|m| m.bin_deg == b).count(),
            missions: missions.iter().filter(|m| m.bin_deg == b).count(),
        })
        .collect();
    report(seed, &bins, &results)
}

#[test]
fn missions_fill_every_bin_halifax_holds_within_tolerance() {
    let scene = data().scene().unwrap();
    let (missions, fills) = sample_missions(&scene, &BINS_DEG, 20, 3);
    for f in &fills {
        assert!(f.full(), "bin {} holds {} of 20", f.bin_deg, f.missions);
    }
    for m in &missions {
        let deg = f64::from(m.path_length_m) / f64::from(scene.metres_per_degree);
        assert!(
            (deg / m.bin_deg - 1.0).abs() <= BIN_TOLERANCE + 1e-9,
            "{deg} in bin {}",
            m.bin_deg
        );
        assert!(!scene.grid.is_land(m.origin[0], m.origin[1]));
    }
    assert_eq!(
        sample_missions(&scene, &BINS_DEG, 20, 3).0,
        missions,
        "same seed, same missions"
    );
    // A bin far past the map's longest water path cannot be filled, and says so.
    let (none, fills) = sample_missions(&scene, &[2.0], 3, 3);
    assert!(none.is_empty() && !fills[0].full());
}

#[test]
fn greedy_arrives_without_traffic_in_every_bin() {
    let scene = data().scene().unwrap();
    let (missions, _) = sample_missions(&scene, &BINS_DEG, 30, 11);
    let r = greedy_run(&scene, &TrafficSource::None, &missions, 11, 0, None);
    for b in &r.ratd_by_bin {
        assert!(b.ratd.unwrap() >= 96.0, "bin {}: {:?}", b.bin_deg, b);
    }
    assert_eq!(r.outcomes.obstacle, 0);
}

#[test]
fn random_traffic_is_met_and_counted() {
    let scene = data().scene().unwrap();
    let (missions, _) = sample_missions(&scene, &BINS_DEG[..3], 10, 5);
    let r = greedy_run(&scene, &TrafficSource::Random, &missions, 5, 0, None);
    assert!(
        r.outcomes.obstacle > 0,
        "greedy does not avoid: {:?}",
        r.outcomes
    );
    let o = r.outcomes;
    assert_eq!(
        o.arrive + o.land + o.obstacle + o.vanish + o.step_limit,
        missions.len()
    );
}

#[test]
fn shield_overrides_are_counted_only_where_a_shield_chose() {
    let scene = data().scene().unwrap();
    let (missions, _) = sample_missions(&scene, &BINS_DEG[..4], 6, 9);
    let shield = Some(SimConfig::default().traffic_shield());
    let on = greedy_run(&scene, &TrafficSource::Random, &missions, 9, 0, shield);
    let off = greedy_run(&scene, &TrafficSource::Random, &missions, 9, 0, None);
    let (s, o) = (on.shield_overrides, off.shield_overrides);
    assert_eq!(s.missions, missions.len() as u64);
    assert!(
        s.total > 0,
        "greedy among traffic was never overridden: {s:?}"
    );
    assert!(s.total < s.decisions, "{s:?}");
    let per_100 = 100.0 * s.total as f64 / s.decisions as f64;
    assert!(
        (s.per_100_decisions.unwrap() - per_100).abs() < 1e-9,
        "{s:?}"
    );
    let per_mission = s.total as f64 / s.missions as f64;
    assert!((s.per_mission.unwrap() - per_mission).abs() < 1e-9, "{s:?}");
    assert_eq!(o.total, 0, "no shield, no override: {o:?}");
    assert!(o.decisions > 0);
}

/// Regression: the shield trusted every contact to hold its course, and most collisions left
/// with it were vessels turning away from the shore into the follower's path.
#[test]
fn a_bin_holds_each_pair_once_and_none_the_trainer_sails() {
    // Drawn with replacement from one pool, the 0.32° bin sailed one mission twice and three
    // reversed in 100, and 13 of its missions were among the trainer's 200.
    use std::collections::HashSet;
    use vnplv_simulator::mission::sample_training_missions;
    let scene = data().scene().unwrap();
    let key = |m: &Mission| {
        let (a, b) = (m.origin.map(f32::to_bits), m.destination.map(f32::to_bits));
        (a.min(b), a.max(b))
    };
    let (train, _) = sample_training_missions(&scene, &BINS_DEG, 200, 1 ^ 0x7EA1_7EA1_0000_0000);
    let trained: HashSet<_> = train.iter().map(key).collect();
    for seed in [1, 7] {
        let (missions, fills) = sample_missions(&scene, &BINS_DEG, 100, seed);
        assert!(fills.iter().all(|f| f.missions == 100), "{fills:?}");
        let mut seen = HashSet::new();
        for m in &missions {
            assert!(
                seen.insert((m.bin_deg.to_bits(), key(m))),
                "mission {} twice",
                m.id
            );
            assert!(!trained.contains(&key(m)), "mission {} is trained on", m.id);
        }
    }
}

#[test]
fn random_traffic_of_a_short_mission_does_not_start_on_its_destination() {
    // A place along the route was clamped to its end: on a route shorter than the 2.5 km the
    // traffic is spread over, 78 % of the 0.01° bin's vessels started within 300 m of the
    // destination.
    use rand::SeedableRng;
    use vnplv_simulator::traffic::{Traffic, TrafficContext, dist};
    let scene = data().scene().unwrap();
    let cfg = SimConfig::default().traffic;
    let (missions, _) = sample_missions(&scene, &BINS_DEG[..1], 30, 1);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let (mut near, mut placed) = (0, 0);
    for m in &missions {
        let route = [m.origin, m.destination];
        let ctx = TrafficContext {
            grid: &scene.grid,
            route_ahead: &route,
            vessel: m.origin,
        };
        let mut traffic = Traffic::default();
        traffic.reset(&TrafficSource::Random, &cfg, ctx, &mut rng);
        for v in traffic.vessels.iter().filter(|v| v.active) {
            placed += 1;
            near += usize::from(dist(v.position, m.destination) < 300.0);
        }
    }
    assert!(placed > 100, "{placed} vessels placed");
    // Spread evenly along 2.5 km of the route and its last leg carried on, about a quarter.
    assert!(
        near * 2 < placed,
        "{near} of {placed} within 300 m of the destination"
    );
}

#[test]
fn the_onboard_controllers_own_shield_is_the_one_evaluated() {
    // `vnplv-controller` takes its shield from `ControllerConfig::for_map`; eval and run give
    // the controller the simulator's. The onboard one assumed the map's 0.001° a decision
    // (4.7 m/s at Halifax) instead of the vessel's 5 m/s, and a rounded turn rate, so the
    // controller users deploy kept clear of traffic otherwise than the one measured.
    let scene = data().scene().unwrap();
    let onboard = vnplv_controller::ControllerConfig::for_map(&scene.grid).traffic_shield;
    assert_eq!(onboard, Some(SimConfig::default().traffic_shield()));
}

#[test]
fn the_shield_keeps_clear_of_vessels_turning_at_the_shore() {
    let scene = data().scene().unwrap();
    let (missions, _) = sample_missions(&scene, &BINS_DEG[4..], 20, 7);
    let shield = SimConfig::default().traffic_shield();
    let trusting = TrafficShield {
        turn_lookahead_s: 0.0,
        ..shield
    };
    let run = |s| greedy_run(&scene, &TrafficSource::Random, &missions, 7, 0, Some(s)).outcomes;
    let (wary, trusted) = (run(shield), run(trusting));
    assert!(
        trusted.obstacle >= 5 && wary.obstacle * 3 <= trusted.obstacle,
        "turn model {wary:?}, none {trusted:?}"
    );
    assert!(wary.arrive > trusted.arrive, "{wary:?} vs {trusted:?}");
}

/// Digest of `trajectories_are_deterministic_across_runs_and_threads`' evaluation (last changed
/// on purpose when the mask's corridor check came to look across its ends, where a shore
/// cell's corner could reach in unseen).
const GOLDEN: &str = "f377c4d05c7c7944";

/// Golden: the digest of a fixed evaluation, the same in two runs and on one or two workers.
#[test]
fn trajectories_are_deterministic_across_runs_and_threads() {
    let scene = data().scene().unwrap();
    let (missions, _) = sample_missions(&scene, &BINS_DEG, 2, 42);
    let a = greedy_run(&scene, &TrafficSource::Random, &missions, 42, 1, None);
    let b = greedy_run(&scene, &TrafficSource::Random, &missions, 42, 2, None);
    let c = greedy_run(&scene, &TrafficSource::Random, &missions, 42, 2, None);
    assert_eq!(a.digest, b.digest);
    assert_eq!(b.digest, c.digest);
    assert_eq!(
        a.digest, GOLDEN,
        "the dynamics changed: if on purpose, update GOLDEN"
    );
    assert_eq!(a, b);
    let other = greedy_run(&scene, &TrafficSource::Random, &missions, 43, 2, None);
    assert_ne!(a.digest, other.digest, "the seed drives the traffic");
    let cfg = SimConfig::default();
    let opts = EvalOptions {
        seed: 42,
        threads: 2,
        record_obstacles: false,
    };
    let rnd = |threads| {
        let r = run_missions(
            &scene,
            cfg,
            &TrafficSource::None,
            &missions,
            || RandomPolicy::new(42),
            EvalOptions { threads, ..opts },
            &|_| {},
        )
        .unwrap();
        vnplv_simulator::eval::digest(&r)
    };
    assert_eq!(rnd(1), rnd(2));
}

#[test]
fn the_papers_scenario_loads_and_sails() {
    let Some(dir) = paper_data() else {
        eprintln!("skipped: ../shared/data/paper-halifax is not beside the workspace");
        return;
    };
    let scene = data().scene().unwrap();
    let bbox = scene.grid.header().bbox;
    let statics = read_static(
        &dir.join("static_vessels.csv"),
        &scene.frame,
        bbox,
        scene.metres_per_degree,
    )
    .unwrap();
    assert_eq!(statics.len(), 34);
    assert!(
        statics.iter().all(|s| (15.0..25.0).contains(&s.radius)),
        "0.00019 deg is about 18 m"
    );
    let tracks = read_ais(&dir.join("ais_ferry_simple.csv"), &scene.frame, bbox).unwrap();
    assert_eq!(tracks.len(), 1);
    assert_eq!(tracks[0].mmsi, 316_038_739);
    assert!(tracks[0].points.len() > 40);
    let source = TrafficSource::Replay {
        statics,
        tracks,
        track_radius_m: 20.0,
    };
    let (missions, _) = sample_missions(&scene, &BINS_DEG[..2], 5, 1);
    let r = greedy_run(&scene, &source, &missions, 1, 0, None);
    assert_eq!(r.outcomes.land, 0);
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("vnplv-sim-{}-{name}", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_rare_bin_is_filled_from_every_pair_it_holds_not_left_short() {
    // About one random pair in 1,700 lies in Halifax's 0.32° bin: with one mission a bin, 1
    // seed in 11 found none in its draws and reported a map that holds none, and 600 a bin
    // stopped at 502 of the 546 pairs it holds.
    let scene = data().scene().unwrap();
    for seed in [6, 23] {
        let (missions, fills) = sample_missions(&scene, &[0.32], 1, seed);
        assert_eq!((missions.len(), fills[0].missions), (1, 1), "seed {seed}");
    }
    let (missions, fills) = sample_missions(&scene, &[0.32], 600, 1);
    assert_eq!(fills[0].missions, 546);
    let mut pairs: Vec<_> = missions
        .iter()
        .map(|m| {
            let (a, b) = (m.origin.map(f32::to_bits), m.destination.map(f32::to_bits));
            if a < b { (a, b) } else { (b, a) }
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    assert_eq!(pairs.len(), 546, "each pair once");
    assert_eq!(
        sample_missions(&scene, &[0.32], 600, 1).0,
        missions,
        "seeded"
    );
}

#[test]
fn a_random_vessel_that_stood_still_looks_for_a_heading_again() {
    // One that found no water heading was given speed 0, and the way ahead of a standing
    // vessel is always clear: it stayed parked until it was despawned.
    let scene = data().scene().unwrap();
    let (missions, _) = sample_missions(&scene, &BINS_DEG[2..3], 1, 1);
    let here = missions[0].origin;
    let ctx = TrafficContext {
        grid: &scene.grid,
        route_ahead: &[here, missions[0].destination],
        vessel: here,
    };
    let cfg = SimConfig::default().traffic;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let mut traffic = Traffic::default();
    traffic.reset(&TrafficSource::Random, &cfg, ctx, &mut rng);
    let parked = traffic.vessels.iter().position(|v| v.active).unwrap();
    traffic.vessels[parked].velocity = [0.0, 0.0];
    traffic.decide(&TrafficSource::Random, &cfg, ctx, &mut rng);
    let v = traffic.vessels[parked].velocity;
    assert!(v[0].hypot(v[1]) >= cfg.speed_mps[0], "{v:?}");
}

#[test]
fn a_vessel_first_reported_later_is_not_on_the_water_until_then() {
    // Before its first report a track was replayed on its mirror image: a day's AIS file put
    // the whole day's vessels out at once.
    let scene = data().scene().unwrap();
    let track = |mmsi, from: f64| Track {
        mmsi,
        points: vec![(from, [0.0, 0.0]), (from + 60.0, [300.0, 0.0])],
    };
    let source = TrafficSource::Replay {
        statics: Vec::new(),
        tracks: vec![track(1, 0.0), track(2, 600.0)],
        track_radius_m: 20.0,
    };
    let ctx = TrafficContext {
        grid: &scene.grid,
        route_ahead: &[],
        vessel: [0.0, 0.0],
    };
    let mut traffic = Traffic::default();
    let cfg = SimConfig::default().traffic;
    traffic.reset(
        &source,
        &cfg,
        ctx,
        &mut rand_pcg::Pcg64Mcg::seed_from_u64(1),
    );
    let active = |t: &Traffic| t.vessels.iter().map(|v| v.active).collect::<Vec<_>>();
    assert_eq!(active(&traffic), [true, false]);
    traffic.advance(&source, 599.0, 1.0);
    assert_eq!(active(&traffic), [true, false]);
    traffic.advance(&source, 630.0, 31.0);
    assert_eq!(active(&traffic), [true, true]);
    assert_eq!(traffic.vessels[1].position, [150.0, 0.0]);
}

#[test]
fn an_ais_report_of_position_not_available_is_skipped_not_refused() {
    // AIS gives longitude 181 and latitude 91 for "not available": one such report refused
    // the whole file.
    let scene = data().scene().unwrap();
    let bbox = scene.grid.header().bbox;
    let csv = scratch(
        "na.csv",
        "mmsi,event_time,x,y\n1,2019-03-07T14:04:56Z,-63.57,44.65\n1,2019-03-07T14:05:56Z,181,91\n1,2019-03-07T14:06:56+00:00,-63.57,44.66\n",
    );
    let tracks = read_ais(&csv, &scene.frame, bbox).unwrap();
    assert_eq!(tracks.len(), 1);
    assert_eq!(tracks[0].points.len(), 2);
    assert_eq!(tracks[0].points[1].0, 120.0);
}

#[test]
fn an_ais_track_that_jumps_faster_than_any_vessel_is_refused_with_the_line() {
    // 0.01° of latitude (1.1 km) in 10 s is 111 m/s: replayed, the hull crossed the harbour
    // between two ticks. The reports are out of time order in the file, as a feed's can be.
    let scene = data().scene().unwrap();
    let bbox = scene.grid.header().bbox;
    let jump = scratch(
        "jump.csv",
        "mmsi,event_time,x,y\n7,2019-03-07T14:05:06Z,-63.57,44.66\n7,2019-03-07T14:04:56Z,-63.57,44.65\n",
    );
    let err = read_ais(&jump, &scene.frame, bbox).unwrap_err();
    assert!(
        matches!(err, TrafficFileError::BadRow { line: 2, .. }),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("mmsi 7") && msg.contains("line 3") && msg.contains("111 m/s"),
        "{msg}"
    );
    // The same two reports ten minutes apart are a ferry's 1.9 m/s.
    let slow = scratch(
        "slow.csv",
        "mmsi,event_time,x,y\n7,2019-03-07T14:14:56Z,-63.57,44.66\n7,2019-03-07T14:04:56Z,-63.57,44.65\n",
    );
    assert_eq!(
        read_ais(&slow, &scene.frame, bbox).unwrap()[0].points.len(),
        2
    );
    // Two receivers' reports 0.2 s and 11 m apart are jitter, not 55 m/s.
    let jitter = scratch(
        "jitter.csv",
        "mmsi,event_time,x,y\n7,2019-03-07T14:04:56.0Z,-63.57,44.65\n7,2019-03-07T14:04:56.2Z,-63.57,44.6501\n",
    );
    let tracks = read_ais(&jitter, &scene.frame, bbox).unwrap();
    assert_eq!(tracks[0].points.len(), 2);
    for p in [jump, slow, jitter] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn bad_traffic_files_are_refused_with_the_line() {
    let scene = data().scene().unwrap();
    let bbox = scene.grid.header().bbox;
    let f = &scene.frame;
    let bad_time = scratch(
        "t.csv",
        "mmsi,event_time,x,y\n1,2019-03-07T14:04:56Z,-63.57,44.65\n1,tuesday,-63.57,44.66\n",
    );
    assert!(matches!(
        read_ais(&bad_time, f, bbox),
        Err(TrafficFileError::BadRow { line: 3, .. })
    ));
    let short = scratch("s.csv", "mmsi,event_time,x,y\n1,2019-03-07T14:04:56Z\n");
    assert!(matches!(
        read_ais(&short, f, bbox),
        Err(TrafficFileError::BadRow { line: 2, .. })
    ));
    let outside = scratch(
        "o.csv",
        "mmsi,event_time,x,y\n1,2019-03-07T14:04:56Z,10.0,10.0\n",
    );
    assert!(matches!(
        read_ais(&outside, f, bbox),
        Err(TrafficFileError::OutsideMap(_))
    ));
    let empty = scratch("e.csv", "mmsi,event_time,x,y\n");
    assert!(matches!(
        read_ais(&empty, f, bbox),
        Err(TrafficFileError::Empty(_))
    ));
    assert!(matches!(
        read_ais(Path::new("/nonexistent.csv"), f, bbox),
        Err(TrafficFileError::Io { .. })
    ));
    let neg = scratch("n.csv", "id,lon,lat,radius_deg\n0,-63.57,44.65,-1\n");
    assert!(matches!(
        read_static(&neg, f, bbox, 94_000.0),
        Err(TrafficFileError::BadRow { line: 2, .. })
    ));
    let msg = read_ais(&bad_time, f, bbox).unwrap_err().to_string();
    assert!(msg.contains(":3:") && msg.contains("ISO 8601"), "{msg}");
    for p in [bad_time, short, outside, empty, neg] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn a_bin_asked_for_more_than_it_holds_is_reported_short_with_what_it_holds() {
    // Each pair is drawn once, so a bin cannot give more missions than it has pairs; it is
    // told short instead. (Its draw stops after `MAX_DRY_TRIES` draws without a new pair:
    // without that, this request spent its whole budget of 4,000 tries a mission, about 20
    // times this test's time; a timing is no test, so only the report is asserted.)
    let scene = data().scene().unwrap();
    let (missions, fills) = sample_missions(&scene, &BINS_DEG[5..], 5_000, 1);
    assert!(
        fills[0].missions < 5_000 && fills[0].missions > 400,
        "{fills:?}"
    );
    assert_eq!(missions.len(), fills[0].missions);
}

#[test]
fn bench_sim_counts_only_the_physics_steps_a_mission_ending_decision_ran() {
    // Physics steps/s was decisions/s × substeps, though the decision that ends a mission stops
    // at the step that ended it.
    let scene = data().scene().unwrap();
    let b = vnplv_simulator::bench::bench_sim(&scene, 0, 500, 1).unwrap();
    let per_decision = b.physics_steps_per_s / b.decisions_per_s;
    let substeps = f64::from(b.substeps);
    assert!(
        per_decision < substeps - 1e-9 && per_decision > substeps - 1.0,
        "{per_decision} physics steps a decision, of {substeps}"
    );
}
