//! The VVN network's input: vessel and destination, each coordinate scaled to [−1, 1] over the
//! map's extent, so one network fits any map size.
//!
//! Order `[x, y, x_d, y_d]`; `x' = 2 (x − x₀) / W − 1` with `x₀` the grid's west edge and `W`
//! its width in metres (likewise north). Points off the map fall outside [−1, 1].

use crate::interfaces::LandGrid;
use crate::network::VVN_INPUTS;

/// The four normalised inputs.
///
/// ```
/// # use vnplv_controller::interfaces::{LandGrid, LonLat, MapHeader};
/// # let header = MapHeader { reference: LonLat { lon: 0.0, lat: 0.0 }, bbox: [-1.0, -1.0, 1.0, 1.0],
/// #     origin: [0.0, 0.0], cell_m: 10.0, width: 8, height: 4 };
/// # let payload = [0u8; 4];
/// # let mut file = header.encode(&payload).unwrap().to_vec();
/// # file.extend_from_slice(&payload);
/// let grid = LandGrid::from_bytes(&file).unwrap(); // 80 m × 40 m
/// let x = vnplv_controller::vvn_input::vvn_input(&grid, [0.0, 20.0], [80.0, 40.0]);
/// assert_eq!(x, [-1.0, 0.0, 1.0, 1.0]);
/// ```
pub fn vvn_input(
    grid: &LandGrid<'_>,
    position: [f32; 2],
    destination: [f32; 2],
) -> [f32; VVN_INPUTS] {
    let o = grid.header().origin;
    let extent = [
        grid.width() as f32 * grid.cell_m(),
        grid.height() as f32 * grid.cell_m(),
    ];
    let n = |v: f32, axis: usize| 2.0 * (v - o[axis]) / extent[axis] - 1.0;
    [
        n(position[0], 0),
        n(position[1], 1),
        n(destination[0], 0),
        n(destination[1], 1),
    ]
}
