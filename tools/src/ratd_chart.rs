//! `vnplv chart`: a grouped bar chart of RATD per distance bin from `vnplv eval --json` reports.
//!
//! One group of bars per bin, labelled with the bin (0.01° … 0.32°, left to right), one bar
//! per report in the order given, coloured from a fixed palette and named in the legend (by
//! the report's file name, or by `--names`), each bar with its value on top; the y axis is
//! RATD in percent with a grey line every 10 %. The title gives the seed and missions a bin
//! when every report shares them.

use std::path::{Path, PathBuf};

use tiny_skia::{Color, Pixmap};
use vnplv_plot::axes::{Axes, fill};
use vnplv_plot::legend::legend;
use vnplv_plot::nice_ticks::Ticks;
use vnplv_plot::text::{Anchor, FontSize, draw_text};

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
    /// `--names` does not name each report once.
    #[error("--names gives {names} names for {reports} reports")]
    Names {
        /// Names given.
        names: usize,
        /// Reports given.
        reports: usize,
    },
    /// Two reports have different distance bins: their bars would stand under one label.
    #[error("{path}: its distance bins {bins:?} differ from the first report's {first:?}")]
    Bins {
        /// The report that differs.
        path: PathBuf,
        /// Its bins, degrees.
        bins: Vec<f64>,
        /// The first report's.
        first: Vec<f64>,
    },
    /// The picture failed.
    #[error(transparent)]
    Picture(#[from] PictureError),
}

/// What a chart shows of one `vnplv eval --json` report.
#[derive(Debug, Clone, PartialEq)]
pub struct RatdReport {
    /// Its name in the legend: the file's name less `.json`.
    pub name: String,
    /// The distance bins, degrees.
    pub bin_deg: Vec<f64>,
    /// RATD per bin, percent; `None` for a bin without missions.
    pub ratd: Vec<Option<f64>>,
    /// The report's seed.
    pub seed: Option<u64>,
    /// The most missions any bin sailed.
    pub missions_per_bin: Option<u64>,
}

/// Reads the RATD of one `vnplv eval --json` report.
pub fn read_report(path: &Path) -> Result<RatdReport, ChartError> {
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
    let bin_deg = bins
        .iter()
        .map(|b| b.get("bin_deg").and_then(serde_json::Value::as_f64))
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| bad("a bin of ratd_by_bin has no bin_deg".into()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .map(|n| n.strip_suffix(".json").unwrap_or(&n).to_string())
        .unwrap_or_default();
    let ratd: Vec<Option<f64>> = bins
        .iter()
        .map(|b| b.get("ratd").and_then(serde_json::Value::as_f64))
        .collect();
    if let Some((k, v)) = ratd
        .iter()
        .enumerate()
        .find_map(|(k, v)| v.filter(|v| !(0.0..=100.0).contains(v)).map(|v| (k, v)))
    {
        return Err(bad(format!(
            "bin {}'s ratd {v} is not a percentage",
            bin_deg[k]
        )));
    }
    Ok(RatdReport {
        name,
        bin_deg,
        ratd,
        seed: v.get("seed").and_then(serde_json::Value::as_u64),
        missions_per_bin: bins
            .iter()
            .filter_map(|b| b.get("missions").and_then(serde_json::Value::as_u64))
            .max(),
    })
}

/// Reads the reports at `paths`, named by `names` if any are given, and checks that they can
/// share one chart.
pub fn read_reports(paths: &[PathBuf], names: &[String]) -> Result<Vec<RatdReport>, ChartError> {
    if paths.is_empty() || paths.len() > PALETTE.len() {
        return Err(ChartError::Count);
    }
    if !names.is_empty() && names.len() != paths.len() {
        return Err(ChartError::Names {
            names: names.len(),
            reports: paths.len(),
        });
    }
    let mut reports = paths
        .iter()
        .map(|p| read_report(p))
        .collect::<Result<Vec<_>, _>>()?;
    for (r, n) in reports.iter_mut().zip(names) {
        r.name.clone_from(n);
    }
    if let Some((first, rest)) = reports.split_first() {
        for (r, path) in rest.iter().zip(&paths[1..]) {
            if r.bin_deg != first.bin_deg {
                return Err(ChartError::Bins {
                    path: path.clone(),
                    bins: r.bin_deg.clone(),
                    first: first.bin_deg.clone(),
                });
            }
        }
    }
    Ok(reports)
}

const INK: [u8; 3] = [60, 60, 60];

/// Draws the reports' RATD into `png`.
pub fn draw(reports: &[RatdReport], png: &Path) -> Result<(), ChartError> {
    let Some(first) = reports.first().filter(|_| reports.len() <= PALETTE.len()) else {
        return Err(ChartError::Count);
    };
    let (w, h) = (900u32, 400u32);
    let mut pm = Pixmap::new(w, h).ok_or(PictureError::Size(w, h))?;
    pm.fill(Color::WHITE);
    // Above the plot: the title, the legend, then room for a full bar's value.
    let area = [50.0f32, 66.0, w as f32 - 20.0, h as f32 - 40.0];
    let [l, _, r, b] = area;
    let groups = Ticks::covering(0.0, first.bin_deg.len().max(1) as f64, 2);
    let percent = Ticks::covering(0.0, 100.0, 10);
    let axes = Axes::new(area, &groups, &percent);
    let same = |f: fn(&RatdReport) -> Option<u64>| {
        f(first).filter(|v| reports.iter().all(|r| f(r) == Some(*v)))
    };
    let title = match (same(|r| r.seed), same(|r| r.missions_per_bin)) {
        (Some(seed), Some(n)) => {
            format!("RATD (% of missions arrived) by distance bin: {n} missions a bin, seed {seed}")
        }
        _ => "RATD (% of missions arrived) by distance bin".to_string(),
    };
    axes.draw(&mut pm, "", None, None);
    draw_text(&mut pm, &title, l, 14.0, Anchor::Left, FontSize::Title, INK);
    let items: Vec<(&str, [u8; 3])> = reports
        .iter()
        .map(|r| r.name.as_str())
        .zip(PALETTE)
        .collect();
    legend(&mut pm, &items, l, 36.0);
    let group = (r - l) / first.bin_deg.len().max(1) as f32;
    let bar = group * 0.8 / reports.len() as f32;
    for (bin, deg) in first.bin_deg.iter().enumerate() {
        let centre = l + group * (bin as f32 + 0.5);
        let label = format!("{deg}°");
        draw_text(
            &mut pm,
            &label,
            centre,
            b + 12.0,
            Anchor::Centre,
            FontSize::Label,
            INK,
        );
    }
    for (k, report) in reports.iter().enumerate() {
        for (bin, ratd) in report.ratd.iter().enumerate() {
            let Some(v) = ratd else { continue };
            let x = l + group * bin as f32 + group * 0.1 + bar * k as f32;
            let (_, top) = axes.to_px(0.0, *v);
            fill(&mut pm, x, top, bar * 0.9, (b - top).max(1.0), PALETTE[k]);
            let value = format!("{v:.0}");
            let y = top - FontSize::Label.height() * 0.6;
            draw_text(
                &mut pm,
                &value,
                x + bar * 0.45,
                y,
                Anchor::Centre,
                FontSize::Label,
                INK,
            );
        }
    }
    crate::picture::save_png(&pm, png).map_err(ChartError::Picture)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(dir: &Path, name: &str, bins: &[(f64, Option<f64>)]) -> PathBuf {
        let bins: Vec<serde_json::Value> = bins
            .iter()
            .map(|(deg, ratd)| serde_json::json!({"bin_deg": deg, "missions": 10, "ratd": ratd}))
            .collect();
        let path = dir.join(format!("{name}.json"));
        let json = serde_json::json!({"seed": 3, "ratd_by_bin": bins});
        std::fs::write(&path, json.to_string()).unwrap();
        path
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vnplv-chart-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn reports_are_named_by_their_files_or_by_names_and_must_share_their_bins() {
        let dir = scratch("names");
        let a = report(&dir, "greedy", &[(0.01, Some(50.0)), (0.02, None)]);
        let b = report(&dir, "vnplv", &[(0.01, Some(90.0)), (0.02, Some(80.0))]);
        let odd = report(&dir, "odd", &[(0.01, Some(90.0)), (0.04, Some(80.0))]);
        let r = read_reports(&[a.clone(), b.clone()], &[]).unwrap();
        assert_eq!(r[0].name, "greedy");
        assert_eq!(r[1].ratd, [Some(90.0), Some(80.0)]);
        assert_eq!((r[0].seed, r[0].missions_per_bin), (Some(3), Some(10)));
        let named = read_reports(&[a.clone(), b.clone()], &["G".into(), "V".into()]).unwrap();
        assert_eq!([&named[0].name, &named[1].name], ["G", "V"]);
        assert!(matches!(
            read_reports(&[a.clone(), b], &["G".into()]),
            Err(ChartError::Names {
                names: 1,
                reports: 2
            })
        ));
        let over = report(&dir, "over", &[(0.01, Some(250.0)), (0.02, Some(80.0))]);
        let e = read_reports(&[over], &[]).unwrap_err().to_string();
        assert!(e.contains("0.01's ratd 250 is not a percentage"), "{e}");
        // Bars of 0.04° stood under the first report's 0.02° label.
        assert!(matches!(
            read_reports(&[a, odd], &[]),
            Err(ChartError::Bins { .. })
        ));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn the_chart_names_its_bins_and_reports_and_stands_each_bar_at_its_value() {
        let dir = scratch("draw");
        let bins = [(0.01, Some(100.0)), (0.02, Some(50.0)), (0.04, None)];
        let path = report(&dir, "only", &bins);
        let reports = read_reports(&[path], &[]).unwrap();
        let png = dir.join("chart.png");
        draw(&reports, &png).unwrap();
        let pm = Pixmap::load_png(&png).unwrap();
        let is = |x: u32, y: u32, c: [u8; 3]| {
            pm.pixel(x, y)
                .is_some_and(|p| [p.red(), p.green(), p.blue()] == c)
        };
        // The bars of 100 % and 50 %: the second half as tall as the first.
        let column = |x: u32| (0..pm.height()).filter(|&y| is(x, y, PALETTE[0])).count();
        let group = (900.0 - 20.0 - 50.0) / 3.0;
        let (full, half) = (
            column((50.0 + group * 0.3) as u32),
            column((50.0 + group * 1.3) as u32),
        );
        assert!(full > 200 && half.abs_diff(full / 2) <= 2, "{full} {half}");
        assert_eq!(
            column((50.0 + group * 2.3) as u32),
            0,
            "an empty bin has no bar"
        );
        // Text in the title row, the legend's row and under each group.
        let ink = |ys: std::ops::Range<u32>, xs: std::ops::Range<u32>| {
            ys.clone().any(|y| {
                xs.clone().any(|x| {
                    pm.pixel(x, y)
                        .is_some_and(|p| p.red() < 80 && p.blue() < 80)
                })
            })
        };
        assert!(ink(5..25, 50..400), "title");
        assert!(ink(28..44, 60..120), "legend");
        for g in 0..3 {
            let x = (50.0 + group * (g as f32 + 0.5)) as u32;
            assert!(ink(365..375, x - 20..x + 20), "bin {g}");
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}
