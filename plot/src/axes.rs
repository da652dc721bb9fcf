//! A plot area: where data values fall in the picture, and its grid, tick labels and title.

use tiny_skia::{Paint, Pixmap, Rect, Transform};

use crate::nice_ticks::Ticks;
use crate::text::{Anchor, FontSize, draw_text};

const GRID: [u8; 3] = [215, 215, 215];
const INK: [u8; 3] = [60, 60, 60];

/// A rectangle of the picture and the data ranges it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// Left, top, right, bottom, pixels.
    pub area: [f32; 4],
    /// The x range, left to right.
    pub x: [f64; 2],
    /// The y range, bottom to top.
    pub y: [f64; 2],
    y_ticks: Ticks,
}

impl Axes {
    /// The area `[left, top, right, bottom]` showing the ranges of `x` and `y`.
    pub fn new(area: [f32; 4], x: &Ticks, y: &Ticks) -> Self {
        Self {
            area,
            x: x.range(),
            y: y.range(),
            y_ticks: y.clone(),
        }
    }

    /// The pixel of data point `(x, y)`, held to the area (a value off the axis is drawn at
    /// its edge, not over the next panel).
    ///
    /// ```
    /// use vnplv_plot::{axes::Axes, nice_ticks::Ticks};
    /// let a = Axes::new([10.0, 0.0, 110.0, 50.0], &Ticks::covering(0.0, 10.0, 5), &Ticks::covering(0.0, 1.0, 5));
    /// assert_eq!(a.to_px(5.0, 0.0), (60.0, 50.0));
    /// assert_eq!(a.to_px(5.0, 2.0), (60.0, 0.0));
    /// ```
    pub fn to_px(&self, x: f64, y: f64) -> (f32, f32) {
        let [l, t, r, b] = self.area;
        let u = ((x - self.x[0]) / (self.x[1] - self.x[0])).clamp(0.0, 1.0) as f32;
        let v = ((y - self.y[0]) / (self.y[1] - self.y[0])).clamp(0.0, 1.0) as f32;
        (l + (r - l) * u, b - (b - t) * v)
    }

    /// Draws a grey line at each y tick with its label on the left, `title` above the area,
    /// and, given `x_ticks`, their labels below it with `x_title` at the right end.
    pub fn draw(
        &self,
        pm: &mut Pixmap,
        title: &str,
        x_ticks: Option<&Ticks>,
        x_title: Option<&str>,
    ) {
        let [l, t, r, b] = self.area;
        for &v in &self.y_ticks.values {
            let (_, y) = self.to_px(self.x[0], v);
            fill(pm, l, y, r - l, 1.0, GRID);
            draw_text(
                pm,
                &self.y_ticks.label(v),
                l - 5.0,
                y,
                Anchor::Right,
                FontSize::Label,
                INK,
            );
        }
        fill(pm, l, b, r - l, 1.0, INK);
        draw_text(
            pm,
            title,
            l,
            t - FontSize::Title.height() * 0.8,
            Anchor::Left,
            FontSize::Title,
            INK,
        );
        let below = b + FontSize::Label.height() * 0.8;
        if let Some(ticks) = x_ticks {
            for &v in &ticks.values {
                let (x, _) = self.to_px(v, self.y[0]);
                fill(pm, x, b, 1.0, 4.0, INK);
                draw_text(
                    pm,
                    &ticks.label(v),
                    x,
                    below,
                    Anchor::Centre,
                    FontSize::Label,
                    INK,
                );
            }
        }
        if let Some(name) = x_title {
            let w = FontSize::Label.width(name);
            let x = r - w / 2.0;
            let y = below + FontSize::Label.height() * 1.1;
            draw_text(pm, name, x, y, Anchor::Centre, FontSize::Label, INK);
        }
    }
}

/// Fills a rectangle; one of no size or off the picture is nothing.
pub fn fill(pm: &mut Pixmap, x: f32, y: f32, w: f32, h: f32, rgb: [u8; 3]) {
    let mut paint = Paint::default();
    paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    if let Some(rect) = Rect::from_xywh(x, y, w, h) {
        pm.fill_rect(rect, &paint, Transform::identity(), None);
    }
}
