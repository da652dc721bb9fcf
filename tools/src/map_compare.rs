//! `vnplv map compare`: another land layer rasterised on a map's own grid, cell by cell.
//!
//! Only cells whose centre lies inside the map's lon/lat box are compared: the grid's metre
//! rectangle reaches slightly past the box, where the other layer may have no data.

use std::path::{Path, PathBuf};

use geo::{Coord, MapCoords};
use serde::Serialize;
use vnplv_interfaces::{Cell, Local, LonLat};

use crate::bbox::BBox;
use crate::coastline::{CoastlineError, read_land};
use crate::map_file_io::{MapFile, MapOpenError};
use crate::raster::{BitGrid, GridSpec};

/// Why two layers could not be compared.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The map could not be opened.
    #[error(transparent)]
    Map(#[from] MapOpenError),
    /// The other layer could not be read.
    #[error(transparent)]
    Layer(#[from] CoastlineError),
    /// The map's box is not a valid box.
    #[error("{0}: the map's box is invalid")]
    BadBox(PathBuf),
    /// None of the other layer's land lies in the map's box, where the map has some: an IoU
    /// of 0 would read as a comparison that was made.
    #[error("{0}: none of its land lies in the map's box (another place, or another projection?)")]
    NoOverlap(PathBuf),
}

/// Agreement of two rasters over the map's box.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Comparison {
    /// Land ∩ / land ∪.
    pub land_iou: f64,
    /// Water ∩ / water ∪.
    pub water_iou: f64,
    /// Share of cells where both say the same.
    pub agree: f64,
    /// Cells compared.
    pub cells: u64,
    /// Cells land in the map only.
    pub land_only_in_map: u64,
    /// Cells land in the other layer only.
    pub land_only_in_other: u64,
}

/// Compares the map at `map` with the land layer `other` (already buffered, in any CRS the
/// reader knows).
pub fn compare(map: &Path, other: &Path) -> Result<Comparison, CompareError> {
    let file = MapFile::open(map)?;
    let grid = file.grid()?;
    let frame = file.frame()?;
    let h = grid.header();
    let bbox = BBox::from_array(h.bbox).map_err(|_| CompareError::BadBox(file.path.clone()))?;
    let spec = GridSpec {
        origin: [f64::from(h.origin[0]), f64::from(h.origin[1])],
        cell_m: f64::from(h.cell_m),
        width: h.width,
        height: h.height,
    };
    let layer = read_land(other)?;
    let mut theirs = BitGrid::new(spec);
    for p in &layer.polygons {
        let m = p.map_coords(|c| {
            let l = frame.to_local(LonLat { lon: c.x, lat: c.y });
            Coord { x: l.x, y: l.y }
        });
        theirs.fill_polygon(&m);
    }
    let (mut both_land, mut both_water, mut mine_only, mut theirs_only) = (0u64, 0u64, 0u64, 0u64);
    for row in 0..spec.height {
        for col in 0..spec.width {
            let (x, y) = grid.cell_centre(Cell { col, row });
            let inside = frame
                .to_geo(Local {
                    x: f64::from(x),
                    y: f64::from(y),
                })
                .is_ok_and(|g| bbox.contains(g));
            if !inside {
                continue;
            }
            match (
                grid.is_land_cell(i64::from(col), i64::from(row)),
                theirs.get(col, row),
            ) {
                (true, true) => both_land += 1,
                (false, false) => both_water += 1,
                (true, false) => mine_only += 1,
                (false, true) => theirs_only += 1,
            }
        }
    }
    if both_land + theirs_only == 0 && mine_only > 0 {
        return Err(CompareError::NoOverlap(other.to_path_buf()));
    }
    let cells = both_land + both_water + mine_only + theirs_only;
    let ratio = |a: u64, b: u64| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    Ok(Comparison {
        land_iou: ratio(both_land, both_land + mine_only + theirs_only),
        water_iou: ratio(both_water, both_water + mine_only + theirs_only),
        agree: ratio(both_land + both_water, cells),
        cells,
        land_only_in_map: mine_only,
        land_only_in_other: theirs_only,
    })
}
