//! From Q-values to one action: a masked argmax with a fixed tie-break.
//!
//! The safety mask removes every move whose next decision (one segment of the decision length
//! along the action's unit vector) would touch a land cell of the raster: the network is
//! trusted to choose among safe moves, never to be the only thing between the vessel and the
//! shore. A hull does not sail a compass move as a ruled line — it carries its way and drifts a
//! few metres while it settles on a new heading — so the mask first asks for a corridor of half
//! a cell of water either side ahead of the hull, then a quarter, and only where no move has
//! any room the bare segment. Ties go to the lowest action index so the choice is a function of
//! the values alone.

use crate::interfaces::{Action, LandGrid};
use crate::network::ACTIONS;

/// The action chosen and its Q-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The move.
    pub action: Action,
    /// Its Q-value.
    pub q: f32,
}

/// Room asked for either side of a move, in map cells, most first.
pub const MARGINS_CELLS: [f32; 3] = [0.5, 0.25, 0.0];

/// Which actions keep the next decision from `position` (length `decision_m`) in water, with
/// as much room either side as any move has (see the module docs).
///
/// The room is judged ahead of the hull, not around where it already is, so a vessel hugging a
/// shore may always sail away from it; a hull already in a cell the raster counts as land (its
/// edge grazes the buffer) is judged from the next cell on, so that it may leave.
pub fn safe_actions(grid: &LandGrid<'_>, position: [f32; 2], decision_m: f32) -> [bool; ACTIONS] {
    let cell = grid.cell_m();
    let on_land = grid.is_land(position[0], position[1]);
    let check = |a: Action, margin: f32| {
        let (ux, uy) = a.unit();
        let to = (position[0] + ux * decision_m, position[1] + uy * decision_m);
        let from = if on_land {
            (position[0] + ux * cell, position[1] + uy * cell)
        } else {
            (position[0], position[1])
        };
        let ahead = (position[0] + ux * margin, position[1] + uy * margin);
        grid.segment_is_water(from, to) && grid.corridor_is_water(ahead, to, margin)
    };
    for m in MARGINS_CELLS {
        let allowed = Action::ALL.map(|a| check(a, m * cell));
        if allowed.iter().any(|&ok| ok) {
            return allowed;
        }
    }
    [false; ACTIONS]
}

/// The allowed action of highest Q-value, lowest index on ties; NaN values are never chosen.
/// `None` when nothing is allowed.
///
/// ```
/// use vnplv_controller::action_choice::choose;
/// use vnplv_controller::interfaces::Action;
/// let q = [1.0, 3.0, 3.0, f32::NAN, 0.0, 0.0, 0.0, 9.0];
/// let mut allowed = [true; 8];
/// allowed[7] = false;
/// assert_eq!(choose(&q, &allowed).unwrap().action, Action::S); // S and E tie: lowest index
/// assert!(choose(&q, &[false; 8]).is_none());
/// ```
pub fn choose(q: &[f32; ACTIONS], allowed: &[bool; ACTIONS]) -> Option<Choice> {
    let mut best: Option<Choice> = None;
    for ((&a, &v), &ok) in Action::ALL.iter().zip(q).zip(allowed) {
        if ok && !v.is_nan() && best.is_none_or(|b| v > b.q) {
            best = Some(Choice { action: a, q: v });
        }
    }
    best
}
