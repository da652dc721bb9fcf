//! A line of text on a [`Pixmap`], in embedded-graphics' ISO 8859-1 bitmap fonts.
//!
//! ISO 8859-1 rather than ASCII for the degree sign of the distance bins (`0.01°`); a
//! character outside it is drawn as `?`. The glyphs are set opaque, unblended: a bitmap font
//! has no partial pixels to blend.

use core::convert::Infallible;

use embedded_graphics::mono_font::{MonoFont, MonoTextStyle, iso_8859_1};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::{DrawTarget, Drawable, OriginDimensions, Pixel, Point, RgbColor};
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};
use tiny_skia::{Pixmap, PremultipliedColorU8};

/// How large a text is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FontSize {
    /// Tick labels and legend names: 7 × 13 pixels a character.
    Label,
    /// Panel titles: 8 × 13, bold.
    Title,
}

impl FontSize {
    fn font(self) -> &'static MonoFont<'static> {
        match self {
            Self::Label => &iso_8859_1::FONT_7X13,
            Self::Title => &iso_8859_1::FONT_8X13_BOLD,
        }
    }

    /// The height of a line, pixels.
    pub fn height(self) -> f32 {
        self.font().character_size.height as f32
    }

    /// The width `text` takes, pixels.
    ///
    /// ```
    /// use vnplv_plot::text::FontSize;
    /// assert_eq!(FontSize::Label.width("0.32°"), 35.0);
    /// assert_eq!(FontSize::Label.width(""), 0.0);
    /// ```
    pub fn width(self, text: &str) -> f32 {
        let f = self.font();
        let n = text.chars().count() as f32;
        let w = n * (f.character_size.width + f.character_spacing) as f32;
        (w - f.character_spacing as f32).max(0.0)
    }
}

/// Where a text stands on its point: starting there, centred on it, or ending there; in
/// every case centred on it vertically.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at the point.
    Left,
    /// The text is centred on the point.
    Centre,
    /// The text ends at the point.
    Right,
}

/// Draws `text` at `(x, y)` in colour `rgb`; what falls outside the picture is cut off.
pub fn draw_text(
    pm: &mut Pixmap,
    text: &str,
    x: f32,
    y: f32,
    anchor: Anchor,
    size: FontSize,
    rgb: [u8; 3],
) {
    let style = MonoTextStyle::new(size.font(), Rgb888::new(rgb[0], rgb[1], rgb[2]));
    let layout = TextStyleBuilder::new()
        .alignment(match anchor {
            Anchor::Left => Alignment::Left,
            Anchor::Centre => Alignment::Center,
            Anchor::Right => Alignment::Right,
        })
        .baseline(Baseline::Middle)
        .build();
    let at = Point::new(x.round() as i32, y.round() as i32);
    let Ok(_) = Text::with_text_style(text, at, style, layout).draw(&mut Target(pm));
}

/// A [`Pixmap`] as an embedded-graphics [`DrawTarget`].
struct Target<'a>(&'a mut Pixmap);

impl OriginDimensions for Target<'_> {
    fn size(&self) -> embedded_graphics::prelude::Size {
        embedded_graphics::prelude::Size::new(self.0.width(), self.0.height())
    }
}

impl DrawTarget for Target<'_> {
    type Color = Rgb888;
    type Error = Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Infallible>
    where
        I: IntoIterator<Item = Pixel<Rgb888>>,
    {
        let (w, h) = (self.0.width() as i32, self.0.height() as i32);
        let data = self.0.pixels_mut();
        for Pixel(p, c) in pixels {
            if (0..w).contains(&p.x) && (0..h).contains(&p.y) {
                let i = (p.y * w + p.x) as usize;
                if let (Some(px), Some(c)) = (
                    data.get_mut(i),
                    PremultipliedColorU8::from_rgba(c.r(), c.g(), c.b(), 255),
                ) {
                    *px = c;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The columns and rows holding any dark pixel: `(x0, x1, y0, y1)`, inclusive.
    fn inked(pm: &Pixmap) -> Option<(u32, u32, u32, u32)> {
        let w = pm.width();
        let mut b: Option<(u32, u32, u32, u32)> = None;
        for (i, p) in pm.pixels().iter().enumerate() {
            if p.red() < 128 {
                let (x, y) = (i as u32 % w, i as u32 / w);
                b = Some(match b {
                    None => (x, x, y, y),
                    Some((a, c, d, e)) => (a.min(x), c.max(x), d.min(y), e.max(y)),
                });
            }
        }
        b
    }

    fn white(w: u32, h: u32) -> Pixmap {
        let mut pm = Pixmap::new(w, h).unwrap();
        pm.fill(tiny_skia::Color::WHITE);
        pm
    }

    #[test]
    fn a_text_stands_where_its_anchor_says_within_its_measured_width() {
        for (anchor, x) in [(Anchor::Left, 100.0), (Anchor::Right, 100.0)] {
            let mut pm = white(200, 60);
            draw_text(
                &mut pm,
                "RATD 0.32°",
                x,
                30.0,
                anchor,
                FontSize::Label,
                [0; 3],
            );
            let (x0, x1, y0, y1) = inked(&pm).unwrap();
            let width = FontSize::Label.width("RATD 0.32°");
            match anchor {
                Anchor::Left => assert!(x0 >= 100 && (x1 as f32) < 100.0 + width, "{x0}..{x1}"),
                _ => assert!(x1 < 100 && (x0 as f32) >= 100.0 - width, "{x0}..{x1}"),
            }
            // Centred vertically on its point, within a line.
            assert!(y0 < 30 && y1 > 30 && (y1 - y0) as f32 <= FontSize::Label.height());
        }
        let mut pm = white(200, 60);
        draw_text(
            &mut pm,
            "mmm",
            100.0,
            30.0,
            Anchor::Centre,
            FontSize::Title,
            [0; 3],
        );
        let (x0, x1, _, _) = inked(&pm).unwrap();
        assert!(
            (100 - x0 as i32).abs_diff(x1 as i32 - 100) <= 2,
            "{x0}..{x1}"
        );
    }

    #[test]
    fn a_text_past_the_edge_is_cut_off_not_a_panic() {
        let mut pm = white(20, 10);
        draw_text(
            &mut pm,
            "a long text",
            -30.0,
            5.0,
            Anchor::Left,
            FontSize::Label,
            [0; 3],
        );
        draw_text(
            &mut pm,
            "x",
            1e9,
            -1e9,
            Anchor::Right,
            FontSize::Title,
            [0; 3],
        );
        draw_text(
            &mut pm,
            "x",
            f32::NAN,
            5.0,
            Anchor::Centre,
            FontSize::Label,
            [0; 3],
        );
        assert!(inked(&pm).is_some());
    }
}
