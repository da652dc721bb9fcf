//! What a step can lead to, and how an episode ends (the paper's definitions).

/// The outcome of one action, the paper's five.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Outcome {
    /// Normal movement: nothing was hit, the target is neither reached nor lost.
    Normal = 0,
    /// The vessel touched another vessel.
    HitObstacle = 1,
    /// The vessel touched (buffered) land.
    HitLand = 2,
    /// The vessel is within the target radius of its goal.
    Arrive = 3,
    /// The vessel is farther from its goal than the vanish distance.
    Vanish = 4,
}

/// A byte that names no outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InvalidOutcome(pub u8);

impl core::fmt::Display for InvalidOutcome {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} is not an outcome (0..=4)", self.0)
    }
}

impl core::error::Error for InvalidOutcome {}

impl TryFrom<u8> for Outcome {
    type Error = InvalidOutcome;

    fn try_from(v: u8) -> Result<Self, Self::Error> {
        Ok(match v {
            0 => Outcome::Normal,
            1 => Outcome::HitObstacle,
            2 => Outcome::HitLand,
            3 => Outcome::Arrive,
            4 => Outcome::Vanish,
            _ => return Err(InvalidOutcome(v)),
        })
    }
}

/// How an episode (or a plan) ended: one of the four terminal outcomes, or the step limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum EpisodeEnd {
    /// Reached the target: the only success.
    Arrived = 0,
    /// Touched another vessel.
    HitObstacle = 1,
    /// Touched land.
    HitLand = 2,
    /// Lost the target.
    Vanished = 3,
    /// Ran out of steps without any of the above.
    StepLimit = 4,
}

impl EpisodeEnd {
    /// The end an outcome brings, or `None` for [`Outcome::Normal`], which ends nothing.
    ///
    /// ```
    /// use vnplv_interfaces::{EpisodeEnd, Outcome};
    /// assert_eq!(EpisodeEnd::from_outcome(Outcome::HitLand), Some(EpisodeEnd::HitLand));
    /// assert_eq!(EpisodeEnd::from_outcome(Outcome::Normal), None);
    /// ```
    pub const fn from_outcome(o: Outcome) -> Option<EpisodeEnd> {
        match o {
            Outcome::Normal => None,
            Outcome::HitObstacle => Some(EpisodeEnd::HitObstacle),
            Outcome::HitLand => Some(EpisodeEnd::HitLand),
            Outcome::Arrive => Some(EpisodeEnd::Arrived),
            Outcome::Vanish => Some(EpisodeEnd::Vanished),
        }
    }

    /// Whether the episode succeeded.
    pub const fn is_success(self) -> bool {
        matches!(self, EpisodeEnd::Arrived)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_trip_and_reject_unknown() {
        for v in 0..=4u8 {
            assert_eq!(Outcome::try_from(v).map(|o| o as u8), Ok(v));
        }
        for v in 5..=255u8 {
            assert_eq!(Outcome::try_from(v), Err(InvalidOutcome(v)));
        }
    }

    #[test]
    fn only_arrival_succeeds() {
        let ends = [
            Outcome::HitObstacle,
            Outcome::HitLand,
            Outcome::Arrive,
            Outcome::Vanish,
        ]
        .map(|o| EpisodeEnd::from_outcome(o).unwrap());
        assert_eq!(ends.iter().filter(|e| e.is_success()).count(), 1);
        assert!(!EpisodeEnd::StepLimit.is_success());
    }
}
