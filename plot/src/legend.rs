//! A row of colour swatches, each with its name: what each line or bar of a chart is.

use tiny_skia::Pixmap;

use crate::axes::fill;
use crate::text::{Anchor, FontSize, draw_text};

/// Draws `items` left to right from `(x, y)` (the row's left end, centred on `y`) and returns
/// where the row ends, pixels.
///
/// ```
/// use vnplv_plot::legend::legend;
/// let mut pm = tiny_skia::Pixmap::new(200, 20).unwrap();
/// let end = legend(&mut pm, &[("a", [255, 0, 0]), ("bb", [0, 0, 255])], 5.0, 10.0);
/// assert!(end > 5.0 && end < 200.0);
/// assert_eq!(pm.pixel(8, 10).unwrap().red(), 255);
/// ```
pub fn legend(pm: &mut Pixmap, items: &[(&str, [u8; 3])], x: f32, y: f32) -> f32 {
    const SWATCH: f32 = 10.0;
    let mut at = x;
    for (name, rgb) in items {
        fill(pm, at, y - SWATCH / 2.0, SWATCH, SWATCH, *rgb);
        at += SWATCH + 4.0;
        draw_text(pm, name, at, y, Anchor::Left, FontSize::Label, [40, 40, 40]);
        at += FontSize::Label.width(name) + 14.0;
    }
    at - 14.0
}
