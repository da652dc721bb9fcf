//! [`way_out`]: where a hull in a shore cell of the raster plans from.
//!
//! `map.bin` marks a cell land when the buffered coastline touches any part of it, so a shore
//! cell is mostly water, and a hull sails into one whenever it passes close to the buffer. A
//! route cannot start there (its origin would be land), and the controller once answered such
//! a position with an all-stop: every later observation fell in the same cell, so the vessel
//! lay stopped beside the shore until its mission's step limit. Instead it plans from the
//! nearest water cell next to it, and the safety mask lets it leave (a move is judged from where
//! it first reaches water, by an edge or a corner, see [`crate::action_choice::move_is_safe`]).
//! A hull whose every neighbouring cell is land too is aground, or off the map: there is no way
//! out to plan from.

use crate::interfaces::{Cell, LandGrid};

/// `position` itself in water; in a land cell, the centre of the nearest water cell of the
/// eight around it; `None` off the map or with land all around.
///
/// ```
/// # use vnplv_controller::interfaces::{LandGrid, LonLat, MapHeader};
/// use vnplv_controller::way_out::way_out;
/// # let header = MapHeader { reference: LonLat { lon: 0.0, lat: 0.0 }, bbox: [-1.0, -1.0, 1.0, 1.0],
/// #     origin: [0.0, 0.0], cell_m: 10.0, width: 4, height: 1 };
/// # let payload = [0b1110u8];
/// # let mut file = header.encode(&payload).unwrap().to_vec();
/// # file.extend_from_slice(&payload);
/// let grid = LandGrid::from_bytes(&file).unwrap(); // 4 × 1 cells of 10 m: water, then land
/// assert_eq!(way_out(&grid, [3.0, 5.0]), Some([3.0, 5.0])); // in water
/// assert_eq!(way_out(&grid, [12.0, 5.0]), Some([5.0, 5.0])); // a shore cell
/// assert_eq!(way_out(&grid, [25.0, 5.0]), None); // land all around
/// assert_eq!(way_out(&grid, [-1.0, 5.0]), None); // off the map
/// ```
pub fn way_out(grid: &LandGrid<'_>, position: [f32; 2]) -> Option<[f32; 2]> {
    let here = grid.cell_at(position[0], position[1])?;
    let (col, row) = (i64::from(here.col), i64::from(here.row));
    if !grid.is_land_cell(col, row) {
        return Some(position);
    }
    let mut best: Option<(f32, [f32; 2])> = None;
    for (dc, dr) in [
        (-1, -1),
        (0, -1),
        (1, -1),
        (-1, 0),
        (1, 0),
        (-1, 1),
        (0, 1),
        (1, 1),
    ] {
        let (c, r) = (col + dc, row + dr);
        // A cell off the grid is land, so `c` and `r` are within it below.
        if grid.is_land_cell(c, r) {
            continue;
        }
        let (x, y) = grid.cell_centre(Cell {
            col: c as u32,
            row: r as u32,
        });
        let d2 = (x - position[0]) * (x - position[0]) + (y - position[1]) * (y - position[1]);
        if best.is_none_or(|(b, _)| d2 < b) {
            best = Some((d2, [x, y]));
        }
    }
    best.map(|(_, p)| p)
}
