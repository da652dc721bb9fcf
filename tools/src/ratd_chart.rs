//! `vnplv chart`: a grouped bar chart of RATD per distance bin from `vnplv eval --json` reports.
//!
//! One group of bars per bin (0.01° … 0.32°, left to right), one bar per report in the order
//! given, coloured from a fixed palette; grey lines mark every 10%. The picture carries no
//! text (the renderer has no fonts): the README's caption names the colours.

use std::path::{Path, PathBuf};

use tiny_skia::{Color, Paint, Pixmap, Rect, Transform};

use crate::picture::PictureError;

/// The colours of the bars, in report order.
pub const PALETTE: [[u8; 3]; 8] = [
    [150, 150, 150],
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [23, 190, 207],
];

/// Why a chart could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    /// A report could not be read.
    #[error("{path}: {why}")]
    Report {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// No reports, or more than the palette holds.
    #[error("give 1 to {} reports", PALETTE.len())]
    Count,
    /// The picture failed.
    #[error(transparent)]
    Picture(#[from] PictureError),
}

/// RATD per bin (percent; `None` for an empty bin) of one `vnplv eval --json` report.
pub fn read_ratd(path: &Path) -> Result<Vec<Option<f64>>, ChartError> {
    let bad = |why: String| ChartError::Report {
        path: path.to_path_buf(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let bins = v
        .get("ratd_by_bin")
        .and_then(|b| b.as_array())
        .ok_or_else(|| bad("no ratd_by_bin: not a `vnplv eval --json` report".into()))?;
    Ok(bins
        .iter()
        .map(|b| b.get("ratd").and_then(serde_json::Value::as_f64))
        .collect())
}

/// Draws the reports' RATD into `png`.
pub fn draw(reports: &[Vec<Option<f64>>], png: &Path) -> Result<(), ChartError> {
    if reports.is_empty() || reports.len() > PALETTE.len() {
        return Err(ChartError::Count);
    }
    let bins = reports.iter().map(Vec::len).max().unwrap_or(0).max(1);
    let (w, h) = (900u32, 360u32);
    let mut pm = Pixmap::new(w, h).ok_or(PictureError::Size(w, h))?;
    pm.fill(Color::WHITE);
    let (l, r, t, b) = (20.0f32, w as f32 - 20.0, 20.0f32, h as f32 - 20.0);
    let mut grey = Paint::default();
    grey.set_color_rgba8(210, 210, 210, 255);
    for g in 0..=10 {
        let y = b - (b - t) * g as f32 / 10.0;
        if let Some(rect) = Rect::from_xywh(l, y, r - l, 1.0) {
            pm.fill_rect(rect, &grey, Transform::identity(), None);
        }
    }
    let group = (r - l) / bins as f32;
    let bar = group * 0.8 / reports.len() as f32;
    for (k, report) in reports.iter().enumerate() {
        let mut paint = Paint::default();
        let c = PALETTE[k];
        paint.set_color_rgba8(c[0], c[1], c[2], 255);
        for (bin, ratd) in report.iter().enumerate() {
            let Some(v) = ratd else { continue };
            let height = (b - t) * (*v as f32 / 100.0).clamp(0.0, 1.0);
            let x = l + group * bin as f32 + group * 0.1 + bar * k as f32;
            if let Some(rect) = Rect::from_xywh(x, b - height, bar * 0.9, height.max(1.0)) {
                pm.fill_rect(rect, &paint, Transform::identity(), None);
            }
        }
    }
    crate::picture::save_png(&pm, png).map_err(ChartError::Picture)
}
