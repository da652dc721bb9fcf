//! [`PolicyPilot`]: any simulator [`Policy`] (greedy, random) steering from a controller
//! process, so that the references sail the same loop as the onboard controller.

use vnplv_interfaces::{Command, ControllerStatus, MissionMessage, Observation};
use vnplv_link::Pilot;

use crate::mission::Mission;
use crate::policy::Policy;

/// A policy behind the controller process's [`Pilot`] trait.
pub struct PolicyPilot<P: Policy> {
    policy: P,
    /// The last answer: a tick sent again (lockstep, after a timeout) gets it again.
    last: Option<Command>,
}

impl<P: Policy> PolicyPilot<P> {
    /// Wraps `policy`.
    pub fn new(policy: P) -> Self {
        Self { policy, last: None }
    }
}

impl<P: Policy> Pilot for PolicyPilot<P> {
    fn start(&mut self, m: &MissionMessage) {
        let mission = Mission {
            id: m.mission,
            origin: m.origin,
            destination: m.destination,
            bin_deg: 0.0,
            path_length_m: 0.0,
            goals: None,
        };
        self.policy.begin(&mission, &Observation::default());
        // A new order's first tick is a new question, even if it bears the last one's
        // numbers (a simulator restarted beside this controller).
        self.last = None;
    }

    fn step(&mut self, obs: &Observation) -> Command {
        // Acting again on a tick sent again drew the random policy's next move for it, and
        // every move after was one draw off what `vnplv eval` sails.
        if let Some(last) = self
            .last
            .filter(|c| (c.mission, c.tick) == (obs.mission, obs.tick))
        {
            return last;
        }
        let c = match self.policy.act(obs) {
            Some(a) => Command {
                action: a as u8,
                flags: if self.policy.shield_overrode() {
                    Command::SHIELD_OVERRODE
                } else {
                    0
                },
                ..Command::all_stop(obs.tick, obs.mission, ControllerStatus::Ok)
            },
            None => Command::all_stop(obs.tick, obs.mission, ControllerStatus::NoSafeAction),
        };
        self.last = Some(c);
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::RandomPolicy;
    use vnplv_interfaces::MissionKind;

    #[test]
    fn a_tick_sent_again_gets_the_same_answer_and_draws_nothing() {
        let order = MissionMessage::new(3, MissionKind::Start, 0, [0.0, 0.0], [500.0, 0.0]);
        let obs = |tick| Observation {
            tick,
            mission: 3,
            ..Observation::default()
        };
        // What a command says (its goal and q are NaN for a policy without them).
        let sail = |ticks: &[u64]| {
            let mut p = PolicyPilot::new(RandomPolicy::new(7));
            p.start(&order);
            let said = |c: Command| (c.mission, c.tick, c.action, c.status);
            ticks
                .iter()
                .map(|&t| said(p.step(&obs(t))))
                .collect::<Vec<_>>()
        };
        let once = sail(&(0..40).collect::<Vec<_>>());
        let mut resent: Vec<u64> = (0..40).collect();
        resent.insert(12, 11);
        let mut twice = sail(&resent);
        assert_eq!(twice[12], twice[11]);
        twice.remove(12);
        assert_eq!(twice, once);
        // The same order again (a simulator restarted): its first ticks are answered afresh,
        // as a new pilot answers them, not with the last answer of the old run.
        let mut p = PolicyPilot::new(RandomPolicy::new(7));
        p.start(&order);
        p.step(&obs(0));
        p.start(&order);
        let again: Vec<_> = (0..40).map(|t| p.step(&obs(t))).collect();
        let said = |c: &Command| (c.mission, c.tick, c.action, c.status);
        assert_eq!(again.iter().map(said).collect::<Vec<_>>(), once);
    }
}
