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

/// Writes a picture as PNG, replacing the file whole ([`crate::atomic_file`]).
pub fn save_png(pm: &Pixmap, path: &Path) -> Result<(), PictureError> {
    let bad = |reason: String| PictureError::Write {
        path: path.to_path_buf(),
        reason,
    };
    let png = pm.encode_png().map_err(|e| bad(e.to_string()))?;
    crate::atomic_file::write_atomically(path, &png).map_err(|e| bad(e.source.to_string()))
}

/// A picture of a map to draw on, in the map's metres.
pub struct Canvas {
    /// The pixels.
    pub pixmap: Pixmap,
    origin: [f32; 2],
    cell_m: f32,
    height: u32,
}

impl Canvas {
    /// The map's own picture (`map.png` beside `map.bin`) if there is one of the grid's size,
    /// else land and water drawn from the grid.
    pub fn for_map(
        grid: &vnplv_interfaces::LandGrid<'_>,
        picture: Option<&Path>,
    ) -> Result<Canvas, PictureError> {
        let (w, h) = (grid.width(), grid.height());
        let loaded = picture
            .and_then(|p| Pixmap::load_png(p).ok())
            .filter(|pm| pm.width() == w && pm.height() == h);
        let pixmap = match loaded {
            Some(pm) => pm,
            None => {
                let mut pm = Pixmap::new(w, h).ok_or(PictureError::Size(w, h))?;
                let px = pm.pixels_mut();
                for row in 0..h {
                    for col in 0..w {
                        let c = if grid.is_land_cell(i64::from(col), i64::from(row)) {
                            LAND
                        } else {
                            WATER
                        };
                        px[((h - 1 - row) * w + col) as usize] =
                            ColorU8::from_rgba(c[0], c[1], c[2], 255).premultiply();
                    }
                }
                pm
            }
        };
        let o = grid.header().origin;
        Ok(Canvas {
            pixmap,
            origin: o,
            cell_m: grid.cell_m(),
            height: h,
        })
    }

    fn to_px(&self, p: [f32; 2]) -> (f32, f32) {
        (
            (p[0] - self.origin[0]) / self.cell_m,
            self.height as f32 - (p[1] - self.origin[1]) / self.cell_m,
        )
    }

    /// A polyline through `points` (metres).
    pub fn line(&mut self, points: &[[f32; 2]], rgba: [u8; 4], width_px: f32) {
        let mut pb = tiny_skia::PathBuilder::new();
        for (i, p) in points.iter().enumerate() {
            let (x, y) = self.to_px(*p);
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        let Some(path) = pb.finish() else {
            return;
        };
        let mut paint = tiny_skia::Paint::default();
        paint.set_color_rgba8(rgba[0], rgba[1], rgba[2], rgba[3]);
        paint.anti_alias = true;
        let stroke = tiny_skia::Stroke {
            width: width_px,
            line_join: tiny_skia::LineJoin::Round,
            line_cap: tiny_skia::LineCap::Round,
            ..Default::default()
        };
        self.pixmap.stroke_path(
            &path,
            &paint,
            &stroke,
            tiny_skia::Transform::identity(),
            None,
        );
    }

    /// A filled circle at `p` (metres).
    pub fn dot(&mut self, p: [f32; 2], radius_px: f32, rgba: [u8; 4]) {
        let (x, y) = self.to_px(p);
        let Some(path) = tiny_skia::PathBuilder::from_circle(x, y, radius_px) else {
            return;
        };
        let mut paint = tiny_skia::Paint::default();
        paint.set_color_rgba8(rgba[0], rgba[1], rgba[2], rgba[3]);
        paint.anti_alias = true;
        self.pixmap.fill_path(
            &path,
            &paint,
            tiny_skia::FillRule::Winding,
            tiny_skia::Transform::identity(),
            None,
        );
    }

    /// Writes the picture as PNG.
    pub fn save(&self, path: &Path) -> Result<(), PictureError> {
        save_png(&self.pixmap, path)
    }
}
