//! Whatever a peer sends, the controller answers it with a well-formed command and never
//! panics: plausible observations and mission orders (a vessel in water bound for water, among
//! vessels, so that they reach the plan, the view, the shield and the network) with fields set
//! to arbitrary bits, ticks repeated and jumping, streamed into one controller so its state
//! carries from one to the next.

mod common;

use std::cell::RefCell;
use std::collections::BTreeSet;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use vnplv_controller::interfaces::{
    ALL_STOP, Cell, Contact, ControllerStatus, MAX_CONTACTS, Observation, ObservationError,
    RoutePlanner,
};
use vnplv_controller::network::Family;
use vnplv_controller::{Controller, ControllerConfig};

/// A field of an observation a peer can get wrong, set to arbitrary bits: a vessel field, or
/// one of a contact within the count (so that the checks and the shield read it).
fn corrupt(o: &mut Observation, field: u8, slot: u8, bits: u32) {
    let f = f32::from_bits(bits);
    let axis = usize::from(slot >> 7);
    let within = (o.contact_count as usize).clamp(1, MAX_CONTACTS);
    let c = &mut o.contacts[usize::from(slot) % within];
    match field % 16 {
        0 => o.position[0] = f,
        1 => o.position[1] = f,
        2 => o.velocity[0] = f,
        3 => o.velocity[1] = f,
        4 => o.heading = f,
        5 => o.flags = bits,
        6 => o.origin[0] = f,
        7 => o.origin[1] = f,
        8 => o.destination[0] = f,
        9 => o.destination[1] = f,
        // Mostly a count the message can hold, past the contacts filled in or not.
        10 if bits & 3 != 0 => o.contact_count = bits % (MAX_CONTACTS as u32 + 1),
        10 => o.contact_count = bits,
        11 => o.mission = bits,
        12 => c.position[axis] = f,
        13 => c.velocity[axis] = f,
        14 => c.radius = f,
        _ => c.id = bits,
    }
}

/// One thing the peer does: maybe a mission order (mission, origin, destination), then an
/// observation `tick_step` ticks on (0: the same tick again).
type Turn = (Option<(u32, [f32; 2], [f32; 2])>, u64, Observation);

/// Observations of a vessel in water bound for water, among a few vessels, each with up to
/// three fields set to arbitrary bits; and orders, now and then, the same way.
fn turn(water: Vec<[f32; 2]>) -> impl Strategy<Value = Turn> {
    let place = prop::sample::select(water);
    let corruption = prop::collection::vec((any::<u8>(), any::<u8>(), any::<u32>()), 0..=3);
    let order = prop::option::weighted(
        0.2,
        (
            1u32..4,
            place.clone(),
            place.clone(),
            prop::option::weighted(0.2, any::<u32>()),
        )
            .prop_map(|(mission, origin, destination, bits)| {
                let mut destination = destination;
                if let Some(b) = bits {
                    destination[(b & 1) as usize] = f32::from_bits(b);
                }
                (mission, origin, destination)
            }),
    );
    let tick_step = prop_oneof![8 => Just(1u64), 1 => Just(0u64), 1 => any::<u64>()];
    let contact = (
        [-300.0f32..300.0, -300.0f32..300.0],
        [-6.0f32..6.0, -6.0f32..6.0],
        1.0f32..40.0,
        any::<u32>(),
    );
    let observation = (
        (1u32..4, place.clone(), place),
        ([-6.0f32..6.0, -6.0f32..6.0], -7.0f32..7.0),
        prop::collection::vec(contact, 0..=4),
        corruption,
    )
        .prop_map(
            |((mission, position, destination), (velocity, heading), near, corruption)| {
                let mut o = Observation {
                    mission,
                    contact_count: near.len() as u32,
                    position,
                    velocity,
                    heading,
                    destination,
                    ..Default::default()
                };
                for (slot, (d, v, radius, id)) in o.contacts.iter_mut().zip(near) {
                    *slot = Contact {
                        position: [position[0] + d[0], position[1] + d[1]],
                        velocity: v,
                        radius,
                        id,
                    };
                }
                for (field, slot, bits) in corruption {
                    corrupt(&mut o, field, slot, bits);
                }
                o
            },
        );
    (order, tick_step, observation)
}

/// Every 97th water cell's centre.
fn water(planner: &RoutePlanner<'_>) -> Vec<[f32; 2]> {
    let g = planner.grid();
    (0..g.height())
        .flat_map(|row| (0..g.width()).map(move |col| Cell { col, row }))
        .map(|c| g.cell_centre(c))
        .filter(|&(x, y)| !g.is_land(x, y))
        .step_by(97)
        .map(|(x, y)| [x, y])
        .collect()
}

fn fault_name(e: ObservationError) -> &'static str {
    match e {
        ObservationError::NotFinite => "NotFinite",
        ObservationError::OutOfRange => "OutOfRange",
        ObservationError::TooManyContacts(_) => "TooManyContacts",
        ObservationError::BadContact(_) => "BadContact",
        ObservationError::ReservedFlags(_) => "ReservedFlags",
    }
}

fn streams_never_panic(family: Family) {
    let planner = common::halifax();
    let engine = common::random_policy(family, 3).static_engine().unwrap();
    let c =
        Controller::<_>::new(planner, engine, ControllerConfig::for_map(planner.grid())).unwrap();
    let water = water(&planner);
    // Seeded, so a failure replays as it was found.
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 256,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    // The runner's closure is `Fn`; the controller, its tick, the statuses and the
    // observations' faults seen carry from case to case.
    let state = RefCell::new((c, 0u64, BTreeSet::new(), BTreeSet::new()));
    runner
        .run(&prop::collection::vec(turn(water), 1..40), |turns| {
            let (c, tick, seen, faults) = &mut *state.borrow_mut();
            for (order, tick_step, mut obs) in turns {
                if let Some((mission, origin, destination)) = order {
                    // Ok or a typed error: either way no panic, and the next step answers.
                    let _ = c.start_numbered_mission(mission, *tick, origin, destination);
                }
                *tick = tick.wrapping_add(tick_step);
                obs.tick = *tick;
                let cmd = c.step(&obs);
                prop_assert_eq!((cmd.tick, cmd.mission), (obs.tick, obs.mission));
                let (_, status) = cmd.validate().map_err(|e| {
                    TestCaseError::fail(format!("the controller sent a bad command: {e:?}"))
                })?;
                if let Err(e) = obs.validate() {
                    faults.insert(fault_name(e));
                    prop_assert_eq!(cmd.action, ALL_STOP);
                    prop_assert!(
                        matches!(
                            status,
                            ControllerStatus::InvalidObservation
                                | ControllerStatus::StaleObservation
                        ),
                        "{:?} for an invalid observation",
                        status
                    );
                }
                seen.insert(status as u8);
                if cmd.action != ALL_STOP {
                    prop_assert!(cmd.goal.iter().all(|v| v.is_finite()), "{:?}", cmd);
                }
            }
            Ok(())
        })
        .unwrap();
    // The streams reached the network and the plan's failsafes, not only the checks in front
    // of them.
    let (_, _, seen, faults) = &*state.borrow();
    assert_eq!(
        faults.len(),
        5,
        "only {faults:?} of the faults an observation can have"
    );
    for s in [
        ControllerStatus::Ok,
        ControllerStatus::InvalidObservation,
        ControllerStatus::StaleObservation,
        ControllerStatus::NoRoute,
    ] {
        assert!(seen.contains(&(s as u8)), "no {s:?} among {seen:?}");
    }
}

#[test]
fn a_vnplv_controller_answers_any_stream_with_well_formed_commands() {
    streams_never_panic(Family::VNPLV_V1);
}

#[test]
fn a_vvn_controller_answers_any_stream_with_well_formed_commands() {
    streams_never_panic(Family::Vvn);
}
