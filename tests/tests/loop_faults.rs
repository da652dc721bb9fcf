//! Faults in the closed loop, injected by the test on processes it starts and kills by their
//! ids: a controller killed mid-mission and restarted, a simulator killed, a controller
//! stopped in real time, a controller heard back in the mission after its loss or restarted
//! inside the heartbeat timeout, malformed messages of every kind on the wire, either node
//! stopped by SIGINT or SIGTERM, a run or soak stopped early. Every wait is bounded.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;
use vnplv_controller::interfaces::{
    Command as Cmd, ControllerStatus, Heartbeat, MissionKind, NodeHealth, NodeRole, Observation,
    Order,
};
use vnplv_link::{ControllerLink, RunId, SimLink, Waiting};
use vnplv_tests::{workspace_bin, workspace_root};

/// A child killed (by its id) when dropped.
struct Node(Child);

impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Sends `sig` to process `pid`.
fn kill(sig: &str, pid: u32) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .expect("run kill")
        .success();
    assert!(ok, "kill {sig} {pid} failed");
}

impl Node {
    fn signal(&self, sig: &str) {
        kill(sig, self.0.id());
    }

    /// Its exit status within `limit`, and what it wrote on its stdout and stderr (empty
    /// where not piped).
    fn output_within(&mut self, limit: Duration) -> (std::process::ExitStatus, String, String) {
        let status = self.wait_exit(limit).expect("it ended");
        let (mut out, mut err) = (String::new(), String::new());
        use std::io::Read;
        if let Some(mut o) = self.0.stdout.take() {
            let _ = o.read_to_string(&mut out);
        }
        if let Some(mut e) = self.0.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
        (status, out, err)
    }

    fn wait_exit(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        let until = Instant::now() + limit;
        while Instant::now() < until {
            if let Some(s) = self.0.try_wait().unwrap() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }
}

fn run_id(name: &str) -> String {
    format!("{name}-{}", std::process::id())
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vnplv-faults-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn controller(run: &str, extra: &[&str], stderr: Stdio) -> Node {
    controller_with(run, "greedy", extra, stderr)
}

/// A controller process steering with `policy` (`greedy`, or an ONNX file).
fn controller_with(run: &str, policy: &str, extra: &[&str], stderr: Stdio) -> Node {
    Node(
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .args(["node", "controller", "--run-id", run, "--policy", policy])
            .args(extra)
            .stdout(Stdio::null())
            .stderr(stderr)
            .spawn()
            .expect("start the controller"),
    )
}

/// A simulator's progress lines, and its log (stderr) to quote when a wait fails.
struct Progress {
    lines: mpsc::Receiver<String>,
    log: PathBuf,
}

/// A simulator with its progress lines sent to the returned channel and its stderr kept next
/// to its record.
fn sim(run: &str, record: &Path, extra: &[&str]) -> (Node, Progress) {
    let log = record.with_extension("sim.log");
    let stderr = std::fs::File::create(&log).expect("the simulator's log");
    let mut child = Command::new(workspace_bin("vnplv"))
        .current_dir(workspace_root())
        .args(["node", "sim", "--run-id", run, "--obstacles", "none"])
        .args(["--missions-per-bin", "1", "--progress-lines"])
        .args(["--record", record.to_str().unwrap()])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .expect("start the simulator");
    let out = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for l in BufReader::new(out).lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    (Node(child), Progress { lines: rx, log })
}

impl Progress {
    /// The last lines the simulator logged.
    fn log_tail(&self) -> String {
        let log = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = log.lines().collect();
        lines[lines.len().saturating_sub(15)..].join("\n")
    }
}

/// Waits for the first finished mission; on failure says whether the simulator was still
/// running (timeout) or had exited (disconnected), and what it logged.
fn first_progress(p: &Progress) {
    match p.lines.recv_timeout(Duration::from_secs(60)) {
        Ok(l) => assert!(l.starts_with("progress"), "{l}"),
        Err(e) => panic!(
            "no first mission within 60 s ({e:?}); the simulator's log ends:\n{}",
            p.log_tail()
        ),
    }
}

/// Waits for the simulator to finish its run; on failure quotes its log.
fn run_ends(s: &mut Node, p: &Progress, limit: Duration) -> std::process::ExitStatus {
    s.wait_exit(limit).unwrap_or_else(|| {
        panic!(
            "the run did not end within {limit:?}; the simulator's log ends:\n{}",
            p.log_tail()
        )
    })
}

fn record(path: &PathBuf) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("the record")).unwrap()
}

fn events<'a>(r: &'a Value, kind: &str) -> Vec<&'a Value> {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["event"] == kind)
        .collect()
}

/// The record's events, one `kind@tick` each, for a failure message (the whole record, with
/// its tracks, is 100 KB).
fn event_summary(r: &Value) -> String {
    r["events"]
        .as_array()
        .map(|v| {
            v.iter()
                .map(|e| format!("{}@{}", e["event"].as_str().unwrap_or("?"), e["tick"]))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default()
}

/// The test playing the controller, with its own ports, against a simulator it starts.
struct FakeRun {
    link: ControllerLink,
    /// The process id its heartbeats give: another one plays a restarted controller.
    pid: u32,
    seq: u64,
    sim: Node,
    progress: Progress,
    dir: PathBuf,
    rec: PathBuf,
    /// The mission orders received: (mission, kind, tick).
    orders: Vec<(u32, u8, u64)>,
}

impl FakeRun {
    fn start(name: &str, sim_extra: &[&str]) -> Self {
        let run = run_id(name);
        let dir = scratch(name);
        let rec = dir.join("record.json");
        let id: RunId = run.parse().unwrap();
        let link = ControllerLink::open(&id, Waiting::Blocking).unwrap();
        let (sim, progress) = sim(&run, &rec, sim_extra);
        Self {
            link,
            pid: 1,
            seq: 0,
            sim,
            progress,
            dir,
            rec,
            orders: Vec::new(),
        }
    }

    /// One heartbeat, as a running controller.
    fn beat(&mut self) {
        self.beat_as(NodeHealth::Running);
    }

    fn beat_as(&mut self, health: NodeHealth) {
        // A later pid is a later process here (a restart is both).
        let h = Heartbeat::new(self.seq, self.pid, NodeRole::Controller, health)
            .started_at(u64::from(self.pid));
        self.link.send_heartbeat(&h).unwrap();
        self.seq += 1;
    }

    /// From now on, a new controller process: another pid, its heartbeats counted from 0.
    fn restart(&mut self) {
        self.pid += 1;
        self.seq = 0;
    }

    /// Takes in the mission orders waiting.
    fn take_orders(&mut self) {
        while let Some(m) = self.link.receive_mission().unwrap() {
            self.orders.push((m.mission, m.kind, m.tick));
        }
    }

    /// Whether the simulator is still sailing.
    fn sailing(&mut self) -> bool {
        self.sim.0.try_wait().unwrap().is_none()
    }

    /// Sends `c` and wakes the simulator.
    fn answer(&self, c: &Cmd) {
        self.link.send_command(c, Default::default()).unwrap();
        self.link.wake_peer().unwrap();
    }

    /// Beats and hands each observation to `each` until the simulator's run ends (within
    /// `secs`), then its record, the run having succeeded.
    fn sail(&mut self, secs: u64, each: impl FnMut(&mut Self, Observation)) -> Value {
        let (status, record) = self.sail_to_the_end(secs, each);
        assert!(status.success(), "{}", self.progress.log_tail());
        record
    }

    /// The same, however the simulator's run ended: its exit status and record.
    fn sail_to_the_end(
        &mut self,
        secs: u64,
        mut each: impl FnMut(&mut Self, Observation),
    ) -> (std::process::ExitStatus, Value) {
        let until = Instant::now() + Duration::from_secs(secs);
        while self.sailing() && Instant::now() < until {
            self.link.wait(Duration::from_millis(5)).unwrap();
            self.beat();
            while let Some(obs) = self.link.receive_observation().unwrap() {
                each(self, obs);
            }
        }
        let status = run_ends(&mut self.sim, &self.progress, Duration::from_secs(5));
        (status, record(&self.rec))
    }
}

#[test]
fn killed_controller_stops_the_vessel_and_a_restarted_one_finishes_the_mission() {
    let run = run_id("kill-ctl");
    let dir = scratch("kill-ctl");
    let rec = dir.join("record.json");
    let first = controller(&run, &[], Stdio::null());
    let (mut s, rx) = sim(&run, &rec, &["--controller-timeout-ms", "300"]);
    first_progress(&rx);
    first.signal("-KILL");
    drop(first);
    std::thread::sleep(Duration::from_millis(500));
    // A restart after a crash: the dead node's ports must not be in the way.
    let second_log = dir.join("second-controller.log");
    let log = std::fs::File::create(&second_log).expect("the controller's log");
    let _second = controller(&run, &[], Stdio::from(log));
    let status = run_ends(&mut s, &rx, Duration::from_secs(120));
    assert!(
        status.success(),
        "the simulator failed ({status}); its log ends:\n{}\nthe restarted controller logged:\n{}",
        rx.log_tail(),
        std::fs::read_to_string(&second_log).unwrap_or_default()
    );
    let r = record(&rec);
    assert!(r["ipc"]["controller_lost"].as_u64().unwrap() >= 1);
    let lost = events(&r, "controller_lost");
    let stop = events(&r, "all_stop");
    assert!(!lost.is_empty() && !stop.is_empty());
    let last = lost[0]["last_answered"].as_u64().unwrap_or(0);
    let stopped = stop[0]["tick"].as_u64().unwrap();
    assert!(
        stopped - last <= 3,
        "all-stop at tick {stopped}, last answer {last}"
    );
    // The restarted controller is sent the interrupted mission again, unless the loss fell on
    // that mission's last tick: then the next mission's start is its first order, and there is
    // nothing to resume (the interleaving that once failed here, lost at 29, found at 30).
    if events(&r, "resumed").is_empty() {
        let lost_tick = lost[0]["tick"].as_u64().unwrap();
        let back = events(&r, "controller_found")
            .into_iter()
            .filter_map(|e| e["tick"].as_u64())
            .find(|&t| t > lost_tick);
        let later_missions = r["missions"].as_array().unwrap().len() as u64
            > lost[0]["mission"].as_u64().unwrap() + 1;
        assert!(
            back == Some(lost_tick + 1) && later_missions,
            "no resume, and the controller was not back at the next mission's start; events: {}",
            event_summary(&r)
        );
    }
    // Every mission ended, the interrupted one included, and greedy without traffic arrives.
    let o = &r["report"]["outcomes"];
    let missions = r["missions"].as_array().unwrap().len() as u64;
    assert_eq!(o["arrive"].as_u64().unwrap(), missions, "{o}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn killed_simulator_is_reported_and_a_new_one_runs_on_the_same_services() {
    let run = run_id("kill-sim");
    let dir = scratch("kill-sim");
    let rec = dir.join("record.json");
    let mut c = Node(
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .args(["node", "controller", "--run-id", &run, "--policy", "greedy"])
            .args(["--on-sim-lost", "exit", "--sim-timeout-ms", "300"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let (s, rx) = sim(&run, &rec, &[]);
    first_progress(&rx);
    s.signal("-KILL");
    drop(s);
    let status = c
        .wait_exit(Duration::from_secs(10))
        .expect("the controller exits");
    assert_eq!(status.code(), Some(3));
    let mut err = String::new();
    std::io::Read::read_to_string(c.0.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(err.contains("sim_lost"), "{err}");
    // Same run id again, after the crash: no stale-service error on either side.
    let _c2 = controller(&run, &[], Stdio::null());
    let (mut s2, rx2) = sim(&run, &rec, &[]);
    let status = run_ends(&mut s2, &rx2, Duration::from_secs(120));
    assert!(status.success());
    assert_eq!(record(&rec)["ipc"]["lost_ticks"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stopped_controller_in_real_time_counts_misses_and_engages_the_failsafe() {
    let run = run_id("stop-ctl");
    let dir = scratch("stop-ctl");
    let rec = dir.join("record.json");
    let c = controller(&run, &[], Stdio::null());
    let (mut s, rx) = sim(&run, &rec, &["--mode", "realtime", "--period-ms", "5"]);
    first_progress(&rx);
    c.signal("-STOP");
    std::thread::sleep(Duration::from_millis(300));
    c.signal("-CONT");
    let status = run_ends(&mut s, &rx, Duration::from_secs(120));
    assert!(status.success());
    let r = record(&rec);
    assert!(
        r["ipc"]["deadline_misses"].as_u64().unwrap() >= 3,
        "{}",
        r["ipc"]
    );
    assert!(r["ipc"]["controller_lost"].as_u64().unwrap() >= 1);
    assert!(!events(&r, "all_stop").is_empty());
    // Recovery is the run completing after the stop. Whether it resumed the same mission or
    // began the next depends on how many all-stop periods the stop lasted under load (the
    // step limit may end the mission meanwhile), so `resumed` is not asserted here; the
    // lockstep kill test asserts it.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_commands_are_rejected_by_the_simulator() {
    let mut f = FakeRun::start("bad-cmd", &[]);
    let mut bad_sent = 0;
    let r = f.sail(60, |f, obs| {
        let stop = Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok);
        // A bad action byte, then an all-stop: the first is refused, the second sailed.
        f.link
            .send_command(&Cmd { action: 9, ..stop }, Default::default())
            .unwrap();
        f.answer(&stop);
        bad_sent += 1;
    });
    assert_eq!(
        r["ipc"]["rejected"].as_u64().unwrap(),
        bad_sent,
        "{}",
        r["ipc"]
    );
    assert_eq!(r["ipc"]["lost_ticks"], 0);
    assert!(!events(&r, "rejected").is_empty());
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn a_lockstep_tick_unanswered_three_times_stops_the_vessel_at_that_tick() {
    // Every lockstep loss the suite made was a heartbeat timeout or a stopping heartbeat: the
    // count of unanswered sends (3) was never reached, and any count passed. Here the
    // controller keeps beating but never answers tick 10.
    let mut f = FakeRun::start(
        "failsafe-lockstep",
        &[
            "--lockstep-timeout-ms",
            "100",
            "--controller-timeout-ms",
            "60000",
            "--total-missions",
            "2",
        ],
    );
    let unanswered = 10;
    let mut sends_of_it = 0;
    let r = f.sail(60, |f, obs| {
        if obs.tick == unanswered {
            sends_of_it += 1;
        } else {
            f.answer(&Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok));
        }
    });
    assert_eq!(sends_of_it, 3);
    assert_eq!(r["ipc"]["deadline_misses"], 3, "{}", r["ipc"]);
    assert_eq!(r["ipc"]["controller_lost"], 1, "{}", r["ipc"]);
    assert_eq!(r["ipc"]["lost_ticks"], 1, "{}", r["ipc"]);
    let lost = events(&r, "controller_lost");
    assert_eq!(lost[0]["last_answered"], unanswered - 1, "{}", r["events"]);
    assert_eq!(
        events(&r, "all_stop")[0]["tick"],
        unanswered,
        "{}",
        r["events"]
    );
    // Still beating, it is the controller found again at once, and given the mission back.
    assert_eq!(events(&r, "resumed").len(), 1, "{}", r["events"]);
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn in_real_time_the_last_command_holds_for_two_missed_periods_and_the_third_stops_the_vessel() {
    // Every fake controller answered all-stops, so a held command and the failsafe's all-stop
    // looked alike, and a failsafe at the fourth miss, or the twentieth, passed. Here the
    // controller follows the planner's route and falls silent for ticks 10, 11 and 12 of the
    // sixth mission (the 0.32° one, long enough to be under way then).
    use vnplv_interfaces::{LandGrid, RouteBuffers, RoutePlanner, WaypointTable};
    let dir = workspace_root().join("data/halifax");
    let map = std::fs::read(dir.join("map.bin")).unwrap();
    let table = std::fs::read(dir.join("waypoints.bin")).unwrap();
    let planner = RoutePlanner::new(
        WaypointTable::from_bytes(&table).unwrap(),
        LandGrid::from_bytes(&map).unwrap(),
    )
    .unwrap();
    let mut buf: Box<RouteBuffers<1024>> = Box::new(RouteBuffers::new());
    let mut route: (u32, Vec<[f32; 2]>) = (0, Vec::new());
    let mut f = FakeRun::start(
        "held-realtime",
        &["--mode", "realtime", "--period-ms", "30"],
    );
    let target = 6;
    let mut first: Option<u64> = None;
    let mut speed = std::collections::BTreeMap::new();
    // The compass move toward the first waypoint of the mission's route not yet reached.
    let mut toward = |obs: &Observation| {
        if route.0 != obs.mission {
            planner
                .route(obs.origin, obs.destination, &mut buf)
                .unwrap();
            route = (obs.mission, buf.waypoints().to_vec());
        }
        let at = obs.position;
        let near = |w: &[f32; 2]| (w[0] - at[0]).hypot(w[1] - at[1]) < 60.0;
        while route.1.len() > 1 && near(&route.1[0]) {
            route.1.remove(0);
        }
        let (dx, dy) = (route.1[0][0] - at[0], route.1[0][1] - at[1]);
        let best = vnplv_controller::interfaces::Action::ALL
            .into_iter()
            .max_by(|a, b| {
                let along = |x: &vnplv_controller::interfaces::Action| {
                    let (ux, uy) = x.unit();
                    ux * dx + uy * dy
                };
                along(a).total_cmp(&along(b))
            })
            .unwrap();
        Cmd {
            action: best as u8,
            ..Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok)
        }
    };
    let r = f.sail(180, |f, obs| {
        if obs.mission != target {
            f.answer(&toward(&obs));
            return;
        }
        let k = obs.tick - *first.get_or_insert(obs.tick);
        speed.insert(k, obs.velocity[0].hypot(obs.velocity[1]));
        if !(10..=12).contains(&k) {
            f.answer(&toward(&obs));
        }
    });
    let base = first.expect("the sixth mission sailed");
    let stop: Vec<_> = events(&r, "all_stop")
        .into_iter()
        .filter(|e| e["mission"] == target)
        .collect();
    assert_eq!(stop.len(), 1, "{}", r["events"]);
    assert_eq!(stop[0]["tick"], base + 12, "{}", r["events"]);
    let lost: Vec<_> = events(&r, "controller_lost")
        .into_iter()
        .filter(|e| e["mission"] == target)
        .collect();
    assert_eq!(lost[0]["last_answered"], base + 9, "{}", r["events"]);
    // Ticks 10 and 11 sailed on tick 9's move: the vessel kept its way; tick 12's all-stop
    // took it off.
    let v = |k: u64| {
        *speed
            .get(&k)
            .unwrap_or_else(|| panic!("no tick {k}: {speed:?}"))
    };
    assert!(v(11) > 0.8 * v(10) && v(12) > 0.8 * v(10), "{speed:?}");
    assert!(v(13) < 0.5 * v(12), "{speed:?}");
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn a_tick_still_owed_when_a_signal_stops_the_simulator_is_counted_lost() {
    // Real time: a tick missed just before a SIGTERM was never counted lost (its late answer
    // is waited for during the next tick, and the stop skipped that wait).
    let mut f = FakeRun::start(
        "owed-at-stop",
        &["--mode", "realtime", "--period-ms", "100"],
    );
    let unanswered = 5;
    let mut stopped = false;
    let (status, r) = f.sail_to_the_end(60, |f, obs| {
        if obs.tick == unanswered {
            return;
        }
        if obs.tick == unanswered + 1 && !stopped {
            // Inside the next period: tick 5's late answer is still awaited.
            kill("-TERM", f.sim.0.id());
            stopped = true;
        }
        f.answer(&Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok));
    });
    assert!(stopped && !status.success(), "{status}");
    assert_eq!(r["ipc"]["lost_ticks"], 1, "{}", r["ipc"]);
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn a_malformed_late_answer_leaves_its_tick_lost_not_settled() {
    // Real time: a late command for the missed tick settled it before it was validated, so
    // an answer with an action byte of 9 was neither refused nor its tick counted lost.
    let mut f = FakeRun::start(
        "bad-late-answer",
        &[
            "--mode",
            "realtime",
            "--period-ms",
            "30",
            "--total-missions",
            "1",
        ],
    );
    let late = 10;
    let mut owed: Option<Cmd> = None;
    let r = f.sail(120, |f, obs| {
        let stop = Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok);
        if obs.tick == late {
            owed = Some(Cmd { action: 9, ..stop });
            return;
        }
        if let Some(bad) = owed.take() {
            f.answer(&bad);
        }
        f.answer(&stop);
    });
    assert!(r["ipc"]["rejected"].as_u64().unwrap() >= 1, "{}", r["ipc"]);
    assert!(
        r["ipc"]["lost_ticks"].as_u64().unwrap() >= 1,
        "{}",
        r["ipc"]
    );
    let refused = events(&r, "rejected");
    assert!(
        refused
            .iter()
            .any(|e| e["why"].as_str().unwrap().contains("action")),
        "{}",
        r["events"]
    );
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn a_controller_lost_at_a_missions_last_tick_is_waited_for_before_the_next_mission() {
    // A loss whose all-stop tick also ended the mission (here its step limit) left the
    // controller lost into the next mission, whose first tick then went to it: three timeouts
    // more and a second tick sailed without a controller. (Stop 13 had fixed the wait that
    // followed forgetting a controller heard back in that exchange.)
    let mut f = FakeRun::start("back-next-mission", &["--controller-wait-s", "5"]);
    // All-stops keep the vessel at its origin, so the first mission ends at its 100th tick
    // (tick 99) by the step limit; the controller falls silent there for 1.5 s.
    let last_tick_of_first = 99;
    let mut silent_since: Option<Instant> = None;
    let until = Instant::now() + Duration::from_secs(60);
    while f.sailing() && Instant::now() < until {
        f.link.wait(Duration::from_millis(5)).unwrap();
        if silent_since.is_some_and(|t| t.elapsed() > Duration::from_millis(1_500)) {
            silent_since = None;
        }
        if silent_since.is_none() {
            f.beat();
        }
        while let Some(obs) = f.link.receive_observation().unwrap() {
            if obs.mission == 1 && obs.tick == last_tick_of_first && silent_since.is_none() {
                silent_since = Some(Instant::now());
            }
            if silent_since.is_some() {
                continue;
            }
            f.answer(&Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok));
        }
    }
    let status = run_ends(&mut f.sim, &f.progress, Duration::from_secs(5));
    assert!(status.success(), "{}", f.progress.log_tail());
    let r = record(&f.rec);
    assert_eq!(r["ipc"]["controller_lost"], 1, "{}", r["ipc"]);
    assert_eq!(r["ipc"]["lost_ticks"], 1, "{}", r["ipc"]);
    let found = events(&r, "controller_found");
    assert_eq!(found.len(), 2, "{}", r["events"]);
    assert_eq!(found[1]["tick"], last_tick_of_first + 1, "{}", r["events"]);
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn malformed_observations_are_answered_with_a_status() {
    let (link, _c) = played_simulator("bad-obs", Stdio::null());
    let until = Instant::now() + Duration::from_secs(30);
    let mut answer = None;
    let mut seq = 0;
    let bad = Observation {
        tick: 1,
        mission: 1,
        heading: f32::NAN,
        ..Default::default()
    };
    while answer.is_none() && Instant::now() < until {
        link.send_heartbeat(&Heartbeat::new(
            seq,
            1,
            NodeRole::Simulator,
            NodeHealth::Running,
        ))
        .unwrap();
        seq += 1;
        link.send_observation(&bad).unwrap();
        link.wake_peer().unwrap();
        link.wait(Duration::from_millis(20)).unwrap();
        while let Some((c, _)) = link.receive_command().unwrap() {
            answer = Some(c);
        }
    }
    let c = answer.expect("an answer within 30 s");
    assert_eq!(c.tick, 1);
    assert_eq!(c.status, ControllerStatus::InvalidObservation as u8);
    assert_eq!(c.action, vnplv_controller::interfaces::ALL_STOP);
    link.send_heartbeat(&Heartbeat::new(
        seq,
        1,
        NodeRole::Simulator,
        NodeHealth::Stopping,
    ))
    .unwrap();
}

/// The ids of the live processes of run `run`'s nodes (a zombie's command line is empty).
fn node_pids(run: &str) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| {
        let pid: u32 = e.ok()?.file_name().to_str()?.parse().ok()?;
        let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
        let args: Vec<&[u8]> = cmd.split(|&b| b == 0).collect();
        let ours = args.contains(&&b"node"[..]) && args.contains(&run.as_bytes());
        ours.then_some(pid)
    })
    .collect()
}

/// `vnplv run` of greedy in real time without traffic under `run`, its output piped when
/// `piped` (else discarded).
fn realtime_run(run: &str, extra: &[&str], piped: bool) -> Node {
    let out = || if piped { Stdio::piped() } else { Stdio::null() };
    Node(
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .args(["run", "--run-id", run, "--policy", "greedy"])
            .args(["--obstacles", "none", "--mode", "realtime"])
            .args(extra)
            .stdout(out())
            .stderr(out())
            .spawn()
            .expect("start vnplv run"),
    )
}

#[test]
fn the_nodes_of_a_killed_vnplv_run_do_not_sail_on() {
    // Killing only `vnplv run`, as a supervisor does, left both nodes sailing to the end.
    let run = run_id("orphans");
    let mut parent = realtime_run(&run, &["--missions-per-bin", "3"], false);
    let until = Instant::now() + Duration::from_secs(60);
    while node_pids(&run).len() < 2 {
        assert!(Instant::now() < until, "the run's nodes did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    parent.signal("-KILL");
    assert!(parent.wait_exit(Duration::from_secs(10)).is_some());
    let until = Instant::now() + Duration::from_secs(20);
    while !node_pids(&run).is_empty() {
        assert!(
            Instant::now() < until,
            "nodes {:?} outlived their run by 20 s",
            node_pids(&run)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = std::fs::remove_dir_all(std::env::temp_dir().join(format!("vnplv-run-{run}")));
}

/// Sends `sig` to run `run`'s controller mid-run (once the simulator has found it: a loaded
/// CI machine can take seconds to load the map, then a few ticks later), waits for `parent`
/// to end, and returns its status, stdout and stderr.
fn signal_the_controller_mid_run(
    run: &str,
    parent: &mut Node,
    sig: &str,
) -> (std::process::ExitStatus, String, String) {
    signal_a_node_mid_run(run, parent, b"controller", sig)
}

/// As [`signal_the_controller_mid_run`], for the node whose role (`node ROLE`) is `role`.
fn signal_a_node_mid_run(
    run: &str,
    parent: &mut Node,
    role: &[u8],
    sig: &str,
) -> (std::process::ExitStatus, String, String) {
    let controller = || {
        node_pids(run).into_iter().find(|p| {
            std::fs::read(format!("/proc/{p}/cmdline"))
                .is_ok_and(|c| c.split(|&b| b == 0).any(|a| a == role))
        })
    };
    let until = Instant::now() + Duration::from_secs(60);
    let log = std::env::temp_dir().join(format!("vnplv-run-{run}/sim.log"));
    let pid = loop {
        let found = std::fs::read_to_string(&log).is_ok_and(|l| l.contains("controller_found"));
        if let (Some(pid), true) = (controller(), found) {
            break pid;
        }
        assert!(Instant::now() < until, "the run's controller did not join");
        std::thread::sleep(Duration::from_millis(20));
    };
    std::thread::sleep(Duration::from_millis(300));
    kill(sig, pid);
    let ended = parent.output_within(Duration::from_secs(120));
    let _ = std::fs::remove_dir_all(std::env::temp_dir().join(format!("vnplv-run-{run}")));
    ended
}

#[test]
fn a_run_whose_controller_dies_reports_and_fails() {
    // The simulator sailed on without it and `vnplv run` exited 0, and a soak counted such a
    // crash as none (its crash count was a constant).
    let run = run_id("ctl-dies");
    let extra = ["--missions-per-bin", "1", "--period-ms", "10", "--json"];
    let mut parent = realtime_run(&run, &extra, true);
    let (status, out, err) = signal_the_controller_mid_run(&run, &mut parent, "-KILL");
    assert!(!status.success(), "{err}");
    assert!(err.contains("controller process died"), "{err}");
    let report: Value = serde_json::from_str(&out).expect("the report is still printed");
    assert!(
        report["ipc"]["controller_lost"].as_u64().unwrap() >= 1,
        "{report}"
    );
    // Every mission was sailed (on all-stops): the run did not end early, the exit says why
    // it failed.
    assert!(report["ended_early"].is_null(), "{report}");
}

#[test]
fn a_realtime_run_whose_controller_dies_gives_up_after_the_controller_wait() {
    // Real time never applied `--controller-wait-s`: every remaining mission drifted
    // all-stop to its step limit, one period a tick (here 300 missions of up to a second).
    let run = run_id("ctl-dies-realtime");
    let extra = ["--missions-per-bin", "100", "--period-ms", "10", "--json"];
    let mut parent = realtime_run(
        &run,
        &[&extra[..], &["--controller-wait-s", "2"]].concat(),
        true,
    );
    let (status, out, err) = signal_the_controller_mid_run(&run, &mut parent, "-KILL");
    assert_blames_the_controller(status, &err, "died");
    // The report says itself that it is of a run cut short.
    let report: Value = serde_json::from_str(&out).expect("the report is still printed");
    let why = report["ended_early"].as_str().unwrap_or_default();
    assert!(why.contains("no controller"), "{report}");
}

/// `vnplv run --json` of greedy in lockstep without traffic under `run`, giving up 2 s after
/// its controller is lost.
fn lockstep_run(run: &str) -> Node {
    lockstep_run_printing(run, "--json")
}

/// `lockstep_run` printing its report as `format` says (`--json`, or `--png FILE`: text).
fn lockstep_run_printing(run: &str, format: &str) -> Node {
    let format: Vec<&str> = format.split_whitespace().collect();
    Node(
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .args(["run", "--run-id", run, "--policy", "greedy"])
            .args(format)
            .args(["--obstacles", "none", "--missions-per-bin", "100"])
            .args(["--controller-wait-s", "2"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start vnplv run"),
    )
}

#[test]
fn a_lockstep_run_whose_controller_dies_names_it_not_the_simulator() {
    // In lockstep the simulator waits for another controller and gives up; the run blamed
    // the simulator.
    let run = run_id("ctl-dies-lockstep");
    let mut parent = lockstep_run(&run);
    let (status, out, err) = signal_the_controller_mid_run(&run, &mut parent, "-KILL");
    assert_blames_the_controller(status, &err, "died");
    // What was sailed until then is reported, not lost with the run.
    let report: Value = serde_json::from_str(&out).expect("the report is still printed");
    assert_eq!(report["ipc"]["controller_lost"], 1, "{report}");
    assert!(
        report["outcomes"]["arrive"].as_u64().unwrap() >= 1,
        "{report}"
    );
}

/// The test playing the simulator, with its own ports, and a greedy controller process on the
/// same run with its stderr to `stderr`.
fn played_simulator(name: &str, stderr: Stdio) -> (SimLink, Node) {
    played_simulator_with(name, "greedy", stderr)
}

fn played_simulator_with(name: &str, policy: &str, stderr: Stdio) -> (SimLink, Node) {
    let run = run_id(name);
    let id: RunId = run.parse().unwrap();
    let link = SimLink::open(&id, Waiting::Blocking).unwrap();
    (link, controller_with(&run, policy, &[], stderr))
}

/// Waits until `link` hears a controller heartbeat of `health`, sending the simulator's own
/// heartbeats meanwhile (so that the controller is not waiting for a simulator).
fn hear_controller(link: &SimLink, health: NodeHealth, limit: Duration) -> bool {
    let until = Instant::now() + limit;
    let mut seq = 0;
    while Instant::now() < until {
        let h = Heartbeat::new(seq, 1, NodeRole::Simulator, NodeHealth::Running);
        link.send_heartbeat(&h).unwrap();
        seq += 1;
        while let Some(h) = link.receive_heartbeat().unwrap() {
            if h.health == health as u8 {
                return true;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

#[test]
fn a_controller_stopped_by_a_signal_while_it_waits_says_so_and_exits_cleanly() {
    // The wait's `recvfrom` fails with EINTR on a signal, and the node ended on that error
    // ("InterruptSignal", exit 1) before it looked for the stop request: no `Stopping`
    // heartbeat, and a simulator that saw a crash.
    for sig in ["-INT", "-TERM"] {
        let (link, mut c) = played_simulator(&format!("signal-ctl{sig}"), Stdio::piped());
        assert!(
            hear_controller(&link, NodeHealth::Running, Duration::from_secs(60)),
            "the controller did not start"
        );
        c.signal(sig);
        let status = c.wait_exit(Duration::from_secs(10)).expect("it exits");
        let mut err = String::new();
        std::io::Read::read_to_string(c.0.stderr.as_mut().unwrap(), &mut err).unwrap();
        assert!(status.success(), "kill {sig}: {status}; {err}");
        assert!(
            hear_controller(&link, NodeHealth::Stopping, Duration::from_secs(1)),
            "kill {sig}: no Stopping heartbeat; {err}"
        );
    }
}

#[test]
fn a_simulator_stopped_by_a_signal_while_it_waits_says_so_and_exits_cleanly() {
    for sig in ["-INT", "-TERM"] {
        let name = format!("signal-sim{sig}");
        let run = run_id(&name);
        let id: RunId = run.parse().unwrap();
        let link = ControllerLink::open(&id, Waiting::Blocking).unwrap();
        let dir = scratch(&name);
        let (mut s, p) = sim(&run, &dir.join("record.json"), &[]);
        // Its first heartbeat: it is up, waiting for a controller that never comes.
        let until = Instant::now() + Duration::from_secs(60);
        while link.receive_heartbeat().unwrap().is_none() {
            assert!(Instant::now() < until, "the simulator did not start");
            std::thread::sleep(Duration::from_millis(5));
        }
        s.signal(sig);
        s.wait_exit(Duration::from_secs(10)).expect("it exits");
        let log = std::fs::read_to_string(&p.log).unwrap();
        assert!(log.contains("stopped by a signal"), "kill {sig}: {log}");
        let until = Instant::now() + Duration::from_secs(1);
        let mut stopping = false;
        while !stopping && Instant::now() < until {
            while let Some(h) = link.receive_heartbeat().unwrap() {
                stopping |= h.health == NodeHealth::Stopping as u8;
            }
        }
        assert!(stopping, "kill {sig}: no Stopping heartbeat; {log}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_tick_sent_again_is_sailed_on_its_first_answer_not_on_the_all_stop_of_the_second() {
    // A lockstep tick answered late is published again, and a controller answers both copies:
    // the move, then an all-stop for a tick it has answered already. The simulator kept the
    // last answer, so the tick was sailed stopped (and its round trip counted twice).
    let mut f = FakeRun::start("resent-tick", &[]);
    let late_tick = 5;
    let mut copies = 0;
    let until = Instant::now() + Duration::from_secs(60);
    while f.sailing() && Instant::now() < until {
        f.link.wait(Duration::from_millis(5)).unwrap();
        f.beat();
        while let Some(obs) = f.link.receive_observation().unwrap() {
            let stop = Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok);
            if obs.mission != 1 || obs.tick != late_tick {
                f.answer(&stop);
                continue;
            }
            copies += 1;
            if copies == 2 {
                // The one move of the whole run, then the answer to the copy, both in the
                // simulator's buffer before it wakes.
                let late = Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::StaleObservation);
                for c in [Cmd { action: 0, ..stop }, late] {
                    f.link.send_command(&c, Default::default()).unwrap();
                }
                f.link.wake_peer().unwrap();
            }
        }
    }
    let status = run_ends(&mut f.sim, &f.progress, Duration::from_secs(5));
    assert!(status.success(), "{}", f.progress.log_tail());
    assert_eq!(copies, 2, "tick {late_tick} was not sent again");
    let r = record(&f.rec);
    assert_eq!(r["ipc"]["deadline_misses"], 1, "{}", r["ipc"]);
    let first = r["missions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["mission"]["id"] == 1)
        .expect("mission 1");
    let track = first["track"].as_array().unwrap();
    assert!(
        track.iter().any(|p| p != &track[0]),
        "mission 1 never left its origin: its one move was sailed as an all-stop"
    );
    assert_eq!(
        r["ipc"]["rtt_ns"]["samples"], r["ipc"]["ticks"],
        "{}",
        r["ipc"]
    );
    let _ = std::fs::remove_dir_all(&f.dir);
}

/// What [`hand_over_at`] saw.
struct HandOver {
    record: Value,
    /// Whether the new process was sent a `Resume` of mission 1.
    resumed: bool,
    /// The (mission, tick) of every order received.
    ordered: BTreeSet<(u32, u64)>,
    /// The (mission, tick) of every observation flagged `NEW_ORDER`.
    flagged: BTreeSet<(u32, u64)>,
}

/// Plays a controller that answers all-stops, then at mission 1's `at` tick hands over to a
/// new process in the way `hand_over` says (it may send heartbeats, sleep, and returns whether
/// the old process answers that tick).
fn hand_over_at(name: &str, at: u64, mut hand_over: impl FnMut(&mut FakeRun) -> bool) -> HandOver {
    let mut f = FakeRun::start(name, &["--controller-wait-s", "5"]);
    let mut handed = false;
    let mut flagged = BTreeSet::new();
    let until = Instant::now() + Duration::from_secs(60);
    while f.sailing() && Instant::now() < until {
        f.link.wait(Duration::from_millis(5)).unwrap();
        f.beat();
        f.take_orders();
        while let Some(obs) = f.link.receive_observation().unwrap() {
            if obs.flags & Observation::NEW_ORDER != 0 {
                flagged.insert((obs.mission, obs.tick));
            }
            let mut answer = true;
            if obs.mission == 1 && obs.tick == at && !handed {
                handed = true;
                answer = hand_over(&mut f);
                f.restart();
                f.beat();
                // Answered after the simulator's next heartbeat check (every 10 ms), so that
                // the new process is heard in this mission, not in a later one.
                std::thread::sleep(Duration::from_millis(30));
            }
            if answer {
                f.answer(&Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok));
            }
        }
    }
    let status = run_ends(&mut f.sim, &f.progress, Duration::from_secs(5));
    assert!(status.success(), "{}", f.progress.log_tail());
    assert!(handed, "mission 1 never reached tick {at}");
    f.take_orders();
    let record = record(&f.rec);
    let _ = std::fs::remove_dir_all(&f.dir);
    // Orders before the hand-over went to the old process.
    let resumed = f
        .orders
        .iter()
        .any(|&(m, kind, tick)| m == 1 && kind == MissionKind::Resume as u8 && tick > at);
    HandOver {
        record,
        resumed,
        ordered: f.orders.iter().map(|&(m, _, tick)| (m, tick)).collect(),
        flagged,
    }
}

#[test]
fn a_controller_restarted_inside_the_heartbeat_timeout_is_sent_the_mission() {
    // A new controller process heard before the old one was found lost (a restart quicker
    // than the 500 ms timeout) was never sent the mission: without a plan it answered
    // all-stops, and the mission sat to its step limit.
    let h = hand_over_at("restart-quick", 10, |_| true);
    let r = &h.record;
    assert!(
        h.resumed,
        "the new controller was not sent mission 1; {}",
        r["events"]
    );
    assert_eq!(r["ipc"]["controller_lost"], 0, "{}", r["ipc"]);
    assert_eq!(events(r, "controller_found").len(), 2, "{}", r["events"]);
    assert_eq!(events(r, "resumed").len(), 1, "{}", r["events"]);
}

#[test]
fn the_observation_an_order_was_sent_for_says_so() {
    // A resume of the mission under way changes neither its number nor its destination: the
    // controller could not tell that its order was waiting, and sailed that tick on the plan
    // the resume replaced. Each mission's first observation and the resume's carry the flag.
    let h = hand_over_at("order-flag", 10, |_| true);
    assert!(h.resumed, "{}", h.record["events"]);
    assert!(h.ordered.len() > 2, "{:?}", h.ordered);
    assert_eq!(h.flagged, h.ordered);
}

#[test]
fn a_controller_that_says_it_is_stopping_is_lost_at_once_not_three_ticks_later() {
    // A controller stopped by SIGTERM says so in its last heartbeat; the simulator ignored
    // that and waited out three unanswered ticks (lockstep: 600 ms) before the all-stop.
    let h = hand_over_at("ctl-stopping", 10, |f| {
        f.beat_as(NodeHealth::Stopping);
        f.link.wake_peer().unwrap();
        // No wait for the simulator to read it alone: read in one batch with the new
        // process's first heartbeat, it is a loss all the same (`Liveness` keeps a stop told
        // by the process it followed).
        false
    });
    let r = &h.record;
    assert_eq!(r["ipc"]["controller_lost"], 1, "{}", r["ipc"]);
    assert_eq!(r["ipc"]["deadline_misses"], 0, "{}", r["ipc"]);
    let stop = events(r, "all_stop");
    assert_eq!(stop.len(), 1, "{}", r["events"]);
    assert_eq!(stop[0]["tick"], 10, "{}", r["events"]);
    assert!(
        h.resumed,
        "the new controller was not sent mission 1; {}",
        r["events"]
    );
}

#[test]
fn a_run_whose_controller_is_stopped_alone_names_it_not_the_simulator() {
    // A controller sent SIGTERM by itself exits 0; the run blamed the simulator that then
    // gave up waiting for another.
    let run = run_id("ctl-stopped");
    let png = std::env::temp_dir().join(format!("{run}.png"));
    let mut parent = lockstep_run_printing(&run, &format!("--png {}", png.display()));
    let (status, out, err) = signal_the_controller_mid_run(&run, &mut parent, "-TERM");
    assert_blames_the_controller(status, &err, "stopped");
    // The text report and the picture are still made. Bins left short by the stop were
    // labelled as the map's ("map holds 15 of 20").
    assert!(
        out.contains("sailed)") && !out.contains("map holds"),
        "{out}"
    );
    assert!(err.contains("drew"), "{err}");
    let _ = std::fs::remove_file(png);
}

#[test]
fn a_bench_whose_loop_stopped_early_fails_instead_of_reporting() {
    // `bench ipc` checked only for a controller crash: a controller stopped cleanly left the
    // simulator to give up, and the bench printed figures paced by that wait (a 2.65 ms
    // "tick") with a zero exit.
    let run = run_id("bench-early");
    let mut parent = Node(
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .args([
                "bench",
                "ipc",
                "--json",
                "--run-id",
                &run,
                "--hiccup-ms",
                "0",
            ])
            .args(["--round-trips", "100", "--missions-per-bin", "100"])
            .args(["--controller-wait-s", "1"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start vnplv bench ipc"),
    );
    let (status, out, err) = signal_the_controller_mid_run(&run, &mut parent, "-TERM");
    assert!(!status.success(), "{out}");
    assert!(
        err.contains("the loop stopped early") && err.contains("gave up waiting"),
        "{err}"
    );
    assert!(out.is_empty(), "{out}");
}

/// That a run failed, naming its controller's end (`how`) and the simulator's giving up.
fn assert_blames_the_controller(status: std::process::ExitStatus, err: &str, how: &str) {
    assert!(!status.success(), "{err}");
    assert!(
        err.contains(&format!("controller process {how}")) && err.contains("gave up waiting"),
        "{err}"
    );
}

#[test]
fn a_last_tick_answered_late_is_a_miss_not_a_lost_tick() {
    // Real time: a command that comes after its deadline is a miss, and lost only if it never
    // comes. Two were counted lost although they came: the last tick of a mission answered
    // during the next mission's first (matched against the new mission), and the run's very
    // last tick (never waited for).
    // Each late answer comes 5 ms after its deadline, 25 ms before its late one: room for a
    // busy machine.
    let period_ms = 30;
    let mut f = FakeRun::start(
        "late-last-tick",
        &["--mode", "realtime", "--period-ms", &period_ms.to_string()],
    );
    // All-stops keep the vessel at its origin: each of the 6 missions ends at its step limit,
    // 100 ticks, and the run at tick 599.
    let last_tick = 599;
    let mut held: Option<Cmd> = None;
    let until = Instant::now() + Duration::from_secs(120);
    while f.sailing() && Instant::now() < until {
        f.link.wait(Duration::from_millis(5)).unwrap();
        f.beat();
        while let Some(obs) = f.link.receive_observation().unwrap() {
            let stop = Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok);
            if obs.tick == 99 {
                // Answered only once the next mission's first tick is here.
                held = Some(stop);
                continue;
            }
            if let Some(late) = held.take() {
                f.answer(&late);
            }
            if obs.tick == last_tick {
                std::thread::sleep(Duration::from_millis(period_ms + 5));
            }
            f.answer(&stop);
        }
    }
    let status = run_ends(&mut f.sim, &f.progress, Duration::from_secs(5));
    assert!(status.success(), "{}", f.progress.log_tail());
    let r = record(&f.rec);
    assert_eq!(r["ipc"]["ticks"], last_tick + 1, "{}", r["ipc"]);
    assert!(
        r["ipc"]["deadline_misses"].as_u64().unwrap() >= 2,
        "{}",
        r["ipc"]
    );
    assert_eq!(r["ipc"]["lost_ticks"], 0, "{}", r["ipc"]);
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn a_simulator_that_never_comes_is_reported_once_not_every_heartbeat() {
    // Past its startup timeout a waiting controller reported `sim_lost` at every heartbeat
    // (60 a second, for ever), each counted as a loss and worded as a silent heartbeat.
    let run = run_id("never-came");
    let mut c = controller(&run, &["--startup-timeout-ms", "100"], Stdio::piped());
    let err = c.0.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    let until = Instant::now() + Duration::from_secs(60);
    let first = loop {
        match rx.recv_timeout(until.saturating_duration_since(Instant::now())) {
            Ok(l) if l.contains("sim_lost") => break l,
            Ok(_) => {}
            Err(e) => panic!("no sim_lost within 60 s: {e:?}"),
        }
    };
    assert!(first.contains("no simulator within 100 ms"), "{first}");
    // Thirty heartbeats more, each of which reported it again.
    std::thread::sleep(Duration::from_millis(300));
    c.signal("-TERM");
    let status = c.wait_exit(Duration::from_secs(10)).expect("it exits");
    reader.join().unwrap();
    let rest: Vec<String> = rx.try_iter().collect();
    assert!(status.success(), "{status}: {rest:?}");
    assert!(
        !rest.iter().any(|l| l.contains("sim_lost")),
        "reported again: {rest:?}"
    );
}

/// The ids of the live children of `parent` whose command line holds `arg`.
fn children_with(parent: u32, arg: &[u8]) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| {
        let pid: u32 = e.ok()?.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        let ppid: u32 = stat
            .rsplit_once(')')?
            .1
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
        (ppid == parent && cmd.split(|&b| b == 0).any(|a| a == arg)).then_some(pid)
    })
    .collect()
}

/// `vnplv soak ARGS` once it sails (its simulator has found its controller, and half a
/// second has passed), and its controller's pid.
fn sailing_soak(args: &[&str]) -> (Node, u32) {
    let soak = Node(
        Command::new(workspace_bin("vnplv"))
            .current_dir(workspace_root())
            .arg("soak")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start vnplv soak"),
    );
    let until = Instant::now() + Duration::from_secs(60);
    let controller = loop {
        if let Some(&pid) = children_with(soak.0.id(), b"controller").first() {
            break pid;
        }
        assert!(
            Instant::now() < until,
            "the soak's controller did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    // Some missions sailed first: the simulator has found its controller (map loading on a
    // busy machine takes seconds), and then sails a mission in milliseconds.
    let prefix = format!("vnplv-run-{}-", soak.0.id());
    let found = || {
        std::fs::read_dir(std::env::temp_dir())
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
            .any(|e| {
                std::fs::read_to_string(e.path().join("sim.log"))
                    .is_ok_and(|l| l.contains("controller_found"))
            })
    };
    while !found() {
        assert!(
            Instant::now() < until,
            "the soak's simulator found no controller"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    (soak, controller)
}

#[test]
fn a_soak_whose_controller_dies_reports_the_crash_with_its_figures() {
    // The simulator gave up waiting for another controller, the soak failed with an error,
    // and nothing of what it had sailed was reported: its crash count could not reach 1.
    let args = ["--missions", "100000", "--controller-wait-s", "2", "--json"];
    let (mut soak, controller) = sailing_soak(&args);
    kill("-KILL", controller);
    let (status, out, err) = soak.output_within(Duration::from_secs(60));
    assert!(!status.success(), "{err}");
    let r: Value = serde_json::from_str(&out).expect("the soak's figures are printed");
    assert_eq!(r["crashes"], 1, "{r}");
    assert!(
        r["ended_early"]
            .as_str()
            .unwrap()
            .contains("gave up waiting"),
        "{r}"
    );
    assert!(r["missions"].as_u64().unwrap() >= 1, "{r}");
    assert!(r["sim_rss"]["end_kib"].as_u64().unwrap() > 0, "{r}");
    assert!(err.contains("the soak stopped after"), "{err}");
}

#[test]
fn a_soak_stopped_by_a_signal_still_reports_its_figures() {
    // SIGINT or SIGTERM ended `vnplv` at once: a long soak stopped by hand printed nothing
    // (exit 130), its figures lost. Sent to `vnplv` alone, it is passed on to the simulator.
    for sig in ["-INT", "-TERM"] {
        let (mut soak, _) = sailing_soak(&["--missions", "100000", "--json"]);
        kill(sig, soak.0.id());
        let (status, out, err) = soak.output_within(Duration::from_secs(60));
        assert!(!status.success(), "{sig}: {err}");
        let r: Value = serde_json::from_str(&out).expect("the soak's figures are printed");
        assert_eq!(r["crashes"], 0, "{sig}: {r}");
        let why = r["ended_early"].as_str().unwrap();
        // The signal read by the thread that passed it on was gone when the cause was named:
        // "the simulator process failed", quoting the node's own "stopped by a signal".
        assert!(why.starts_with("stopped by a signal"), "{sig}: {r}");
        assert!(!why.contains("process failed"), "{sig}: {r}");
        assert!(r["missions"].as_u64().unwrap() >= 1, "{sig}: {r}");
        assert!(err.contains("the soak stopped after"), "{sig}: {err}");
    }
}

#[test]
fn a_run_whose_simulator_is_stopped_alone_names_it_and_reports_what_it_sailed() {
    // A simulator stopped by SIGTERM tells its controller, which exits cleanly; the run named
    // that clean exit as the cause ("the controller process stopped").
    let run = run_id("sim-stopped");
    let mut parent = lockstep_run(&run);
    let (status, out, err) = signal_a_node_mid_run(&run, &mut parent, b"sim", "-TERM");
    assert!(!status.success(), "{err}");
    assert!(err.contains("the simulator process failed"), "{err}");
    assert!(err.contains("stopped by a signal"), "{err}");
    let report: Value = serde_json::from_str(&out).expect("the report is still printed");
    assert!(
        report["outcomes"]["arrive"].as_u64().unwrap() >= 1,
        "{report}"
    );
}

#[test]
fn a_tick_answered_before_the_controller_says_it_is_stopping_is_sailed_not_missed() {
    // Real time: a controller stopped by SIGTERM answers its tick, then says it is stopping
    // within the same period; that answer was thrown away, counted as a miss and a lost tick.
    let mut f = FakeRun::start(
        "answered-then-stopping",
        &["--mode", "realtime", "--period-ms", "50"],
    );
    let (last, stop_at) = (10, 20);
    let (mut silent, mut said, mut termed) = (false, false, false);
    let until = Instant::now() + Duration::from_secs(60);
    while f.sailing() && Instant::now() < until {
        f.link.wait(Duration::from_millis(5)).unwrap();
        if !silent {
            f.beat();
        }
        while let Some(obs) = f.link.receive_observation().unwrap() {
            let stop = Cmd::all_stop(obs.tick, obs.mission, ControllerStatus::Ok);
            if obs.tick == last && !said {
                f.answer(&stop);
                f.beat_as(NodeHealth::Stopping);
                f.link.wake_peer().unwrap();
                (silent, said) = (true, true);
                continue;
            }
            if silent {
                // Gone for a tick, then a new process.
                if obs.tick < last + 2 {
                    continue;
                }
                silent = false;
                f.restart();
                f.beat();
            }
            if obs.tick >= stop_at && !termed {
                f.sim.signal("-TERM");
                termed = true;
            }
            f.answer(&stop);
        }
    }
    let _ = run_ends(&mut f.sim, &f.progress, Duration::from_secs(10));
    let r = record(&f.rec);
    let lost = events(&r, "controller_lost");
    assert_eq!(lost.len(), 1, "{}", r["events"]);
    assert_eq!(lost[0]["last_answered"], last, "{}", r["events"]);
    assert_eq!(
        events(&r, "all_stop")[0]["tick"],
        last + 1,
        "{}",
        r["events"]
    );
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn malformed_orders_and_heartbeats_are_rejected_by_both_nodes() {
    // The two message kinds the other fault tests leave out, on the wire between processes:
    // each refused by its receiver and told, never trusted.

    // A simulator given a malformed controller heartbeat records it as rejected and sails
    // on; told that a mission's order was refused, it records that once.
    let mut f = FakeRun::start("bad-heartbeat", &[]);
    let mut first: Option<Observation> = None;
    let until = Instant::now() + Duration::from_secs(60);
    while f.sailing() && Instant::now() < until {
        f.link.wait(Duration::from_millis(5)).unwrap();
        f.beat();
        while let Some(obs) = f.link.receive_observation().unwrap() {
            if first.is_none() {
                // The simulator is up (it sails): a heartbeat with a reserved byte set.
                let h = Heartbeat::new(f.seq, f.pid, NodeRole::Controller, NodeHealth::Running)
                    .started_at(u64::from(f.pid));
                let bad = Heartbeat {
                    reserved: [1, 0],
                    ..h
                };
                f.link.send_heartbeat(&bad).unwrap();
                first = Some(obs);
                // No heartbeat after it until the simulator has looked (every 10 ms; 150 ms
                // for a loaded machine, within the 500 ms heartbeat timeout): it keeps only
                // the newest 4.
                std::thread::sleep(Duration::from_millis(150));
            }
            let status = if obs.mission == 1 && obs.tick < 3 {
                ControllerStatus::OrderRefused
            } else {
                ControllerStatus::Ok
            };
            f.answer(&Cmd::all_stop(obs.tick, obs.mission, status));
        }
    }
    let status = run_ends(&mut f.sim, &f.progress, Duration::from_secs(5));
    assert!(status.success(), "{}", f.progress.log_tail());
    let r = record(&f.rec);
    let rejected = events(&r, "rejected");
    assert!(
        rejected
            .iter()
            .any(|e| e["why"].as_str().unwrap().contains("reserved bytes")),
        "{}",
        r["events"]
    );
    assert_eq!(r["ipc"]["controller_lost"], 0, "{}", r["ipc"]);
    let refused = events(&r, "order_refused");
    assert_eq!(refused.len(), 1, "{}", r["events"]);
    assert_eq!(refused[0]["mission"], 1);
    assert_eq!(r["ipc"]["orders_refused"], 1, "{}", r["ipc"]);
    let _ = std::fs::remove_dir_all(&f.dir);

    // The other way: a controller given malformed orders for that first mission, and then its
    // first observation, logs each order refused, sails the observation planned on its own
    // and says why on the command. (The onboard controller: the references need the order.)
    let first = first.expect("the simulator sent an observation");
    let policy = "data/halifax/policies/vnplv.onnx";
    let (link, mut c) = played_simulator_with("bad-orders", policy, Stdio::piped());
    assert!(
        hear_controller(&link, NodeHealth::Running, Duration::from_secs(60)),
        "the controller did not start"
    );
    let good = vnplv_controller::interfaces::MissionMessage::new(
        first.mission,
        MissionKind::Start,
        first.tick,
        first.origin,
        first.destination,
    );
    let bad_kind = vnplv_controller::interfaces::MissionMessage { kind: 9, ..good };
    let not_finite = vnplv_controller::interfaces::MissionMessage {
        destination: [f32::NAN, 0.0],
        ..good
    };
    for m in [bad_kind, not_finite] {
        link.send_mission(&m).unwrap();
    }
    let sick = Heartbeat {
        health: 9,
        ..Heartbeat::new(1_000, 1, NodeRole::Simulator, NodeHealth::Running)
    };
    link.send_heartbeat(&sick).unwrap();
    link.send_observation(&first).unwrap();
    link.wake_peer().unwrap();
    let until = Instant::now() + Duration::from_secs(30);
    let cmd = loop {
        assert!(Instant::now() < until, "no command");
        link.wait(Duration::from_millis(10)).unwrap();
        if let Some((cmd, _)) = link.receive_command().unwrap() {
            break cmd;
        }
    };
    let (order, status) = cmd.validate().unwrap();
    assert_eq!(status, ControllerStatus::OrderRefused);
    assert!(matches!(order, Order::Move(_)), "{order:?}");
    // The controller's heartbeat check runs every 10 ms; then it is stopped.
    std::thread::sleep(Duration::from_millis(200));
    c.signal("-TERM");
    let (status, _, err) = c.output_within(Duration::from_secs(10));
    assert!(status.success(), "{err}");
    for why in [
        "9 is not a mission kind",
        "a coordinate is not finite",
        "9 is not a node health",
    ] {
        assert!(err.contains(why), "{why}: {err}");
    }
}
