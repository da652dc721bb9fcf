//! Labelled pictures for vnplv's offline commands: the training curves of `vnplv-train` and
//! the RATD chart of `vnplv chart`.
//!
//! tiny-skia draws the shapes but has no text; embedded-graphics' bitmap fonts draw crisp
//! labels at chart sizes without a font file to ship or a font renderer to build. This crate
//! joins the two, so that both commands' pictures carry their titles, axes and legends
//! instead of leaving a caption elsewhere to say what the colours mean.
//!
//! | module | what it draws |
//! | --- | --- |
//! | [`text`] | a line of text at a point, in one of two sizes |
//! | [`nice_ticks`] | no picture: round values for an axis (steps of 1, 2 or 5 × 10ⁿ) |
//! | [`axes`] | a plot area: its grid, tick labels and title, and data → pixel |
//! | [`legend`] | a row of colour swatches, each with its name |
//!
//! ```
//! use vnplv_plot::{axes::Axes, legend::legend, nice_ticks::Ticks, text::{Anchor, FontSize, draw_text}};
//!
//! let mut pm = tiny_skia::Pixmap::new(300, 200).unwrap();
//! pm.fill(tiny_skia::Color::WHITE);
//! let x = Ticks::covering(0.0, 1000.0, 5);
//! let y = Ticks::covering(0.0, 1.0, 5);
//! let axes = Axes::new([50.0, 30.0, 290.0, 170.0], &x, &y);
//! axes.draw(&mut pm, "arrivals", Some(&x), Some("steps"));
//! legend(&mut pm, &[("greedy", [31, 119, 180])], 60.0, 190.0);
//! draw_text(&mut pm, "x", 10.0, 10.0, Anchor::Left, FontSize::Label, [0, 0, 0]);
//! assert!(pm.pixels().iter().any(|p| p.red() < 100));
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod axes;
pub mod legend;
pub mod nice_ticks;
pub mod text;
