//! The eight compass moves of the paper, in the paper's order.
//!
//! The order is the contract between the trainer, the policy file and the controller: output
//! `i` of a Q-network is the value of `Action::ALL[i]`.

use core::f32::consts::FRAC_1_SQRT_2;

/// One compass move. The discriminant is the index of the action's Q-value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Action {
    /// North.
    N = 0,
    /// South.
    S = 1,
    /// East.
    E = 2,
    /// West.
    W = 3,
    /// North-east.
    NE = 4,
    /// North-west.
    NW = 5,
    /// South-east.
    SE = 6,
    /// South-west.
    SW = 7,
}

/// A byte that names no action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InvalidAction(pub u8);

impl core::fmt::Display for InvalidAction {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} is not an action (0..=7)", self.0)
    }
}

impl core::error::Error for InvalidAction {}

impl Action {
    /// Number of actions.
    pub const COUNT: usize = 8;

    /// Every action, index order.
    pub const ALL: [Action; 8] = [
        Action::N,
        Action::S,
        Action::E,
        Action::W,
        Action::NE,
        Action::NW,
        Action::SE,
        Action::SW,
    ];

    /// The index of this action's Q-value.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The step on the grid: columns east, rows north, each −1, 0 or 1.
    ///
    /// ```
    /// use vnplv_interfaces::Action;
    /// assert_eq!(Action::SW.offset(), (-1, -1));
    /// assert_eq!(Action::E.offset(), (1, 0));
    /// ```
    pub const fn offset(self) -> (i8, i8) {
        match self {
            Action::N => (0, 1),
            Action::S => (0, -1),
            Action::E => (1, 0),
            Action::W => (-1, 0),
            Action::NE => (1, 1),
            Action::NW => (-1, 1),
            Action::SE => (1, -1),
            Action::SW => (-1, -1),
        }
    }

    /// The action whose grid step is `(dx, dy)`, if there is one.
    pub const fn from_offset(dx: i8, dy: i8) -> Option<Action> {
        Some(match (dx, dy) {
            (0, 1) => Action::N,
            (0, -1) => Action::S,
            (1, 0) => Action::E,
            (-1, 0) => Action::W,
            (1, 1) => Action::NE,
            (-1, 1) => Action::NW,
            (1, -1) => Action::SE,
            (-1, -1) => Action::SW,
            _ => return None,
        })
    }

    /// The unit vector of the move, x east and y north. Diagonals are normalised: a vessel
    /// sails every heading at the same speed.
    pub const fn unit(self) -> (f32, f32) {
        let (dx, dy) = self.offset();
        if dx != 0 && dy != 0 {
            (dx as f32 * FRAC_1_SQRT_2, dy as f32 * FRAC_1_SQRT_2)
        } else {
            (dx as f32, dy as f32)
        }
    }
}

impl TryFrom<u8> for Action {
    type Error = InvalidAction;

    fn try_from(v: u8) -> Result<Self, Self::Error> {
        Action::ALL
            .get(usize::from(v))
            .copied()
            .ok_or(InvalidAction(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_order_is_the_papers() {
        for (i, a) in Action::ALL.iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(Action::try_from(i as u8), Ok(*a));
        }
        assert_eq!(Action::try_from(8), Err(InvalidAction(8)));
        assert_eq!(Action::try_from(255), Err(InvalidAction(255)));
    }

    #[test]
    fn units_are_unit_and_match_offsets() {
        for a in Action::ALL {
            let (x, y) = a.unit();
            assert!(((x * x + y * y) - 1.0).abs() < 1e-6);
            let (dx, dy) = a.offset();
            assert_eq!(x.signum() as i8 * (x != 0.0) as i8, dx);
            assert_eq!(y.signum() as i8 * (y != 0.0) as i8, dy);
            assert_eq!(Action::from_offset(dx, dy), Some(a));
        }
        assert_eq!(Action::from_offset(0, 0), None);
        assert_eq!(Action::from_offset(2, 0), None);
    }
}
