//! The water cells of a map, shared by the planner tests of both shipped maps.

use vnplv_interfaces::{Cell, LandGrid};

/// Centres of every water cell of `grid`, metres.
pub fn water_cell_centres(grid: &LandGrid<'_>) -> Vec<[f32; 2]> {
    let mut v = Vec::new();
    for row in 0..grid.height() {
        for col in 0..grid.width() {
            if !grid.is_land_cell(i64::from(col), i64::from(row)) {
                let (x, y) = grid.cell_centre(Cell { col, row });
                v.push([x, y]);
            }
        }
    }
    v
}
