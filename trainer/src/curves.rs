//! The training log: one CSV row per report interval, and the curves drawn from it.

use std::io::Write;
use std::path::Path;

use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};
use vnplv_plot::axes::Axes;
use vnplv_plot::legend::legend;
use vnplv_plot::nice_ticks::Ticks;
use vnplv_plot::text::FontSize;

use vnplv_simulator::mission::BINS_DEG;

/// One report row.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// Environment steps so far.
    pub step: u64,
    /// Gradient updates so far.
    pub updates: u64,
    /// Exploration now.
    pub epsilon: f64,
    /// Mean loss of the updates since the last row (NaN before the first).
    pub loss: f64,
    /// Mean summed reward of the missions ended since the last row (NaN if none).
    pub mission_return: f64,
    /// Arrival rate of each bin over its recent training missions (NaN if none yet).
    pub ratd: [f64; BINS_DEG.len()],
    /// Environment steps per second since the last row.
    pub steps_per_s: f64,
    /// Seconds since the run (or its resumption) began.
    pub elapsed_s: f64,
}

/// The CSV header.
pub fn header() -> String {
    let bins: Vec<String> = BINS_DEG.iter().map(|b| format!("ratd_{b}")).collect();
    format!(
        "step,updates,epsilon,loss,mission_return,{},steps_per_s,elapsed_s",
        bins.join(",")
    )
}

impl Row {
    /// The row as CSV.
    pub fn csv(&self) -> String {
        let bins: Vec<String> = self.ratd.iter().map(|v| format!("{v:.4}")).collect();
        format!(
            "{},{},{:.4},{:.6},{:.4},{},{:.1},{:.1}",
            self.step,
            self.updates,
            self.epsilon,
            self.loss,
            self.mission_return,
            bins.join(","),
            self.steps_per_s,
            self.elapsed_s
        )
    }

    /// Parses a row written by [`Row::csv`].
    pub fn parse(line: &str) -> Option<Row> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 7 + BINS_DEG.len() {
            return None;
        }
        let num = |s: &str| s.trim().parse::<f64>().ok();
        let mut ratd = [f64::NAN; BINS_DEG.len()];
        for (k, v) in ratd.iter_mut().enumerate() {
            *v = num(f[5 + k])?;
        }
        Some(Row {
            step: f[0].trim().parse().ok()?,
            updates: f[1].trim().parse().ok()?,
            epsilon: num(f[2])?,
            loss: num(f[3])?,
            mission_return: num(f[4])?,
            ratd,
            steps_per_s: num(f[5 + BINS_DEG.len()])?,
            elapsed_s: num(f[6 + BINS_DEG.len()])?,
        })
    }
}

/// Appends rows to `train.csv`, writing the header when the file is new.
pub struct CsvLog {
    file: std::fs::File,
}

impl CsvLog {
    /// Opens the log at `path`: a new one, or, for a run resumed from its checkpoint at step
    /// `resumed_at`, the old one less its rows past that step. Those steps are sailed again:
    /// appended to as it was, the log held them twice, and the curves went back on themselves.
    pub fn open(path: &Path, resumed_at: Option<u64>) -> std::io::Result<Self> {
        let kept = match resumed_at {
            Some(at) if path.exists() => read(path)?.into_iter().filter(|r| r.step <= at).collect(),
            _ => Vec::new(),
        };
        // Written whole, then renamed: a crash here leaves the old log, never half of one.
        let tmp = path.with_extension("csv.tmp");
        {
            let mut f = std::fs::File::create(&tmp)?;
            writeln!(f, "{}", header())?;
            for r in &kept {
                writeln!(f, "{}", r.csv())?;
            }
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)?;
        let file = std::fs::OpenOptions::new().append(true).open(path)?;
        Ok(Self { file })
    }

    /// Writes one row and flushes it, so that nothing is lost on a crash.
    pub fn write(&mut self, row: &Row) -> std::io::Result<()> {
        writeln!(self.file, "{}", row.csv())?;
        self.file.flush()
    }
}

/// Reads the rows of a log: its header must be [`header`], and each row a row. A last line
/// without its newline was cut by a crash while it was written, and is dropped: it may still
/// parse, with a number cut short.
pub fn read(path: &Path) -> std::io::Result<Vec<Row>> {
    let text = std::fs::read_to_string(path)?;
    let bad = |why: String| std::io::Error::new(std::io::ErrorKind::InvalidData, why);
    let mut lines = text.lines();
    if lines.next() != Some(header().as_str()) {
        return Err(bad(
            "its first line is not the vnplv-train log's header".into()
        ));
    }
    let mut lines: Vec<&str> = lines.collect();
    if !text.ends_with('\n') && !lines.is_empty() {
        lines.pop();
    }
    let mut rows = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        let row =
            Row::parse(line).ok_or_else(|| bad(format!("line {} is not a log row", i + 2)))?;
        rows.push(row);
    }
    Ok(rows)
}

const W: u32 = 900;
const PANEL_H: u32 = 230;
const BIN_COLOURS: [[u8; 3]; 6] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
];
const LINE: [u8; 3] = [20, 20, 20];

/// Draws three panels, top to bottom, against environment steps: the mission return, the
/// loss (log10), and the recent arrival rate of each bin (0 to 1, one colour a bin, named in
/// the panel's legend). Each panel has its title, its axes' tick labels and a grey line at
/// each y tick.
pub fn draw(rows: &[Row], png: &Path) -> Result<(), String> {
    let mut pm = Pixmap::new(W, 3 * PANEL_H).ok_or("cannot make the picture")?;
    pm.fill(Color::WHITE);
    let max_step = rows.iter().map(|r| r.step).max().unwrap_or(1).max(1);
    let steps = Ticks::covering(0.0, max_step as f64, 8);
    let finite = |v: f64| v.is_finite().then_some(v);
    let returns: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.step as f64, finite(r.mission_return)?)))
        .collect();
    let losses: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.step as f64, finite(r.loss)?.max(1e-9).log10())))
        .collect();
    let bins: Vec<Series> = (0..BINS_DEG.len())
        .map(|b| {
            (
                rows.iter()
                    .filter_map(|r| Some((r.step as f64, finite(r.ratd[b])?)))
                    .collect(),
                BIN_COLOURS[b],
            )
        })
        .collect();
    let panels: [(&str, Vec<Series>, Option<Ticks>); 3] = [
        (
            "Return of the missions ended in each report interval",
            vec![(returns, LINE)],
            None,
        ),
        ("Loss, log10", vec![(losses, LINE)], None),
        (
            "Recent arrival rate, by distance bin",
            bins,
            Some(Ticks::covering(0.0, 1.0, 5)),
        ),
    ];
    for (k, (title, series, y)) in panels.iter().enumerate() {
        let top = (k as u32 * PANEL_H) as f32;
        let area = [
            60.0,
            top + 30.0,
            W as f32 - 20.0,
            top + PANEL_H as f32 - 42.0,
        ];
        let y = y.clone().unwrap_or_else(|| {
            let ys = series.iter().flat_map(|s| s.0.iter().map(|p| p.1));
            let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
            Ticks::covering(lo, hi, 5)
        });
        let axes = Axes::new(area, &steps, &y);
        axes.draw(&mut pm, title, Some(&steps), Some("environment steps"));
        for (points, rgb) in series {
            stroke(&mut pm, &axes, points, *rgb);
        }
    }
    let names: Vec<String> = BINS_DEG.iter().map(|b| format!("{b}°")).collect();
    let items: Vec<(&str, [u8; 3])> = names.iter().map(String::as_str).zip(BIN_COLOURS).collect();
    let width = items
        .iter()
        .map(|(n, _)| FontSize::Label.width(n) + 28.0)
        .sum::<f32>();
    let title_y = (2 * PANEL_H) as f32 + 30.0 - FontSize::Title.height() * 0.8;
    legend(&mut pm, &items, W as f32 - 20.0 - width, title_y);
    pm.save_png(png).map_err(|e| e.to_string())
}

type Series = (Vec<(f64, f64)>, [u8; 3]);

fn stroke(pm: &mut Pixmap, axes: &Axes, points: &[(f64, f64)], rgb: [u8; 3]) {
    let mut pb = PathBuilder::new();
    for (i, &(x, y)) in points.iter().enumerate() {
        let (px, py) = axes.to_px(x, y);
        if i == 0 {
            pb.move_to(px, py);
        } else {
            pb.line_to(px, py);
        }
    }
    if let Some(path) = pb.finish() {
        let mut paint = Paint::default();
        paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
        paint.anti_alias = true;
        let stroke = Stroke {
            width: 1.5,
            ..Stroke::default()
        };
        pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plain row at `step`.
    fn row_at(step: u64) -> Row {
        Row {
            step,
            updates: step / 4,
            epsilon: 0.5,
            loss: 0.1,
            mission_return: 0.0,
            ratd: [0.0; BINS_DEG.len()],
            steps_per_s: 1.0,
            elapsed_s: 1.0,
        }
    }

    #[test]
    fn rows_survive_the_csv() {
        let row = Row {
            step: 1200,
            updates: 300,
            epsilon: 0.5,
            loss: 0.125,
            mission_return: -2.5,
            ratd: [1.0, 0.5, f64::NAN, 0.25, 0.0, 0.75],
            steps_per_s: 321.5,
            elapsed_s: 12.0,
        };
        let back = Row::parse(&row.csv()).unwrap();
        assert_eq!(back.step, 1200);
        assert_eq!(back.ratd[1], 0.5);
        assert!(back.ratd[2].is_nan());
        assert_eq!(header().split(',').count(), row.csv().split(',').count());
    }

    #[test]
    fn the_curves_carry_their_labels_and_legend_and_an_empty_log_still_draws() {
        let dir = std::env::temp_dir().join(format!("vnplv-curves-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = dir.join("curves.png");
        let rows: Vec<Row> = (1..=20u32)
            .map(|k| Row {
                step: u64::from(k) * 1000,
                updates: u64::from(k) * 250,
                epsilon: 0.5,
                loss: 0.5 / f64::from(k),
                mission_return: f64::from(k) - 5.0,
                ratd: [f64::from(k) / 20.0; BINS_DEG.len()],
                steps_per_s: 1.0,
                elapsed_s: 1.0,
            })
            .collect();
        draw(&rows, &png).unwrap();
        let pm = Pixmap::load_png(&png).unwrap();
        let dark = |x: u32, y: u32| pm.pixel(x, y).is_some_and(|p| p.red() < 128);
        for k in 0..3 {
            let top = k * PANEL_H;
            // The y tick labels, left of the plot area, and the x ones below it.
            assert!(
                (top..top + PANEL_H).any(|y| (0..55).any(|x| dark(x, y))),
                "panel {k}"
            );
            let below = top + PANEL_H - 35..top + PANEL_H - 20;
            assert!(
                below.clone().any(|y| (60..W).any(|x| dark(x, y))),
                "panel {k}"
            );
        }
        let legend_rows = 2 * PANEL_H + 10..2 * PANEL_H + 30;
        for c in BIN_COLOURS {
            assert!(
                legend_rows.clone().any(|y| (W / 2..W).any(|x| {
                    pm.pixel(x, y)
                        .is_some_and(|p| [p.red(), p.green(), p.blue()] == c)
                })),
                "{c:?}"
            );
        }
        draw(&[], &png).unwrap();
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_log_is_read_strictly_but_for_a_last_row_cut_by_a_crash() {
        let dir = std::env::temp_dir().join(format!("vnplv-csv-strict-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("train.csv");
        let row = row_at(1000);
        let whole = format!("{}\n{}\n{}\n", header(), row.csv(), row.csv());
        std::fs::write(&path, &whole).unwrap();
        assert_eq!(read(&path).unwrap().len(), 2);
        std::fs::write(&path, &whole[..whole.len() - 9]).unwrap();
        assert_eq!(read(&path).unwrap().len(), 1, "the cut last row is dropped");
        // Cut inside its last number it still parses, with elapsed_s "1." for "1.0".
        std::fs::write(&path, &whole[..whole.len() - 2]).unwrap();
        assert_eq!(read(&path).unwrap().len(), 1, "the cut last row is dropped");
        let inner = format!("{}\n1,2\n{}\n", header(), row.csv());
        for text in [String::new(), "step,x\n".to_string(), inner] {
            std::fs::write(&path, text).unwrap();
            assert!(read(&path).is_err());
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_resumed_log_drops_the_rows_past_its_checkpoint() {
        let dir = std::env::temp_dir().join(format!("vnplv-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("train.csv");
        let mut log = CsvLog::open(&path, None).unwrap();
        for step in [1000, 2000, 3000, 4000] {
            log.write(&row_at(step)).unwrap();
        }
        // Killed at 4000 with its checkpoint at 2000: resumed there, 3000 is sailed again.
        let mut log = CsvLog::open(&path, Some(2000)).unwrap();
        log.write(&row_at(3000)).unwrap();
        let steps: Vec<u64> = read(&path).unwrap().iter().map(|r| r.step).collect();
        assert_eq!(steps, [1000, 2000, 3000]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
