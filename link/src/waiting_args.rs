//! [`WaitingArgs`]: how a node waits for its peer, as every command line takes it (feature
//! `cli`): declared once, so that `vnplv-sim`, `vnplv-controller` and each `vnplv` command
//! that starts nodes share one flag, one help text and one default.

use crate::ports::Waiting;

/// The nodes' wait for their peer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::Args)]
pub struct WaitingArgs {
    /// Spin instead of blocking on wake-ups: the lowest latency, for latency runs; each node
    /// that spins keeps a CPU busy.
    #[arg(long)]
    pub busy_poll: bool,
}

impl WaitingArgs {
    /// The wait these options ask for.
    pub fn waiting(self) -> Waiting {
        if self.busy_poll {
            Waiting::BusyPoll
        } else {
            Waiting::Blocking
        }
    }
}
