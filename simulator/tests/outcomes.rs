//! The five ends of a plan, each provoked on the real Halifax map and checked for the right
//! outcome on the right step.

use std::path::PathBuf;
use std::sync::OnceLock;

use vnplv_interfaces::{Action, EpisodeEnd, Outcome};
use vnplv_simulator::ais::StaticVessel;
use vnplv_simulator::config::SimConfig;
use vnplv_simulator::env::{Env, ROUTE_CAPACITY, ReplanError, ResetError, StepError};
use vnplv_simulator::mission::Mission;
use vnplv_simulator::scene::{MapData, Scene};
use vnplv_simulator::traffic::TrafficSource;

fn data() -> &'static MapData {
    static D: OnceLock<MapData> = OnceLock::new();
    D.get_or_init(|| {
        MapData::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/halifax")).unwrap()
    })
}

/// The planner's water node nearest a lon/lat.
fn water_node(scene: &Scene<'_>, lon: f64, lat: f64) -> [f32; 2] {
    let p = scene.frame.to_local(vnplv_interfaces::LonLat { lon, lat });
    let i = scene.planner.snap([p.x as f32, p.y as f32], None).unwrap();
    let n = scene.planner.table().node(i);
    [n.x, n.y]
}

/// A node of open water in the middle of Bedford Basin, and a neighbour of it.
fn basin(scene: &Scene<'_>) -> ([f32; 2], [f32; 2]) {
    let t = scene.planner.table();
    let f = scene.frame;
    let p = f.to_local(vnplv_interfaces::LonLat {
        lon: -63.645,
        lat: 44.70,
    });
    let i = scene.planner.snap([p.x as f32, p.y as f32], None).unwrap();
    let n = t.node(i);
    // The node of the next lattice cell east, one of its neighbours.
    let j = t
        .node_at(i32::from(n.col) + 1, i32::from(n.row))
        .filter(|&j| t.neighbours(i).any(|k| k == j))
        .unwrap();
    let m = t.node(j);
    ([n.x, n.y], [m.x, m.y])
}

fn mission(origin: [f32; 2], goals: Vec<[f32; 2]>) -> Mission {
    Mission {
        id: 7,
        origin,
        destination: *goals.last().unwrap(),
        bin_deg: 0.0,
        path_length_m: 0.0,
        goals: Some(goals),
    }
}

/// First raster land along a ray, metres from its start.
fn land_along(scene: &Scene<'_>, p: [f32; 2], a: Action) -> f32 {
    let (ux, uy) = a.unit();
    (0..20_000)
        .map(|k| k as f32)
        .find(|&d| scene.grid.is_land(p[0] + ux * d, p[1] + uy * d))
        .unwrap()
}

#[test]
fn sailing_into_land_hits_land_where_the_land_is() {
    let scene = data().scene().unwrap();
    let (o, n) = basin(&scene);
    // West across the basin to its shore, away from a goal just east.
    let d = land_along(&scene, o, Action::W);
    let mut env = Env::new(&scene, SimConfig::default(), TrafficSource::None);
    env.reset(&mission(o, vec![n]), 1).unwrap();
    let mut last = None;
    for k in 1..=200u32 {
        let r = env.step(Some(Action::W)).unwrap();
        if r.end.is_some() {
            last = Some((k, r));
            break;
        }
    }
    let (k, r) = last.expect("an end");
    assert_eq!(r.outcome, Outcome::HitLand);
    assert_eq!(r.end, Some(EpisodeEnd::HitLand));
    let travelled = o[0] - r.observation.position[0];
    // The polygon starts within a cell beyond the raster's first land point.
    assert!(
        (d - 2.0..d + 30.0).contains(&travelled),
        "hit after {travelled} m, land at {d} m"
    );
    // 100 m a decision at cruise, the first one spent getting under way.
    let expected = ((d + 25.0) / 100.0).ceil() as u32;
    assert!(
        (expected.saturating_sub(1)..=expected + 1).contains(&k),
        "step {k}, expected about {expected}"
    );
    assert_eq!(
        env.step(Some(Action::W)),
        Err(StepError::Ended(EpisodeEnd::HitLand))
    );
}

#[test]
fn sailing_into_a_vessel_hits_the_obstacle() {
    let scene = data().scene().unwrap();
    let (o, _) = basin(&scene);
    let target = [o[0] + 450.0, o[1]];
    assert!(
        scene
            .grid
            .segment_is_water((o[0], o[1]), (target[0] + 400.0, target[1]))
    );
    let source = TrafficSource::Replay {
        statics: vec![StaticVessel {
            position: target,
            radius: 20.0,
        }],
        tracks: vec![],
        track_radius_m: 20.0,
    };
    let mut env = Env::new(&scene, SimConfig::default(), source);
    env.reset(&mission(o, vec![[o[0] + 900.0, o[1]]]), 1)
        .unwrap();
    let mut k = 0;
    let r = loop {
        k += 1;
        let r = env.step(Some(Action::E)).unwrap();
        if r.end.is_some() {
            break r;
        }
    };
    assert_eq!(
        (r.outcome, r.end),
        (Outcome::HitObstacle, Some(EpisodeEnd::HitObstacle))
    );
    let gap = target[0] - r.observation.position[0];
    assert!(
        (25.0..=35.0).contains(&gap),
        "hulls touch at 30 m between centres, gap {gap}"
    );
    assert!((4..=6).contains(&k), "step {k}");
    assert_eq!(r.observation.contact_count, 1);
}

#[test]
fn a_hit_is_told_on_the_decision_whose_move_makes_it() {
    // rapier finds contacts at the start of a step, so those read after it are of the
    // positions before it: in 47 of 420 collisions the hulls overlapped at the end of a
    // decision told Normal, the hit (and its reward) put on the next one.
    use vnplv_simulator::mission::{BINS_DEG, sample_missions};
    use vnplv_simulator::policy::{Greedy, Policy};
    let scene = data().scene().unwrap();
    let cfg = SimConfig::default();
    let step_m = cfg.cruise_mps * cfg.decision_s;
    let target_m = (cfg.target_radius_deg * f64::from(scene.metres_per_degree)) as f32;
    let (missions, _) = sample_missions(&scene, &BINS_DEG[..3], 20, 1);
    let (mut hits, mut overlaps) = (0, 0);
    for m in &missions {
        let mut env = Env::new(&scene, cfg, TrafficSource::Random);
        let mut obs = env.reset(m, u64::from(m.id)).unwrap();
        let mut greedy = Greedy::new(&scene, step_m, target_m);
        greedy.begin(m, &obs);
        loop {
            let r = env.step(greedy.act(&obs)).unwrap();
            obs = r.observation;
            let p = obs.position;
            let touching = obs.contacts().iter().any(|c| {
                let d = (p[0] - c.position[0]).hypot(p[1] - c.position[1]);
                d < cfg.vessel_radius_m + c.radius
            });
            hits += usize::from(r.outcome == Outcome::HitObstacle);
            overlaps += usize::from(touching && r.outcome == Outcome::Normal);
            if r.end.is_some() {
                break;
            }
        }
    }
    assert!(hits >= 10, "{hits} collisions: too few to judge");
    assert_eq!(
        overlaps, 0,
        "{overlaps} decisions told Normal with hulls overlapping"
    );
}

#[test]
fn a_mission_arrives_through_its_goals() {
    let scene = data().scene().unwrap();
    let (o, n) = basin(&scene);
    let mid = [(o[0] + n[0]) / 2.0, (o[1] + n[1]) / 2.0 + 300.0];
    let mut env = Env::new(&scene, SimConfig::default(), TrafficSource::None);
    env.reset(&mission(o, vec![mid, n]), 1).unwrap();
    let mut outcomes = Vec::new();
    for _ in 0..40 {
        let p = env.observe().position;
        let g = env.goals()[env.goal_index()];
        let a = best_move(p, g);
        let r = env.step(Some(a)).unwrap();
        outcomes.push(r.outcome);
        if r.end.is_some() {
            assert_eq!(r.end, Some(EpisodeEnd::Arrived));
            assert_eq!(r.reward, 5.0);
            break;
        }
    }
    assert_eq!(
        outcomes.iter().filter(|o| **o == Outcome::Arrive).count(),
        2,
        "{outcomes:?}"
    );
    assert_eq!(env.end(), Some(EpisodeEnd::Arrived));
}

/// Regression: a controller restarted mid-mission replans from where the vessel is, and its
/// route may pass one of the simulator's intermediary goals by; the vessel then sat at the
/// destination until the step limit (loop_faults saw 5 of 6 missions arrive).
#[test]
fn reaching_the_destination_arrives_with_an_intermediary_goal_passed_by() {
    let scene = data().scene().unwrap();
    let (o, n) = basin(&scene);
    // An intermediary goal well off the straight line, which the vessel never goes near.
    let aside = [(o[0] + n[0]) / 2.0, (o[1] + n[1]) / 2.0 + 400.0];
    let mut env = Env::new(&scene, SimConfig::default(), TrafficSource::None);
    env.reset(&mission(o, vec![aside, n]), 1).unwrap();
    assert_eq!(sail(&mut env, 40, |_| n), Some(EpisodeEnd::Arrived));
    assert_eq!(env.goal_index(), 1);
}

/// Sails the best move toward `to(env)` each decision until the plan ends, at most `steps`
/// decisions; how it ended, if it did.
fn sail(env: &mut Env<'_>, steps: usize, to: impl Fn(&Env<'_>) -> [f32; 2]) -> Option<EpisodeEnd> {
    for _ in 0..steps {
        let a = best_move(env.position(), to(env));
        let end = env.step(Some(a)).unwrap().end;
        if end.is_some() {
            return end;
        }
    }
    None
}

fn best_move(p: [f32; 2], g: [f32; 2]) -> Action {
    let (dx, dy) = (g[0] - p[0], g[1] - p[1]);
    *Action::ALL
        .iter()
        .max_by(|a, b| {
            let (ax, ay) = a.unit();
            let (bx, by) = b.unit();
            (ax * dx + ay * dy).total_cmp(&(bx * dx + by * dy))
        })
        .unwrap()
}

#[test]
fn sailing_away_vanishes_the_target() {
    let scene = data().scene().unwrap();
    let cfg = SimConfig::default();
    // North-west up the basin's long axis, away from a goal 300 m to the south-east.
    let o = water_node(&scene, -63.625, 44.685);
    let goal = [o[0] + 212.0, o[1] - 212.0];
    let vanish = (cfg.vanish_deg * f64::from(scene.metres_per_degree)) as f32;
    let room = land_along(&scene, o, Action::NW);
    assert!(
        room > vanish - 250.0,
        "basin too small for the test: {room} m of {vanish}"
    );
    let mut env = Env::new(
        &scene,
        SimConfig {
            vanish_deg: 0.02,
            ..cfg
        },
        TrafficSource::None,
    );
    env.reset(&mission(o, vec![goal]), 1).unwrap();
    let vanish = (0.02 * f64::from(scene.metres_per_degree)) as f32;
    for _ in 0..100 {
        let r = env.step(Some(Action::NW)).unwrap();
        if let Some(e) = r.end {
            assert_eq!((r.outcome, e), (Outcome::Vanish, EpisodeEnd::Vanished));
            let d =
                (r.observation.position[0] - goal[0]).hypot(r.observation.position[1] - goal[1]);
            assert!(
                (vanish..vanish + 110.0).contains(&d),
                "vanished at {d} m, threshold {vanish}"
            );
            assert_eq!(r.reward, -5.0);
            return;
        }
    }
    panic!("never vanished");
}

#[test]
fn holding_still_runs_out_of_steps() {
    let scene = data().scene().unwrap();
    let (o, n) = basin(&scene);
    let cfg = SimConfig::default();
    let mut env = Env::new(&scene, cfg, TrafficSource::None);
    env.reset(&mission(o, vec![n]), 1).unwrap();
    for k in 1..=cfg.max_steps_per_episode {
        let r = env.step(None).unwrap();
        assert_eq!(r.outcome, Outcome::Normal);
        assert_eq!(r.end.is_some(), k == cfg.max_steps_per_episode, "step {k}");
        assert!(
            (r.reward + cfg.reward.kappa).abs() < 1e-3,
            "standing still costs kappa: {}",
            r.reward
        );
    }
    assert_eq!(env.end(), Some(EpisodeEnd::StepLimit));
}

/// A planner's leg longer than the paper's 100 decisions can sail (an open-water leg of a
/// coarse table, as `data/halifax-wide`'s) was cut short by the step limit, though it sailed
/// straight at its goal; the limit now grows to twice the decisions the leg takes.
#[test]
fn a_leg_longer_than_the_step_limit_sails_is_given_twice_its_decisions() {
    let scene = data().scene().unwrap();
    let origin = water_node(&scene, -63.645, 44.70);
    let t = scene.planner.table();
    let far = |i| {
        let n = t.node(i);
        ((n.x - origin[0]).powi(2) + (n.y - origin[1]).powi(2)).sqrt()
    };
    // A water node 6–9 km off: more than the 100 decisions of 100 m sail, there and back.
    let i = (0..t.node_count())
        .find(|&i| (6_000.0..9_000.0).contains(&far(i)))
        .unwrap();
    let (goal, d) = ([t.node(i).x, t.node(i).y], far(i));
    let cfg = SimConfig::default();
    let per_decision = cfg.cruise_mps * cfg.decision_s;
    let limit = (2.0 * d / per_decision).ceil() as u32;
    assert!(
        limit > cfg.max_steps_per_episode,
        "a leg of {d} m fits the limit"
    );
    let mut env = Env::new(&scene, cfg, TrafficSource::None);
    env.reset(&mission(origin, vec![goal]), 1).unwrap();
    for k in 1..=limit {
        let r = env.step(None).unwrap();
        assert_eq!(r.end.is_some(), k == limit, "step {k} of {limit}");
        if let Some(end) = r.end {
            assert_eq!(end, EpisodeEnd::StepLimit);
        }
    }
}

#[test]
fn missions_on_land_are_refused() {
    let scene = data().scene().unwrap();
    let (o, _) = basin(&scene);
    let land = {
        let p = scene.frame.to_local(vnplv_interfaces::LonLat {
            lon: -63.68,
            lat: 44.60,
        });
        [p.x as f32, p.y as f32]
    };
    let mut env = Env::new(&scene, SimConfig::default(), TrafficSource::None);
    assert_eq!(env.step(None), Err(StepError::NoMission));
    let mut m = mission(land, vec![o]);
    assert_eq!(env.reset(&m, 1), Err(ResetError::OriginOnLand(7)));
    m = mission(o, vec![land]);
    assert_eq!(env.reset(&m, 1), Err(ResetError::DestinationOnLand(7)));
    m = mission(o, vec![[o[0] - 100_000.0, o[1]]]);
    assert_eq!(
        env.reset(&m, 1),
        Err(ResetError::DestinationOnLand(7)),
        "off the map is land"
    );
    m = mission(o, vec![[f32::NAN, 0.0], o]);
    assert!(matches!(env.reset(&m, 1), Err(ResetError::BadGoals(7))));
    m.goals = None;
    m.destination = o;
    assert!(env.reset(&m, 1).is_ok());
}

/// A restarted controller plans its route again from where the vessel is, and the loop resumed
/// the mission with it; the environment kept judging the old plan, so a vessel that had drifted
/// from that plan's next goal could be counted as vanished while sailing the new route
/// (loop_faults saw one of 6 missions vanish). `replan_from_here` judges the route being sailed:
/// the planner's route from the vessel's position, sailed to arrival.
#[test]
fn a_resumed_vessel_off_its_plan_is_judged_on_the_route_from_where_it_is() {
    let scene = data().scene().unwrap();
    let (o, _) = basin(&scene);
    let destination = water_node(&scene, -63.625, 44.685);
    let planned = Mission {
        goals: None,
        ..mission(o, vec![destination])
    };
    let mut env = Env::new(&scene, SimConfig::default(), TrafficSource::None);
    assert_eq!(env.replan_from_here(), Err(ReplanError::NoMission));
    env.reset(&planned, 1).unwrap();
    // Off the plan: away from its first goal, as an all-stop and a new pilot can leave it.
    let first = env.goals()[0];
    for _ in 0..3 {
        let p = env.position();
        let a = best_move(p, [2.0 * p[0] - first[0], 2.0 * p[1] - first[1]]);
        assert!(env.step(Some(a)).unwrap().end.is_none());
    }
    env.replan_from_here().unwrap();
    let mut route = Box::new(vnplv_interfaces::RouteBuffers::<ROUTE_CAPACITY>::new());
    scene
        .planner
        .route(env.position(), destination, &mut route)
        .unwrap();
    assert_eq!(env.goals(), &route.waypoints()[1..]);
    assert_eq!(env.goal_index(), 0);
    let to_goal = |e: &Env<'_>| e.goals()[e.goal_index()];
    assert_eq!(sail(&mut env, 2_000, to_goal), Some(EpisodeEnd::Arrived));
    // A mission with goals of its own keeps them.
    let own = mission(o, vec![destination]);
    env.reset(&own, 1).unwrap();
    env.step(Some(Action::N)).unwrap();
    env.replan_from_here().unwrap();
    assert_eq!(env.goals(), &[destination]);
}
