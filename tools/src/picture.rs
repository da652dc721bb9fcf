//! Pictures of a map: one pixel a cell, north up, for the README and for eyes.

use std::path::Path;

use tiny_skia::{ColorU8, Pixmap};

use crate::raster::BitGrid;

/// Open water.
pub const WATER: [u8; 3] = [166, 206, 227];
/// The safety buffer: water the vessel may not use.
pub const BUFFER: [u8; 3] = [246, 222, 160];
/// Land itself.
pub const LAND: [u8; 3] = [120, 150, 95];

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// Width or height is zero or too large for a picture.
    #[error("a {0} x {1} picture cannot be made")]
    Size(u32, u32),
    /// The PNG could not be written.
    #[error("{path}: {reason}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// The encoder's message.
        reason: String,
    },
}

/// The map: land, the buffer ring around it, water. `land` and `buffered` share one grid.
pub fn map_picture(land: &BitGrid, buffered: &BitGrid) -> Result<Pixmap, PictureError> {
    let (w, h) = (buffered.spec.width, buffered.spec.height);
    let mut pm = Pixmap::new(w, h).ok_or(PictureError::Size(w, h))?;
    let px = pm.pixels_mut();
    for row in 0..h {
        // Row 0 of the grid is the south edge; row 0 of the picture is the top.
        let y = (h - 1 - row) as usize;
        for col in 0..w {
            let c = if land.get(col, row) {
                LAND
            } else if buffered.get(col, row) {
                BUFFER
            } else {
                WATER
            };
            px[y * w as usize + col as usize] =
                ColorU8::from_rgba(c[0], c[1], c[2], 255).premultiply();
        }
    }
    Ok(pm)
}

/// Writes a picture as PNG.
pub fn save_png(pm: &Pixmap, path: &Path) -> Result<(), PictureError> {
    pm.save_png(path).map_err(|e| PictureError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}
