//! SIGINT and SIGTERM to the `vnplv` that runs a loop: passed on to its simulator, so that a
//! run or soak stopped by hand still reports what it sailed.
//!
//! Without this, the signal killed `vnplv` at once: Ctrl-C (which reaches the nodes too)
//! printed nothing of a long soak, and a SIGTERM to `vnplv` alone left the nodes to the
//! parent-death signal. Now the simulator is asked to stop; it writes its record (with
//! `ended_early`), tells the controller, and the caller reports that record and fails.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use iceoryx2_bb_posix::signal::SignalHandler;

/// Captures SIGINT and SIGTERM from now on (they no longer end this process). Call before
/// the nodes are started, so that no signal falls between.
pub fn capture() {
    // The first call installs iceoryx2's capturing handlers.
    let _ = SignalHandler::termination_requested();
}

/// A stop request once seen: iceoryx2's `termination_requested` clears the signal it reads,
/// so the [`Forward`] thread that saw it first left the caller told that none came, and a run
/// stopped by hand was reported as a failed simulator.
static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Whether SIGINT or SIGTERM came since [`capture`]; once true, true from then on.
pub fn requested() -> bool {
    if !REQUESTED.load(Ordering::Relaxed) && SignalHandler::termination_requested() {
        REQUESTED.store(true, Ordering::Relaxed);
    }
    REQUESTED.load(Ordering::Relaxed)
}

/// Passes a stop request on to a process while it runs: a thread that looks every 20 ms.
pub struct Forward {
    done: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Forward {
    /// Sends SIGTERM to `pid` (once) when a stop is requested, until dropped.
    pub fn to(pid: u32) -> Self {
        let done = Arc::new(AtomicBool::new(false));
        let thread = {
            let done = Arc::clone(&done);
            std::thread::spawn(move || {
                while !done.load(Ordering::Relaxed) {
                    if requested() {
                        // One already gone is no error here: it is what was asked.
                        let _ = vnplv_tools::child::terminate(pid);
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            })
        };
        Self {
            done,
            thread: Some(thread),
        }
    }
}

impl Drop for Forward {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
