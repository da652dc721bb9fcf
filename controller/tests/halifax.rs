//! The controller on the real map: goal advance, replanning, arrival, and every failsafe.

mod common;

use vnplv_controller::interfaces::{
    ALL_STOP, Command, ControllerStatus, LandGrid, Observation, Order, RoutePlanner, WaypointTable,
};
use vnplv_controller::network::Family;
use vnplv_controller::{Controller, ControllerConfig, Progress, StaticQNet};

type Ctl = Controller<'static, Box<StaticQNet>>;

fn controller(family: Family) -> Ctl {
    let planner = common::halifax();
    let engine = common::random_policy(family, 1).static_engine().unwrap();
    Controller::new(planner, engine, ControllerConfig::for_map(planner.grid())).unwrap()
}

fn obs(tick: u64, position: [f32; 2], destination: [f32; 2]) -> Observation {
    Observation {
        tick,
        mission: 1,
        position,
        destination,
        ..Default::default()
    }
}

fn status(c: &Command) -> ControllerStatus {
    c.validate().unwrap().1
}

fn water_near(grid: &LandGrid<'_>, p: [f32; 2], away_m: f32) -> [f32; 2] {
    for k in 0..64 {
        let a = k as f32 * std::f32::consts::TAU / 64.0;
        let q = [p[0] + away_m * a.cos(), p[1] + away_m * a.sin()];
        if !grid.is_land(q[0], q[1]) {
            return q;
        }
    }
    panic!("no water {away_m} m around {p:?}");
}

#[test]
fn follows_the_route_goal_by_goal_and_arrives() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, route) = common::halifax_route(&planner, 4);
    c.start_mission(a, b).unwrap();
    assert_eq!(c.plan().waypoints(), route.as_slice());
    let first = c.step(&obs(1, a, b));
    assert_eq!(status(&first), ControllerStatus::Ok);
    assert!(matches!(first.validate().unwrap().0, Order::Move(_)));
    assert_eq!(first.goal, route[1]);
    assert_eq!(c.plan().goal_index(), 1);
    // Standing on each waypoint in turn moves the goal to the next one.
    for (k, w) in route.iter().enumerate().skip(1).take(route.len() - 2) {
        let cmd = c.step(&obs(1 + k as u64, *w, b));
        assert_eq!(status(&cmd), ControllerStatus::Ok, "at waypoint {k}");
        assert_eq!(c.plan().goal_index(), k + 1);
        assert_eq!(cmd.goal, route[k + 1]);
    }
    let end = c.step(&obs(100, b, b));
    assert_eq!(status(&end), ControllerStatus::Arrived);
    assert_eq!(end.action, ALL_STOP);
}

#[test]
fn within_the_target_radius_of_the_destination_the_mission_is_arrived() {
    // Two water points 80 m apart along a shore: their route went round by a node 150 m off,
    // and the controller steered for it instead of saying `Arrived` (the radius is 93.9 m).
    let planner = common::halifax();
    let grid = *planner.grid();
    let frame = vnplv_controller::interfaces::LocalFrame::new(grid.header().reference).unwrap();
    let at = |lon: f64, lat: f64| {
        let l = frame.to_local(vnplv_controller::interfaces::LonLat { lon, lat });
        [l.x as f32, l.y as f32]
    };
    let (a, b) = (at(-63.60225976, 44.67637774), at(-63.60125080, 44.67637784));
    assert!(!grid.is_land(a[0], a[1]) && !grid.is_land(b[0], b[1]));
    assert!((a[0] - b[0]).hypot(a[1] - b[1]) < 90.0);
    for family in [Family::VNPLV_V1, Family::Vvn] {
        let mut c = controller(family);
        assert_eq!(
            status(&c.step(&obs(1, a, b))),
            ControllerStatus::Arrived,
            "{family:?}"
        );
    }
}

#[test]
fn a_goal_within_the_target_radius_counts_as_reached() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, route) = common::halifax_route(&planner, 4);
    c.start_mission(a, b).unwrap();
    let r = c.config().target_radius_m;
    assert!(
        (r - 94.0).abs() < 1.5,
        "0.001° at Halifax is about 94 m: {r}"
    );
    let (w, next) = (route[1], route[2]);
    let toward = |f: f32| {
        let d = [next[0] - w[0], next[1] - w[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        [w[0] + d[0] / n * f, w[1] + d[1] / n * f]
    };
    c.step(&obs(1, toward(r + 5.0 - 2.0 * (r + 5.0)), b)); // just outside, on the far side
    assert_eq!(c.plan().goal_index(), 1);
    c.step(&obs(2, toward(r - 5.0), b));
    assert_eq!(c.plan().goal_index(), 2);
}

#[test]
fn drifting_far_from_the_leg_replans_from_where_the_vessel_is() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 3);
    c.start_mission(a, b).unwrap();
    c.step(&obs(1, a, b));
    let limit = c.config().replan_distance_m;
    // Slightly off the leg: the plan stays.
    let near = water_near(planner.grid(), a, limit * 0.5);
    c.step(&obs(2, near, b));
    assert_eq!(c.plan().waypoints()[0], a);
    // Far off: a new route starts at the vessel.
    let far = water_near(planner.grid(), a, limit * 3.0);
    assert!(c.plan().distance_to_leg(far) > limit);
    let cmd = c.step(&obs(3, far, b));
    assert_eq!(status(&cmd), ControllerStatus::Ok);
    assert_eq!(c.plan().waypoints()[0], far);
    assert_eq!(*c.plan().waypoints().last().unwrap(), b);
    assert!(c.plan().distance_to_leg(far) < 1.0);
}

#[test]
fn a_new_mission_number_plans_from_the_observation() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 3);
    // No start_mission: the observation's mission and destination are enough.
    let cmd = c.step(&obs(1, a, b));
    assert_eq!(status(&cmd), ControllerStatus::Ok);
    assert_eq!(c.plan().waypoints()[0], a);
    let cmd = c.step(&Observation {
        mission: 2,
        ..obs(2, b, a)
    });
    assert_eq!(status(&cmd), ControllerStatus::Ok);
    assert_eq!(c.plan().waypoints()[0], b);
}

#[test]
fn a_corrupt_observation_does_not_move_the_tick_on() {
    // Its tick was kept before it was refused: one corrupt message stamped u64::MAX made every
    // later observation stale, an all-stop until the mission was sent again.
    let mut c = controller(Family::VNPLV_V1);
    let (a, b, _) = common::halifax_route(&common::halifax(), 3);
    assert_eq!(status(&c.step(&obs(10, a, b))), ControllerStatus::Ok);
    let corrupt = obs(u64::MAX, [f32::NAN, a[1]], b);
    assert_eq!(
        status(&c.step(&corrupt)),
        ControllerStatus::InvalidObservation
    );
    assert_eq!(status(&c.step(&obs(11, a, b))), ControllerStatus::Ok);
}

#[test]
fn every_failsafe_is_an_explicit_all_stop() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let grid = planner.grid();
    let (a, b, _) = common::halifax_route(&planner, 3);
    let check = |c: &mut Ctl, o: Observation, want: ControllerStatus| {
        let cmd = c.step(&o);
        assert_eq!(cmd.action, ALL_STOP, "{want:?}");
        assert_eq!(status(&cmd), want);
        assert_eq!((cmd.tick, cmd.mission), (o.tick, o.mission));
        assert!(cmd.q.is_nan());
    };
    assert_eq!(status(&c.step(&obs(10, a, b))), ControllerStatus::Ok);
    // Tick order: equal and older ticks are stale.
    check(&mut c, obs(10, a, b), ControllerStatus::StaleObservation);
    check(&mut c, obs(3, a, b), ControllerStatus::StaleObservation);
    // NaN and infinite fields, bad contacts, reserved flags.
    check(
        &mut c,
        obs(11, [f32::NAN, a[1]], b),
        ControllerStatus::InvalidObservation,
    );
    check(
        &mut c,
        Observation {
            heading: f32::INFINITY,
            ..obs(12, a, b)
        },
        ControllerStatus::InvalidObservation,
    );
    check(
        &mut c,
        Observation {
            contact_count: 99,
            ..obs(13, a, b)
        },
        ControllerStatus::InvalidObservation,
    );
    let mut bad = obs(14, a, b);
    bad.contact_count = 1;
    bad.contacts[0].velocity[1] = f32::NAN;
    check(&mut c, bad, ControllerStatus::InvalidObservation);
    check(
        &mut c,
        Observation {
            flags: 2,
            ..obs(15, a, b)
        },
        ControllerStatus::InvalidObservation,
    );
    // Off the map, and aground: in a land cell with land all around.
    check(&mut c, obs(16, [1.0e7, 0.0], b), ControllerStatus::OffMap);
    let land = cells(grid)
        .find(|&(col, row)| {
            (-1..=1).all(|dr| (-1..=1).all(|dc| grid.is_land_cell(col + dc, row + dr)))
        })
        .map(|(col, row)| centre(grid, col, row))
        .unwrap();
    check(&mut c, obs(17, land, b), ControllerStatus::OffMap);
    // Mission 0.
    check(
        &mut c,
        Observation {
            mission: 0,
            ..obs(18, a, b)
        },
        ControllerStatus::NoMission,
    );
    // A new mission to a destination on land has no route.
    check(
        &mut c,
        Observation {
            mission: 5,
            ..obs(19, a, land)
        },
        ControllerStatus::NoRoute,
    );
    // And the controller recovers as soon as observations make sense again.
    assert_eq!(
        status(&c.step(&Observation {
            mission: 6,
            ..obs(20, a, b)
        })),
        ControllerStatus::Ok
    );
    assert!(c.start_mission(a, land).is_err());
    assert!(!c.plan().is_active());
}

/// Every cell of `grid`, row by row.
fn cells(grid: &LandGrid<'_>) -> impl Iterator<Item = (i64, i64)> {
    let (w, h) = (i64::from(grid.width()), i64::from(grid.height()));
    (0..h).flat_map(move |row| (0..w).map(move |col| (col, row)))
}

fn centre(grid: &LandGrid<'_>, col: i64, row: i64) -> [f32; 2] {
    let (x, y) = grid.cell_centre(vnplv_controller::interfaces::Cell {
        col: col as u32,
        row: row as u32,
    });
    [x, y]
}

#[test]
fn a_hull_in_a_shore_cell_of_the_raster_sails_out_instead_of_stopping_for_good() {
    // A cell is land when the buffer touches any part of it, so a hull passing close to the
    // buffer enters one in water. The controller answered it with an all-stop (`OffMap`), and
    // every later observation fell in the same cell: the vessel lay stopped beside the shore
    // until its mission's step limit.
    for family in [Family::VNPLV_V1, Family::Vvn] {
        let mut c = controller(family);
        let planner = common::halifax();
        let grid = *planner.grid();
        let (_, b, _) = common::halifax_route(&planner, 3);
        // Shore cells with water beside them, a quarter cell in from a water neighbour; and
        // cells whose only water is by a corner (south-west), a little in from it, off its diagonal (the
        // mask let a hull leave only through an edge: there it had no safe action).
        let land = |c, r| grid.is_land_cell(c, r);
        let by_edge = cells(&grid)
            .filter(|&(c, r)| land(c, r) && !land(c - 1, r))
            .step_by(37)
            .take(20)
            .map(|(c, r)| (c, r, [-0.25, 0.0]));
        let by_corner = cells(&grid)
            .filter(|&(c, r)| {
                land(c, r)
                    && [(c - 1, r), (c + 1, r), (c, r - 1), (c, r + 1)]
                        .iter()
                        .all(|&(c, r)| land(c, r))
                    && !land(c - 1, r - 1)
            })
            .step_by(7)
            .take(20)
            .map(|(c, r)| (c, r, [-0.3, -0.2]));
        let shore: Vec<[f32; 2]> = by_edge
            .chain(by_corner)
            .map(|(col, row, d)| {
                let p = centre(&grid, col, row);
                [p[0] + d[0] * grid.cell_m(), p[1] + d[1] * grid.cell_m()]
            })
            .collect();
        assert_eq!(shore.len(), 40);
        let mut sailed = [0, 0];
        for (i, p) in shore.iter().enumerate() {
            let o = Observation {
                mission: i as u32 + 1,
                ..obs(10 * i as u64 + 1, *p, b)
            };
            let first = c.step(&o);
            assert_ne!(
                status(&first),
                ControllerStatus::OffMap,
                "{family:?} at {p:?}"
            );
            let again = c.step(&Observation {
                tick: o.tick + 1,
                ..o
            });
            assert_eq!(status(&first), status(&again), "{family:?} at {p:?}");
            sailed[i / 20] += usize::from(status(&first) == ControllerStatus::Ok);
        }
        // Nearly all have a route from the water beside them.
        assert!(
            sailed.iter().all(|&n| n >= 15),
            "{family:?}: {sailed:?} of 20 sailed"
        );
    }
}

/// A 21 × 21 world of land with one cell of water in the middle: every move enters land.
#[test]
fn no_safe_action_stops_and_the_mask_can_be_switched_off() {
    // Water in the centre, where the vessel is, and at its destination in the corner.
    let water = |c, r| (c, r) == (10, 10) || (c, r) == (20, 20);
    let map = Box::leak(common::map(21, 21, |c, r| !water(c, r)).into_boxed_slice());
    let centre = [210.0, 210.0];
    let table = Box::leak(common::one_node_table(map, centre).into_boxed_slice());
    let grid = LandGrid::from_bytes(map).unwrap();
    let planner = RoutePlanner::new(WaypointTable::from_bytes(table).unwrap(), grid).unwrap();
    let engine = common::random_policy(Family::Vvn, 2)
        .static_engine()
        .unwrap();
    let config = ControllerConfig::for_map(&grid);
    let mut c = Controller::<_>::new(planner, engine, config).unwrap();
    let o = obs(1, centre, [410.0, 410.0]);
    let cmd = c.step(&o);
    assert_eq!(status(&cmd), ControllerStatus::NoSafeAction);
    assert!(
        c.last_q().iter().all(|q| q.is_finite()),
        "the network ran; the mask refused"
    );
    let engine = common::random_policy(Family::Vvn, 2)
        .static_engine()
        .unwrap();
    let mut open = Controller::<_>::new(
        planner,
        engine,
        ControllerConfig {
            safety_mask: false,
            ..config
        },
    )
    .unwrap();
    let cmd = open.step(&o);
    assert_eq!(status(&cmd), ControllerStatus::Ok);
    assert!(matches!(cmd.validate().unwrap().0, Order::Move(_)));
}

#[test]
fn the_safety_mask_never_lets_the_vessel_aim_at_land() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let grid = planner.grid();
    let missions = vnplv_controller::synthetic_walk::synthetic_missions(
        &planner,
        3_000,
        &vnplv_controller::synthetic_walk::WalkConfig::default(),
    );
    let step = c.config().decision_m;
    let mut moves = 0;
    for m in &missions {
        for o in &m.observations {
            let cmd = c.step(o);
            if let (Order::Move(a), _) = cmd.validate().unwrap() {
                let (ux, uy) = a.unit();
                let p = o.position;
                assert!(grid.segment_is_water((p[0], p[1]), (p[0] + ux * step, p[1] + uy * step)));
                moves += 1;
            }
        }
    }
    assert!(moves > 2_500, "{moves}");
}

#[test]
fn a_vvn_destination_off_the_map_or_on_land_is_no_route() {
    // The baseline steered for it with `Ok` for ever (network inputs of 1e16 for a
    // destination at 1e7 m), where the planner's controller says `NoRoute`.
    let mut c = controller(Family::Vvn);
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 3);
    assert_eq!(status(&c.step(&obs(1, a, b))), ControllerStatus::Ok);
    let off_map = [1.0e7, -1.0e7];
    assert_eq!(
        status(&c.step(&obs(2, a, off_map))),
        ControllerStatus::NoRoute
    );
    let grid = planner.grid();
    let land = (0..grid.width())
        .map(|col| grid.cell_centre(vnplv_controller::interfaces::Cell { col, row: 0 }))
        .find(|&(x, y)| grid.is_land(x, y))
        .expect("land on the map's south edge");
    assert_eq!(
        status(&c.step(&obs(3, a, [land.0, land.1]))),
        ControllerStatus::NoRoute
    );
}

#[test]
fn bad_settings_are_refused() {
    let planner = common::halifax();
    let engine = common::random_policy(Family::Vvn, 1)
        .static_engine()
        .unwrap();
    let config = ControllerConfig {
        target_radius_m: f32::NAN,
        ..ControllerConfig::for_map(planner.grid())
    };
    assert!(Controller::<_>::new(planner, engine, config).is_err());
}

#[test]
fn the_plan_reports_progress() {
    let planner = common::halifax();
    let (a, b, route) = common::halifax_route(&planner, 3);
    let mut plan = vnplv_controller::RollingPlan::<2048>::new();
    assert_eq!(plan.advance(a, 94.0), Progress::Idle);
    plan.plan(&planner, a, b).unwrap();
    assert_eq!(plan.advance(a, 94.0), Progress::Goal(1));
    assert_eq!(
        plan.advance(b, 94.0),
        Progress::Goal(1),
        "far from goal 1: no skipping ahead"
    );
    for w in &route[1..] {
        plan.advance(*w, 94.0);
    }
    assert_eq!(plan.advance(b, 94.0), Progress::Arrived);
}

#[test]
fn a_mission_number_seen_again_with_another_destination_is_planned_again() {
    // A restarted simulator numbers its missions from 1 again: with its order missed, the old
    // plan of the same number steered for the old destination.
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 3);
    c.start_numbered_mission(1, 0, a, b).unwrap();
    assert_eq!(status(&c.step(&obs(0, a, b))), ControllerStatus::Ok);
    let cmd = c.step(&obs(1, b, a));
    assert_eq!(status(&cmd), ControllerStatus::Ok);
    assert_eq!(c.plan().waypoints()[0], b);
    assert_eq!(*c.plan().waypoints().last().unwrap(), a);
}

#[test]
fn a_numbered_mission_refuses_older_ticks_and_takes_its_own_after_a_restart() {
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 3);
    c.start_numbered_mission(1, 0, a, b).unwrap();
    assert_eq!(status(&c.step(&obs(500, a, b))), ControllerStatus::Ok);
    // The simulator restarted: its mission 1 begins at tick 0 again, and is sailed.
    c.start_numbered_mission(1, 0, a, b).unwrap();
    assert_eq!(status(&c.step(&obs(0, a, b))), ControllerStatus::Ok);
    // Its next mission begins at tick 40: an observation from before is stale, and leaves
    // the new plan alone.
    c.start_numbered_mission(2, 40, b, a).unwrap();
    assert_eq!(
        status(&c.step(&obs(39, a, b))),
        ControllerStatus::StaleObservation
    );
    let second = Observation {
        mission: 2,
        ..obs(40, b, a)
    };
    assert_eq!(status(&c.step(&second)), ControllerStatus::Ok);
    assert_eq!(c.plan().waypoints()[0], b);
    assert_eq!(*c.plan().waypoints().last().unwrap(), a);
}

#[test]
fn a_numbered_mission_is_not_adopted_by_another_missions_observation() {
    // Mission 2's plan was adopted by whatever observation came next, mission 1's included.
    let mut c = controller(Family::VNPLV_V1);
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 3);
    // Within the replanning distance of the plan's first leg: only the mission number tells
    // this observation is not the plan's.
    let elsewhere = water_near(planner.grid(), a, 0.5 * c.config().replan_distance_m);
    c.start_numbered_mission(2, 10, a, b).unwrap();
    assert!(c.plan().distance_to_leg(elsewhere) < c.config().replan_distance_m);
    let cmd = c.step(&obs(10, elsewhere, b));
    assert_eq!(status(&cmd), ControllerStatus::Ok);
    assert_eq!(
        c.plan().waypoints()[0],
        elsewhere,
        "mission 1 sailed mission 2's plan"
    );
}

/// The command says when the traffic shield, not the network, chose its move: over contacts
/// put head-on along each compass move, the flag is set exactly when the shielded controller's
/// move differs from the one the same controller without a shield takes on the same
/// observation (the network's own first choice, the contact in its view), and some are set.
#[test]
fn a_command_the_shield_changed_says_so() {
    let planner = common::halifax();
    let (a, b, _) = common::halifax_route(&planner, 4);
    let engine = || {
        common::random_policy(Family::VNPLV_V1, 1)
            .static_engine()
            .unwrap()
    };
    let shielded_cfg = ControllerConfig::for_map(planner.grid());
    assert!(shielded_cfg.traffic_shield.is_some());
    let bare_cfg = ControllerConfig {
        traffic_shield: None,
        ..shielded_cfg
    };
    let mut overridden = 0;
    for (k, m) in vnplv_controller::interfaces::Action::ALL.iter().enumerate() {
        for d in [120.0f32, 200.0, 300.0] {
            let (ux, uy) = m.unit();
            let mut o = obs(1, a, b);
            o.contact_count = 1;
            o.contacts[0] = vnplv_controller::interfaces::Contact {
                position: [a[0] + d * ux, a[1] + d * uy],
                velocity: [-4.0 * ux, -4.0 * uy],
                radius: 20.0,
                id: k as u32,
            };
            let mut with: Controller<'_, _> =
                Controller::new(planner, engine(), shielded_cfg).unwrap();
            let mut bare: Controller<'_, _> = Controller::new(planner, engine(), bare_cfg).unwrap();
            with.start_mission(a, b).unwrap();
            bare.start_mission(a, b).unwrap();
            let (c, n) = (with.step(&o), bare.step(&o));
            assert_eq!(n.flags, 0, "no shield, no override");
            let changed = c.action != n.action;
            assert_eq!(
                c.shield_overrode(),
                changed,
                "contact {d} m {m:?}: {c:?} / {n:?}"
            );
            assert_eq!(with.shield_overrode(), changed);
            overridden += usize::from(changed);
        }
    }
    assert!(overridden > 0, "no head-on contact made the shield act");
}
