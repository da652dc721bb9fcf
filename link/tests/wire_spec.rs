//! A peer written from the wire specification alone (the crate docs of `vnplv-link`): it knows
//! no vnplv type, only each service's suffix, type name, size and alignment as the spec's table
//! states them, and the settings from the constants the spec names. It creates every service of
//! a run first, and the real controller side must then open them and exchange messages with it.

use iceoryx2::prelude::*;
use vnplv_link::interfaces::{Command, ControllerStatus};
use vnplv_link::{
    BUFFER, COMMAND_HEADER_TYPE_NAME, CommandStamp, ControllerLink, HISTORY, ICEORYX2_VERSION,
    MAX_NODES, MAX_PORTS, RunId, Waiting,
};

/// An opaque payload of `N` 8-byte words under a type name, as a peer in another language
/// declares it: iceoryx2 compares the name, the size and the alignment.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Opaque<const N: usize, const KIND: u8>([u64; N]);

/// The spec's type name of each payload, by the `KIND` tag given above.
const NAMES: [&str; 4] = [
    "vnplv.Observation.v2",
    "vnplv.MissionMessage.v1",
    "vnplv.Command.v2",
    "vnplv.Heartbeat.v2",
];

// SAFETY (`ZeroCopySend`): `#[repr(C)]` words, no pointer: every bit pattern is a value and
// another process reads the same one.
#[allow(unsafe_code)]
unsafe impl<const N: usize, const KIND: u8> ZeroCopySend for Opaque<N, KIND> {
    unsafe fn type_name() -> &'static str {
        NAMES[KIND as usize]
    }
}

/// The spec's sizes: 440, 32, 32 and 24 bytes, all aligned to 8.
type PeerObservation = Opaque<55, 0>;
type PeerMission = Opaque<4, 1>;
type PeerCommand = Opaque<4, 2>;
type PeerHeartbeat = Opaque<3, 3>;

/// The command's user header as the spec states it: one `u64`, under
/// [`COMMAND_HEADER_TYPE_NAME`] (`RIGHT`) or another name (a peer of another version).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
struct PeerStamp<const RIGHT: bool>(u64);

// SAFETY (`ZeroCopySend`): as `Opaque`.
#[allow(unsafe_code)]
unsafe impl<const RIGHT: bool> ZeroCopySend for PeerStamp<RIGHT> {
    unsafe fn type_name() -> &'static str {
        if RIGHT {
            COMMAND_HEADER_TYPE_NAME
        } else {
            "vnplv.CommandStamp.v0"
        }
    }
}

type Svc = ipc::Service;

/// The peer's services, created before the controller side opens them.
struct Peer<const RIGHT: bool> {
    _node: Node<Svc>,
    observation: iceoryx2::port::publisher::Publisher<Svc, PeerObservation, ()>,
    command: iceoryx2::port::subscriber::Subscriber<Svc, PeerCommand, PeerStamp<RIGHT>>,
    wake_controller: iceoryx2::port::notifier::Notifier<Svc>,
    _rest: Vec<Box<dyn std::any::Any>>,
}

fn name(run: &str, suffix: &str) -> ServiceName {
    format!("vnplv/{run}/{suffix}").as_str().try_into().unwrap()
}

fn create_services<const RIGHT: bool>(run: &str) -> Peer<RIGHT> {
    set_log_level(LogLevel::Error);
    let node = NodeBuilder::new().create::<Svc>().unwrap();
    macro_rules! pubsub {
        ($suffix:expr, $payload:ty, $header:ty) => {
            node.service_builder(&name(run, $suffix))
                .publish_subscribe::<$payload>()
                .user_header::<$header>()
                .enable_safe_overflow(true)
                .subscriber_max_buffer_size(BUFFER)
                .history_size(HISTORY)
                .max_publishers(MAX_PORTS)
                .max_subscribers(MAX_PORTS)
                .max_nodes(MAX_NODES)
                .create()
                .unwrap()
        };
    }
    let event = |suffix: &str| {
        node.service_builder(&name(run, suffix))
            .event()
            .max_notifiers(MAX_PORTS)
            .max_listeners(MAX_PORTS)
            .max_nodes(MAX_NODES)
            .create()
            .unwrap()
    };
    let observation = pubsub!("observation", PeerObservation, ());
    let mission = pubsub!("mission", PeerMission, ());
    let command = pubsub!("command", PeerCommand, PeerStamp<RIGHT>);
    let heartbeat_sim = pubsub!("heartbeat/simulator", PeerHeartbeat, ());
    let heartbeat_ctl = pubsub!("heartbeat/controller", PeerHeartbeat, ());
    let wake_ctl = event("wake/controller");
    let wake_sim = event("wake/simulator");
    Peer {
        observation: observation.publisher_builder().create().unwrap(),
        command: command
            .subscriber_builder()
            .buffer_size(BUFFER)
            .create()
            .unwrap(),
        wake_controller: wake_ctl.notifier_builder().create().unwrap(),
        _rest: vec![
            Box::new(mission),
            Box::new(heartbeat_sim),
            Box::new(heartbeat_ctl),
            Box::new(wake_sim),
            Box::new(observation),
            Box::new(command),
        ],
        _node: node,
    }
}

fn fresh_run(tag: &str) -> String {
    format!("spec-{tag}-{}", RunId::fresh())
}

#[test]
fn a_peer_that_knows_only_the_spec_creates_the_services_and_the_controller_side_joins() {
    let run = fresh_run("join");
    let peer = create_services::<true>(&run);
    let ctl = ControllerLink::open(&run.parse().unwrap(), Waiting::Blocking)
        .expect("the controller side opens the services the spec's peer created");

    let mut obs = [0u64; 55];
    obs[0] = 7; // the observation's first field, its tick
    peer.observation
        .loan_uninit()
        .unwrap()
        .write_payload(Opaque(obs))
        .send()
        .unwrap();
    peer.wake_controller.notify().unwrap();
    ctl.wait(std::time::Duration::from_secs(5)).unwrap();
    let got = ctl
        .receive_observation()
        .unwrap()
        .expect("the peer's observation");
    assert_eq!(got.tick, 7);

    let cmd = Command::all_stop(7, 3, ControllerStatus::Ok);
    ctl.send_command(&cmd, CommandStamp { compute_ns: 42 })
        .unwrap();
    let sample = peer
        .command
        .receive()
        .unwrap()
        .expect("the controller's command");
    assert_eq!(sample.user_header().0, 42);
    let words = sample.payload().0;
    assert_eq!(words[0], 7, "tick");
    assert_eq!(words[1] as u32, 3, "mission");
}

#[test]
fn a_peer_with_another_header_type_name_is_refused() {
    let run = fresh_run("refused");
    let peer = create_services::<false>(&run);
    let opened = ControllerLink::open(&run.parse().unwrap(), Waiting::Blocking);
    drop(peer);
    let err = opened
        .err()
        .expect("a command header of another name is refused");
    assert!(err.to_string().contains("command"), "{err}");
}

#[test]
fn the_spec_names_the_iceoryx2_version_the_workspace_locks() {
    let lock = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.lock"))
        .expect("the workspace's Cargo.lock");
    let locked = lock
        .split("[[package]]")
        .find(|p| p.contains("\nname = \"iceoryx2\"\n"))
        .and_then(|p| p.lines().find_map(|l| l.strip_prefix("version = ")))
        .map(|v| v.trim_matches('"').to_owned());
    assert_eq!(locked.as_deref(), Some(ICEORYX2_VERSION));
}
