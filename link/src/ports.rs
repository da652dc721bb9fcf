//! The ports of one side of the loop, and dead-node clean-up.
//!
//! Both sides open every service with the same settings (one `RunServices`, from which
//! [`SimLink::open`] and [`ControllerLink::open`] take their ports), so whichever process
//! starts first creates them and the other opens them; a service left by a killed process is
//! reopened, its dead ports removed by [`clean_dead_nodes`] first.

use core::cell::Cell;
use std::time::{Duration, Instant};

use iceoryx2::node::NodeState;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::interfaces::{Command, Heartbeat, MissionMessage, Observation};
use crate::run_id::RunId;

type Svc = ipc::Service;

/// Metadata carried beside each command, outside its payload: what the controller spent on it,
/// so that the simulator can tell the transport's round trip from the policy's compute.
// SAFETY (`ZeroCopySend`): `#[repr(C)]`, one integer, no pointer: every bit pattern is a value
// and another process reads the same one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("vnplv.CommandStamp.v1")]
#[allow(unsafe_code)]
#[repr(C)]
pub struct CommandStamp {
    /// Nanoseconds from the observation's arrival to the command's send.
    pub compute_ns: u64,
}

/// How a process waits for its peer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Waiting {
    /// Block on the iceoryx2 wake-up event (the default: no CPU burnt while idle).
    #[default]
    Blocking,
    /// Spin on the subscriber: lowest latency, one core busy (latency runs only).
    BusyPoll,
}

/// An iceoryx2 call that failed, with what was being done.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {what}: {why}")]
pub struct LinkError {
    /// What was being done.
    pub what: String,
    /// iceoryx2's reason.
    pub why: String,
}

fn err<E: std::fmt::Debug>(what: impl Into<String>) -> impl FnOnce(E) -> LinkError {
    let what = what.into();
    move |e| LinkError {
        what,
        why: format!("{e:?}"),
    }
}

/// Most ports of one kind on a service: the live pair, a restarted peer whose dead
/// predecessor is not cleaned yet, and a test's probe.
pub const MAX_PORTS: usize = 4;
/// Samples a subscriber holds; the oldest is overwritten (a late peer wants the newest).
pub const BUFFER: usize = 4;
/// Samples a new subscriber is handed from before it joined: none, as a command or an
/// observation of another tick is no answer.
pub const HISTORY: usize = 0;
/// Nodes on a service: both processes, restarts and probes.
pub const MAX_NODES: usize = 8;
/// The iceoryx2 release both sides must run: it refuses a service another one created. The
/// workspace pins it (`iceoryx2 = "0.10"` resolves to it in `Cargo.lock`); a test checks the
/// two agree.
pub const ICEORYX2_VERSION: &str = "0.10.0";
/// The type name of the `command` service's user header, [`CommandStamp`]: 8 bytes, aligned
/// to 8.
pub const COMMAND_HEADER_TYPE_NAME: &str = "vnplv.CommandStamp.v1";

/// Removes the shared-memory resources of every dead iceoryx2 node on this machine (a process
/// killed with its ports open); returns how many were cleaned.
pub fn clean_dead_nodes() -> usize {
    set_log_level(LogLevel::Error);
    let mut cleaned = 0;
    let _ = Node::<Svc>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            cleaned += 1;
        }
        CallbackProgression::Continue
    });
    cleaned
}

fn node(name: &str) -> Result<Node<Svc>, LinkError> {
    // iceoryx2 warns on stderr that it runs without a config file: the defaults are the intent.
    set_log_level(LogLevel::Error);
    let name: NodeName = name.try_into().map_err(err("node name"))?;
    NodeBuilder::new()
        .name(&name)
        .create::<Svc>()
        .map_err(err("create node"))
}

fn service_name(run: &RunId, suffix: &str) -> Result<ServiceName, LinkError> {
    let s = run.service(suffix);
    s.as_str()
        .try_into()
        .map_err(err(format!("service name {s}")))
}

macro_rules! pubsub {
    ($node:expr, $run:expr, $suffix:expr, $payload:ty) => {
        $node
            .service_builder(&service_name($run, $suffix)?)
            .publish_subscribe::<$payload>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(BUFFER)
            .history_size(HISTORY)
            .max_publishers(MAX_PORTS)
            .max_subscribers(MAX_PORTS)
            .max_nodes(MAX_NODES)
    };
}

fn event(node: &Node<Svc>, run: &RunId, suffix: &str) -> Result<EventService, LinkError> {
    node.service_builder(&service_name(run, suffix)?)
        .event()
        .max_notifiers(MAX_PORTS)
        .max_listeners(MAX_PORTS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(err(format!("open {}", run.service(suffix))))
}

type PubSub<P, H = ()> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, P, H>;
type EventService = iceoryx2::service::port_factory::event::PortFactory<Svc>;

/// Every service of one run, opened (or created) by a node; each side then takes its ports.
struct RunServices {
    node: Node<Svc>,
    observation: PubSub<Observation>,
    mission: PubSub<MissionMessage>,
    command: PubSub<Command, CommandStamp>,
    heartbeat_sim: PubSub<Heartbeat>,
    heartbeat_ctl: PubSub<Heartbeat>,
    wake_sim: EventService,
    wake_ctl: EventService,
}

impl RunServices {
    fn open(node_name: &str, run: &RunId) -> Result<Self, LinkError> {
        let node = node(node_name)?;
        let what = |s: &str| format!("open {}", run.service(s));
        let observation = pubsub!(node, run, "observation", Observation)
            .open_or_create()
            .map_err(err(what("observation")))?;
        let mission = pubsub!(node, run, "mission", MissionMessage)
            .open_or_create()
            .map_err(err(what("mission")))?;
        let command = pubsub!(node, run, "command", Command)
            .user_header::<CommandStamp>()
            .open_or_create()
            .map_err(err(what("command")))?;
        let heartbeat_sim = pubsub!(node, run, "heartbeat/simulator", Heartbeat)
            .open_or_create()
            .map_err(err(what("heartbeat/simulator")))?;
        let heartbeat_ctl = pubsub!(node, run, "heartbeat/controller", Heartbeat)
            .open_or_create()
            .map_err(err(what("heartbeat/controller")))?;
        let wake_sim = event(&node, run, "wake/simulator")?;
        let wake_ctl = event(&node, run, "wake/controller")?;
        Ok(Self {
            node,
            observation,
            mission,
            command,
            heartbeat_sim,
            heartbeat_ctl,
            wake_sim,
            wake_ctl,
        })
    }
}

macro_rules! publisher {
    ($service:expr) => {
        $service
            .publisher_builder()
            .create()
            .map_err(err("publisher"))?
    };
}

macro_rules! subscriber {
    ($service:expr) => {
        $service
            .subscriber_builder()
            .buffer_size(BUFFER)
            .create()
            .map_err(err("subscriber"))?
    };
}

macro_rules! notifier {
    ($service:expr) => {
        $service
            .notifier_builder()
            .create()
            .map_err(err("notifier"))?
    };
}

macro_rules! listener {
    ($service:expr) => {
        $service
            .listener_builder()
            .create()
            .map_err(err("listener"))?
    };
}

/// How closely a blocking wait keeps its timeout when no wake-up comes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expiry {
    /// iceoryx2's own timed wait: the cheapest wake-up (one syscall fewer), but a timeout
    /// that runs out is kept only to the kernel's jiffies (see [`sleep_until_woken`]). Fine
    /// where a wake-up ends the wait and the timeout is a safety net: lockstep, heartbeats.
    Coarse,
    /// `ppoll`: the timeout kept to tens of microseconds, for a wait that runs out as a rule
    /// (a real-time tick waiting out its period).
    Precise,
}

/// Blocks on `listener` until woken or `timeout` passes, or spins on `take` when busy-polling.
///
/// A busy-polling side spins on `receive` itself, not on `has_samples` and then `receive`:
/// each is an iceoryx2 call of 80–160 ns here (the more, the busier the machine), and the one
/// saved is on the round trip's critical path, on both sides. `take` keeps what it receives
/// for the next receive call.
fn wait_on(
    waiting: Waiting,
    expiry: Expiry,
    listener: &Listener<Svc>,
    timeout: Duration,
    mut take: impl FnMut() -> bool,
) -> Result<(), LinkError> {
    match (waiting, expiry) {
        // iceoryx2 hands the timeout to the socket as whole microseconds, where zero means no
        // timeout at all: a wait shorter than a microsecond would block for ever, so it only
        // looks. (A real-time tick with under 1 µs left before its deadline hung this way.)
        (Waiting::Blocking, Expiry::Coarse) if timeout < Duration::from_micros(1) => {
            woken_by_signal(listener.try_wait(|_| {}))?;
        }
        (Waiting::Blocking, Expiry::Coarse) => {
            woken_by_signal(listener.timed_wait(|_| {}, timeout))?;
        }
        (Waiting::Blocking, Expiry::Precise) => {
            // A wake-up already there is taken without sleeping; taking it also re-arms the
            // event, so that the next notify sends one the poll below can see.
            let mut woken = false;
            woken_by_signal(listener.try_wait(|_| woken = true))?;
            if !woken && !timeout.is_zero() {
                sleep_until_woken(listener, timeout)?;
                woken_by_signal(listener.try_wait(|_| {}))?;
            }
        }
        (Waiting::BusyPoll, _) => {
            let until = Instant::now() + timeout;
            while !take() && Instant::now() < until {
                std::hint::spin_loop();
            }
        }
    }
    Ok(())
}

/// A wait that a signal cut short ends as a wake-up does, not as an error: the socket's
/// `recvfrom` is not restarted after SIGINT or SIGTERM, and a loop that failed on it never
/// reached its `stop_requested` check, so a stop request ended either node with an error
/// instead of a `Stopping` heartbeat.
fn woken_by_signal<T>(waited: Result<T, ListenerWaitError>) -> Result<(), LinkError> {
    match waited {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(err("wait for the peer")(e)),
    }
}

/// Sleeps until `listener`'s socket holds a wake-up or `timeout` passes.
///
/// iceoryx2's own `timed_wait` hands the timeout to the socket (`SO_RCVTIMEO`), which the kernel
/// keeps in whole jiffies: here (250 Hz) a 100 µs wait took 8 ms and a 5 ms one 12 ms, so a
/// real-time simulator waiting out its period overran it and every tick after it was late.
/// `ppoll` keeps nanoseconds.
fn sleep_until_woken(listener: &Listener<Svc>, timeout: Duration) -> Result<(), LinkError> {
    use rustix::event::{PollFd, PollFlags, Timespec, poll};
    // SAFETY: `native_handle` is the listener's own socket, open as long as `listener` lives;
    // `borrow_raw` borrows it for this call only, which `listener` outlives, and nothing
    // closes it meanwhile.
    #[allow(unsafe_code)]
    let fd =
        unsafe { rustix::fd::BorrowedFd::borrow_raw(listener.file_descriptor().native_handle()) };
    let mut fds = [PollFd::new(&fd, PollFlags::IN)];
    let ts = Timespec {
        tv_sec: i64::try_from(timeout.as_secs()).unwrap_or(i64::MAX),
        tv_nsec: i64::from(timeout.subsec_nanos()),
    };
    match poll(&mut fds, Some(&ts)) {
        // A signal ends the sleep early, as a wake-up would: the caller looks and waits again.
        Ok(_) | Err(rustix::io::Errno::INTR) => Ok(()),
        Err(e) => Err(LinkError {
            what: "wait for the peer".into(),
            why: e.to_string(),
        }),
    }
}

/// Whether a sample is at hand: one held already, or one `receive` brings, which is then held.
/// An error ends the spin too; the next receive call meets it again and reports it.
fn hold<T: Copy, E>(
    held: &Cell<Option<T>>,
    receive: impl FnOnce() -> Result<Option<T>, E>,
) -> bool {
    if held.get().is_some() {
        return true;
    }
    match receive() {
        Ok(Some(x)) => {
            held.set(Some(x));
            true
        }
        Ok(None) => false,
        Err(_) => true,
    }
}

/// The simulator's ports.
pub struct SimLink {
    node: Node<Svc>,
    observation: Publisher<Svc, Observation, ()>,
    mission: Publisher<Svc, MissionMessage, ()>,
    heartbeat_out: Publisher<Svc, Heartbeat, ()>,
    command: Subscriber<Svc, Command, CommandStamp>,
    heartbeat_in: Subscriber<Svc, Heartbeat, ()>,
    wake_peer: Notifier<Svc>,
    wake_me: Listener<Svc>,
    waiting: Waiting,
    /// A command the busy-poll wait received, for the next `receive_command`.
    held: Cell<Option<(Command, CommandStamp)>>,
}

impl SimLink {
    /// Opens (or creates) the run's services as the simulator.
    pub fn open(run: &RunId, waiting: Waiting) -> Result<Self, LinkError> {
        let s = RunServices::open("vnplv-sim", run)?;
        Ok(Self {
            observation: publisher!(s.observation),
            mission: publisher!(s.mission),
            heartbeat_out: publisher!(s.heartbeat_sim),
            command: subscriber!(s.command),
            heartbeat_in: subscriber!(s.heartbeat_ctl),
            wake_peer: notifier!(s.wake_ctl),
            wake_me: listener!(s.wake_sim),
            node: s.node,
            waiting,
            held: Cell::new(None),
        })
    }

    /// Publishes an observation (not yet waking the controller).
    pub fn send_observation(&self, obs: &Observation) -> Result<(), LinkError> {
        self.observation
            .send_copy(*obs)
            .map(drop)
            .map_err(err("send observation"))
    }

    /// Publishes a mission order.
    pub fn send_mission(&self, m: &MissionMessage) -> Result<(), LinkError> {
        self.mission
            .send_copy(*m)
            .map(drop)
            .map_err(err("send mission"))
    }

    /// Publishes a heartbeat.
    pub fn send_heartbeat(&self, h: &Heartbeat) -> Result<(), LinkError> {
        self.heartbeat_out
            .send_copy(*h)
            .map(drop)
            .map_err(err("send heartbeat"))
    }

    /// Wakes the controller.
    pub fn wake_peer(&self) -> Result<(), LinkError> {
        self.wake_peer
            .notify()
            .map(drop)
            .map_err(err("wake the controller"))
    }

    /// Waits for the controller's wake-up, at most `timeout`, kept coarsely if none comes
    /// (see [`SimLink::wait_precisely`]).
    pub fn wait(&self, timeout: Duration) -> Result<(), LinkError> {
        self.wait_with(Expiry::Coarse, timeout)
    }

    /// Waits for the controller's wake-up, at most `timeout`, kept to tens of microseconds if
    /// none comes: for a wait that usually runs out (a real-time period), where [`wait`]'s
    /// jiffies would overrun it. A wake-up costs one syscall more.
    ///
    /// [`wait`]: SimLink::wait
    pub fn wait_precisely(&self, timeout: Duration) -> Result<(), LinkError> {
        self.wait_with(Expiry::Precise, timeout)
    }

    fn wait_with(&self, expiry: Expiry, timeout: Duration) -> Result<(), LinkError> {
        wait_on(self.waiting, expiry, &self.wake_me, timeout, || {
            hold(&self.held, || {
                self.command
                    .receive()
                    .map(|s| s.map(|s| (*s.payload(), *s.user_header())))
            })
        })
    }

    /// The next command with its stamp, unchecked.
    pub fn receive_command(&self) -> Result<Option<(Command, CommandStamp)>, LinkError> {
        if let Some(held) = self.held.take() {
            return Ok(Some(held));
        }
        Ok(self
            .command
            .receive()
            .map_err(err("receive command"))?
            .map(|s| (*s.payload(), *s.user_header())))
    }

    /// The next heartbeat of the controller, unchecked.
    pub fn receive_heartbeat(&self) -> Result<Option<Heartbeat>, LinkError> {
        Ok(self
            .heartbeat_in
            .receive()
            .map_err(err("receive heartbeat"))?
            .map(|s| *s.payload()))
    }

    /// Whether SIGINT or SIGTERM asked this process to stop.
    pub fn stop_requested(&self) -> bool {
        self.node.wait(Duration::ZERO).is_err()
    }
}

/// The controller's ports.
pub struct ControllerLink {
    node: Node<Svc>,
    observation: Subscriber<Svc, Observation, ()>,
    mission: Subscriber<Svc, MissionMessage, ()>,
    heartbeat_in: Subscriber<Svc, Heartbeat, ()>,
    command: Publisher<Svc, Command, CommandStamp>,
    heartbeat_out: Publisher<Svc, Heartbeat, ()>,
    wake_peer: Notifier<Svc>,
    wake_me: Listener<Svc>,
    waiting: Waiting,
    /// An observation the busy-poll wait received, for the next `receive_observation`.
    held: Cell<Option<Observation>>,
}

impl ControllerLink {
    /// Opens (or creates) the run's services as the controller.
    pub fn open(run: &RunId, waiting: Waiting) -> Result<Self, LinkError> {
        let s = RunServices::open("vnplv-controller", run)?;
        Ok(Self {
            observation: subscriber!(s.observation),
            mission: subscriber!(s.mission),
            heartbeat_in: subscriber!(s.heartbeat_sim),
            command: publisher!(s.command),
            heartbeat_out: publisher!(s.heartbeat_ctl),
            wake_peer: notifier!(s.wake_sim),
            wake_me: listener!(s.wake_ctl),
            node: s.node,
            waiting,
            held: Cell::new(None),
        })
    }

    /// The next observation, unchecked.
    pub fn receive_observation(&self) -> Result<Option<Observation>, LinkError> {
        if let Some(held) = self.held.take() {
            return Ok(Some(held));
        }
        Ok(self
            .observation
            .receive()
            .map_err(err("receive observation"))?
            .map(|s| *s.payload()))
    }

    /// The next mission order, unchecked.
    pub fn receive_mission(&self) -> Result<Option<MissionMessage>, LinkError> {
        Ok(self
            .mission
            .receive()
            .map_err(err("receive mission"))?
            .map(|s| *s.payload()))
    }

    /// The next heartbeat of the simulator, unchecked.
    pub fn receive_heartbeat(&self) -> Result<Option<Heartbeat>, LinkError> {
        Ok(self
            .heartbeat_in
            .receive()
            .map_err(err("receive heartbeat"))?
            .map(|s| *s.payload()))
    }

    /// Publishes a command with its stamp (not yet waking the simulator).
    pub fn send_command(&self, c: &Command, stamp: CommandStamp) -> Result<(), LinkError> {
        let mut s = self.command.loan_uninit().map_err(err("loan command"))?;
        *s.user_header_mut() = stamp;
        s.write_payload(*c)
            .send()
            .map(drop)
            .map_err(err("send command"))
    }

    /// Publishes a heartbeat.
    pub fn send_heartbeat(&self, h: &Heartbeat) -> Result<(), LinkError> {
        self.heartbeat_out
            .send_copy(*h)
            .map(drop)
            .map_err(err("send heartbeat"))
    }

    /// Wakes the simulator.
    pub fn wake_peer(&self) -> Result<(), LinkError> {
        self.wake_peer
            .notify()
            .map(drop)
            .map_err(err("wake the simulator"))
    }

    /// Waits for the simulator's wake-up, at most `timeout`.
    pub fn wait(&self, timeout: Duration) -> Result<(), LinkError> {
        wait_on(self.waiting, Expiry::Coarse, &self.wake_me, timeout, || {
            hold(&self.held, || {
                self.observation.receive().map(|s| s.map(|s| *s.payload()))
            })
        })
    }

    /// Whether SIGINT or SIGTERM asked this process to stop.
    pub fn stop_requested(&self) -> bool {
        self.node.wait(Duration::ZERO).is_err()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_busy_poll_wait_hands_on_what_it_took_and_loses_nothing() {
        let run = RunId::fresh();
        let sim = SimLink::open(&run, Waiting::BusyPoll).expect("open the simulator's ports");
        let ctl = ControllerLink::open(&run, Waiting::BusyPoll).expect("open the ports");
        let obs = |tick| Observation {
            tick,
            ..Observation::default()
        };
        sim.send_observation(&obs(1)).expect("send");
        sim.send_observation(&obs(2)).expect("send");
        // The first wait takes tick 1; a second must not take tick 2 over it.
        ctl.wait(Duration::from_secs(5)).expect("wait");
        ctl.wait(Duration::from_secs(5)).expect("wait");
        let ticks: Vec<u64> = std::iter::from_fn(|| ctl.receive_observation().expect("receive"))
            .map(|o| o.tick)
            .collect();
        assert_eq!(ticks, [1, 2]);

        let c = Command::all_stop(7, 3, crate::interfaces::ControllerStatus::Ok);
        ctl.send_command(&c, CommandStamp { compute_ns: 42 })
            .expect("send command");
        sim.wait(Duration::from_secs(5)).expect("wait");
        let got = sim
            .receive_command()
            .expect("receive")
            .map(|(c, s)| (c.tick, s));
        assert_eq!(got, Some((7, CommandStamp { compute_ns: 42 })));
        assert!(sim.receive_command().expect("receive").is_none());
        // With nothing to take, the wait ends at its timeout.
        let t = Instant::now();
        sim.wait(Duration::from_millis(20)).expect("wait");
        assert!(t.elapsed() >= Duration::from_millis(20));
    }

    #[test]
    fn a_blocking_wait_shorter_than_a_microsecond_returns() {
        let run = RunId::fresh();
        let (done, finished) = std::sync::mpsc::channel();
        // On its own thread: the bug blocked it for ever, and the test must say so, not hang.
        std::thread::spawn(move || {
            let link = SimLink::open(&run, Waiting::Blocking).expect("open the ports");
            for ns in [0, 1, 500, 999, 1_000] {
                link.wait(Duration::from_nanos(ns)).expect("wait");
                link.wait_precisely(Duration::from_nanos(ns)).expect("wait");
            }
            let _ = done.send(());
        });
        assert!(
            finished.recv_timeout(Duration::from_secs(20)).is_ok(),
            "a wait of under a microsecond blocked"
        );
    }
}
