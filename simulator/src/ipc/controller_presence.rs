//! [`ControllerPresence`]: the simulator node's view of its controller, as a state machine.
//!
//! What the loop must know about the controller is two things that move together: whether it
//! is lost (the vessel sails all-stop, lockstep's virtual time waits, and a wait that runs too
//! long ends the run), and whether the process it hears now has the mission (a controller back
//! after a loss, or a new process heard in place of the one sailing, has not, and is sent it
//! again). Kept as two loose fields, `lost since` and `fresh`, every place that changed one had
//! to remember the other; as states, each event is one method and each transition a test.

use std::time::{Duration, Instant};

/// Where the simulator stands with its controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ControllerPresence {
    /// No controller heard yet.
    #[default]
    Awaiting,
    /// A controller heard that does not have the mission yet: the first one, or a new process
    /// heard in place of the one sailing before that one was found lost.
    Unbriefed,
    /// A controller sailing the mission it was sent.
    Present,
    /// Lost at this instant, not heard since.
    Lost(Instant),
    /// Heard again after a loss at this instant; lost until it is sent the mission.
    Returned(Instant),
}

impl ControllerPresence {
    /// A controller's first heartbeat, or the first of a new process.
    pub fn heard_new(&mut self) {
        *self = match *self {
            Self::Lost(t) | Self::Returned(t) => Self::Returned(t),
            Self::Awaiting | Self::Unbriefed | Self::Present => Self::Unbriefed,
        };
    }

    /// The controller was found lost at `now`: one heard before the loss is forgotten with
    /// it, and the mission is sent to the next one heard after. A loss already under way
    /// keeps its first instant.
    pub fn lost_at(&mut self, now: Instant) {
        if !self.is_lost() {
            *self = Self::Lost(now);
        }
    }

    /// The mission was sent to the controller heard: from now on it has it. Returns whether a
    /// loss ended with it. A controller lost and not heard since stays lost.
    pub fn briefed(&mut self) -> bool {
        match *self {
            Self::Returned(_) => {
                *self = Self::Present;
                true
            }
            Self::Unbriefed => {
                *self = Self::Present;
                false
            }
            Self::Awaiting | Self::Present | Self::Lost(_) => false,
        }
    }

    /// Whether the controller counts as lost (all-stop, virtual time waits).
    pub fn is_lost(&self) -> bool {
        matches!(self, Self::Lost(_) | Self::Returned(_))
    }

    /// Whether the controller heard lacks the mission, and is to be sent it.
    pub fn needs_mission(&self) -> bool {
        matches!(self, Self::Unbriefed | Self::Returned(_))
    }

    /// How long the controller has been lost at `now`, while it is.
    pub fn lost_for(&self, now: Instant) -> Option<Duration> {
        match *self {
            Self::Lost(t) | Self::Returned(t) => Some(now.saturating_duration_since(t)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_controller_heard_is_unbriefed_until_it_is_sent_the_mission() {
        let mut p = ControllerPresence::default();
        assert!(!p.needs_mission() && !p.is_lost());
        p.heard_new();
        assert_eq!(p, ControllerPresence::Unbriefed);
        assert!(p.needs_mission() && !p.is_lost());
        assert!(!p.briefed(), "no loss ended");
        assert_eq!(p, ControllerPresence::Present);
        assert!(!p.needs_mission());
    }

    #[test]
    fn a_new_process_heard_in_place_of_the_one_sailing_is_sent_the_mission_without_a_loss() {
        let mut p = ControllerPresence::Present;
        p.heard_new();
        assert_eq!(p, ControllerPresence::Unbriefed);
        assert!(!p.is_lost());
    }

    #[test]
    fn a_loss_forgets_a_controller_heard_before_it() {
        let t = Instant::now();
        let mut p = ControllerPresence::Unbriefed;
        p.lost_at(t);
        assert_eq!(p, ControllerPresence::Lost(t));
        assert!(p.is_lost() && !p.needs_mission());
        assert!(!p.briefed(), "a mission sent to nobody ends no loss");
        assert_eq!(p, ControllerPresence::Lost(t));
    }

    #[test]
    fn a_controller_heard_after_a_loss_is_lost_until_briefed_and_the_loss_keeps_its_start() {
        let t = Instant::now();
        let later = t + Duration::from_millis(700);
        let mut p = ControllerPresence::Present;
        p.lost_at(t);
        p.lost_at(later);
        assert_eq!(p.lost_for(later), Some(Duration::from_millis(700)));
        p.heard_new();
        assert_eq!(p, ControllerPresence::Returned(t));
        assert!(p.is_lost() && p.needs_mission());
        p.heard_new();
        assert_eq!(
            p,
            ControllerPresence::Returned(t),
            "a second new pid changes nothing"
        );
        assert!(p.briefed(), "the loss ended");
        assert_eq!(p, ControllerPresence::Present);
        assert_eq!(p.lost_for(later), None);
    }
}
