//! The eight symmetries of the square, acting on local views and compass actions together.
//!
//! The local view is north-up and the actions are compass moves, so turning or mirroring a view
//! and permuting the actions the same way gives another transition the world could have
//! produced: eight transitions for the price of one (the paper's code used the four rotations).
//! A symmetry is a 2 × 2 integer matrix acting on (east, north) offsets from the view's centre.

use vnplv_controller::interfaces::Action;
use vnplv_controller::interfaces::local_view::{VIEW_AREA, VIEW_CENTRE, VIEW_SIZE, index};

/// One symmetry: `(x, y) ↦ (m[0]·x + m[1]·y, m[2]·x + m[3]·y)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Symmetry([i32; 4]);

/// The identity, the three rotations (counter-clockwise) and the four reflections.
pub const ALL: [Symmetry; 8] = [
    Symmetry([1, 0, 0, 1]),
    Symmetry([0, -1, 1, 0]),
    Symmetry([-1, 0, 0, -1]),
    Symmetry([0, 1, -1, 0]),
    Symmetry([-1, 0, 0, 1]),
    Symmetry([1, 0, 0, -1]),
    Symmetry([0, 1, 1, 0]),
    Symmetry([0, -1, -1, 0]),
];

/// The rotations only (the paper's augmentation).
pub const ROTATIONS: [Symmetry; 4] = [ALL[0], ALL[1], ALL[2], ALL[3]];

impl Symmetry {
    fn apply(self, x: i32, y: i32) -> (i32, i32) {
        let m = self.0;
        (m[0] * x + m[1] * y, m[2] * x + m[3] * y)
    }

    /// The action `a` becomes under this symmetry.
    pub fn action(self, a: Action) -> Action {
        let (dx, dy) = a.offset();
        let (x, y) = self.apply(i32::from(dx), i32::from(dy));
        // A symmetry of the square maps the eight unit moves onto themselves.
        Action::from_offset(x as i8, y as i8).unwrap_or(a)
    }

    /// Writes the transformed `view` (the [local view](vnplv_controller::interfaces::local_view)
    /// layout, of as many channels as it holds) into `out`. Every channel of the view, the
    /// motion channels included, is a set of places in the plane round the vessel, so each
    /// turns and mirrors with it.
    pub fn view(self, view: &[f32], out: &mut [f32]) {
        let channels = view.len().min(out.len()) / VIEW_AREA;
        let c = VIEW_CENTRE as i32;
        for i in 0..VIEW_SIZE {
            for j in 0..VIEW_SIZE {
                let (x, y) = self.apply(j as i32 - c, c - i as i32);
                let (i2, j2) = ((c - y) as usize, (x + c) as usize);
                for ch in 0..channels {
                    out[index(ch, i2, j2)] = view[index(ch, i, j)];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vnplv_controller::interfaces::local_view::MAX_VIEW_LEN as VIEW_LEN;

    #[test]
    fn every_symmetry_permutes_the_actions_and_keeps_the_centre() {
        for s in ALL {
            let mut seen = [false; 8];
            for a in Action::ALL {
                seen[s.action(a).index()] = true;
            }
            assert!(seen.iter().all(|&b| b), "{s:?}");
            let mut v = vec![0.0; VIEW_LEN];
            v[index(2, VIEW_CENTRE, VIEW_CENTRE)] = 1.0;
            let mut out = vec![0.0; VIEW_LEN];
            s.view(&v, &mut out);
            assert_eq!(out, v);
        }
    }

    #[test]
    fn a_goal_to_the_north_turned_left_is_a_goal_to_the_west() {
        let quarter = ALL[1];
        assert_eq!(quarter.action(Action::N), Action::W);
        assert_eq!(quarter.action(Action::NE), Action::NW);
        let mut v = vec![0.0; VIEW_LEN];
        v[index(2, 0, VIEW_CENTRE)] = 1.0; // north edge
        let mut out = vec![0.0; VIEW_LEN];
        quarter.view(&v, &mut out);
        assert_eq!(out[index(2, VIEW_CENTRE, 0)], 1.0); // west edge
    }

    #[test]
    fn the_moved_goal_lies_where_the_moved_action_points() {
        // A goal 3 cells along each action's direction moves to 3 cells along its image.
        for s in ALL {
            for a in Action::ALL {
                let (dx, dy) = a.offset();
                let (dx, dy) = (i32::from(dx), i32::from(dy));
                let c = VIEW_CENTRE as i32;
                let mut v = vec![0.0; VIEW_LEN];
                v[index(2, (c - 3 * dy) as usize, (c + 3 * dx) as usize)] = 1.0;
                let mut out = vec![0.0; VIEW_LEN];
                s.view(&v, &mut out);
                let (ex, ey) = s.action(a).offset();
                let (ex, ey) = (i32::from(ex), i32::from(ey));
                assert_eq!(
                    out[index(2, (c - 3 * ey) as usize, (c + 3 * ex) as usize)],
                    1.0
                );
            }
        }
    }
}
