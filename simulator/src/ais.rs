//! Recorded traffic: AIS position reports replayed by linear interpolation, and the paper's
//! static scenario vessels.
//!
//! AIS CSV: a header line, then `mmsi,event_time,x,y[,…]` with `event_time` ISO 8601 UTC
//! (`2019-03-07T14:04:56.467Z`), `x` longitude and `y` latitude in degrees; further columns
//! (sog, cog) are ignored. Static CSV: a header, then `id,lon,lat,radius_deg`.
//!
//! A vessel whose reports lie farther apart than [`MAX_AIS_SPEED_MPS`] allows in the time
//! between them, by more than [`AIS_JITTER_M`], is refused, with the line: such a jump is a
//! position error (a GNSS glitch, two vessels under one MMSI), and replayed it would put a hull
//! across the harbour between two ticks. The allowance keeps the jitter of reports a fraction
//! of a second apart (several receivers) from reading as speed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use vnplv_interfaces::{LocalFrame, LonLat};

/// Why a traffic file was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TrafficFileError {
    /// The file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// A row is malformed.
    #[error("{path}:{line}: {reason}")]
    BadRow {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// No row lies on the map.
    #[error("{0}: no position lies within the map's box")]
    OutsideMap(PathBuf),
    /// The file holds no data row.
    #[error("{0}: no data rows")]
    Empty(PathBuf),
}

/// The fastest a vessel's reports may imply, m/s: about 58 knots, above any harbour craft's
/// speed (fast ferries sail 35–40 knots) and far below a position error's.
pub const MAX_AIS_SPEED_MPS: f64 = 30.0;

/// How far two reports may lie apart beyond what [`MAX_AIS_SPEED_MPS`] allows, metres: GNSS
/// and receiver jitter, which over a fraction of a second between reports is no speed at all.
pub const AIS_JITTER_M: f64 = 100.0;

/// One vessel's reports, in the local frame, ordered by time.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// MMSI.
    pub mmsi: u32,
    /// `(seconds from the file's first report, [x, y] metres)`, strictly increasing in time.
    pub points: Vec<(f64, [f32; 2])>,
}

impl Track {
    /// Seconds from the file's first report to this track's: before it the vessel is not on
    /// the water (the traffic keeps it out).
    pub fn first_seen(&self) -> f64 {
        self.points.first().map_or(f64::INFINITY, |p| p.0)
    }

    /// Position and velocity at `t` seconds (from the file's first report), interpolated.
    /// Past its last report the track is sailed backwards, then forwards again, so that a
    /// ferry keeps crossing: replayed in a loop instead, it jumped from its last position to
    /// its first, through whatever lay between (a mission lasts up to hours of ship time).
    /// Before its first report it waits there, still ([`Track::first_seen`]).
    pub fn at(&self, t: f64) -> ([f32; 2], [f32; 2]) {
        let (Some(first), Some(last)) = (self.points.first(), self.points.last()) else {
            return ([f32::NAN; 2], [0.0; 2]);
        };
        let span = last.0 - first.0;
        if self.points.len() < 2 || span <= 0.0 || t < first.0 {
            return (first.1, [0.0; 2]);
        }
        let phase = (t - first.0).rem_euclid(2.0 * span);
        let (t, sign) = if phase <= span {
            (first.0 + phase, 1.0)
        } else {
            (first.0 + 2.0 * span - phase, -1.0)
        };
        let i = self
            .points
            .partition_point(|p| p.0 <= t)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let u = ((t - a.0) / (b.0 - a.0)) as f32;
        let dt = (b.0 - a.0) as f32;
        (
            [
                a.1[0] + u * (b.1[0] - a.1[0]),
                a.1[1] + u * (b.1[1] - a.1[1]),
            ],
            [sign * (b.1[0] - a.1[0]) / dt, sign * (b.1[1] - a.1[1]) / dt],
        )
    }
}

/// Seconds since 1970 of an ISO 8601 time `YYYY-MM-DDTHH:MM:SS[.fff]`, in UTC (`Z` or no
/// suffix) or at an offset from it (`±HH:MM`, `±HHMM`, `±HH`).
pub fn parse_iso_time(s: &str) -> Option<f64> {
    let s = s.trim().trim_end_matches('Z');
    let (date, time) = s.split_once('T')?;
    // The time holds no sign but its offset's: exports write `+00:00` as often as `Z`.
    let (time, offset_s) = match time.find(['+', '-']) {
        Some(at) => (&time[..at], utc_offset_s(&time[at..])?),
        None => (time, 0),
    };
    let mut d = date.split('-').map(|p| p.parse::<i64>().ok());
    let (y, m, day) = (d.next()??, d.next()??, d.next()??);
    let mut t = time.split(':');
    let (hh, mm, ss) = (
        t.next()?.parse::<i64>().ok()?,
        t.next()?.parse::<i64>().ok()?,
        t.next()?.parse::<f64>().ok()?,
    );
    // A bounded year keeps the day arithmetic far from overflow; a day past its month's end
    // would silently become the next month's.
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let month_days = match m {
        2 if leap => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    };
    let valid = (1..=9999).contains(&y)
        && (1..=12).contains(&m)
        && (1..=month_days).contains(&day)
        && (0..24).contains(&hh)
        && (0..60).contains(&mm)
        && (0.0..61.0).contains(&ss);
    if !valid {
        return None;
    }
    // Days from the civil date (Howard Hinnant's algorithm).
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some((days * 86_400 + hh * 3_600 + mm * 60 - offset_s) as f64 + ss)
}

/// Seconds east of UTC of `±HH:MM`, `±HHMM` or `±HH`, within a day.
fn utc_offset_s(s: &str) -> Option<i64> {
    let sign = if s.starts_with('-') { -1 } else { 1 };
    let b = s.as_bytes().get(1..)?;
    let digit = |i: usize| {
        b.get(i)
            .filter(|c| c.is_ascii_digit())
            .map(|c| i64::from(c - b'0'))
    };
    let (hh, mm) = match b.len() {
        2 => (digit(0)? * 10 + digit(1)?, 0),
        4 => (digit(0)? * 10 + digit(1)?, digit(2)? * 10 + digit(3)?),
        5 if b[2] == b':' => (digit(0)? * 10 + digit(1)?, digit(3)? * 10 + digit(4)?),
        _ => return None,
    };
    (hh < 24 && mm < 60).then_some(sign * (hh * 3_600 + mm * 60))
}

fn read(path: &Path) -> Result<String, TrafficFileError> {
    std::fs::read_to_string(path).map_err(|e| TrafficFileError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Reads an AIS CSV into tracks in `frame`; only reports inside `bbox` (W, S, E, N) count.
pub fn read_ais(
    path: &Path,
    frame: &LocalFrame,
    bbox: [f64; 4],
) -> Result<Vec<Track>, TrafficFileError> {
    let text = read(path)?;
    let bad = |line: usize, reason: &str| TrafficFileError::BadRow {
        path: path.to_path_buf(),
        line,
        reason: reason.to_string(),
    };
    // Each report keeps its line, so that a jump can be named.
    let mut rows: BTreeMap<u32, Vec<(f64, [f32; 2], usize)>> = BTreeMap::new();
    let (mut any, mut inside) = (false, false);
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        any = true;
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 4 {
            return Err(bad(i + 1, "expected mmsi,event_time,x,y"));
        }
        let mmsi: u32 = f[0]
            .trim()
            .parse()
            .map_err(|_| bad(i + 1, "mmsi is not a number"))?;
        let t = parse_iso_time(f[1]).ok_or_else(|| bad(i + 1, "event_time is not ISO 8601"))?;
        let lon: f64 = f[2]
            .trim()
            .parse()
            .map_err(|_| bad(i + 1, "x (longitude) is not a number"))?;
        let lat: f64 = f[3]
            .trim()
            .parse()
            .map_err(|_| bad(i + 1, "y (latitude) is not a number"))?;
        // AIS says "not available" with longitude 181 and latitude 91: such a report is no
        // position, and a file of real tracks holds them.
        if lon == 181.0 || lat == 91.0 {
            continue;
        }
        if !(lon.is_finite() && lat.is_finite() && lon.abs() <= 180.0 && lat.abs() <= 90.0) {
            return Err(bad(i + 1, "position is not a lon/lat"));
        }
        if lon < bbox[0] || lon > bbox[2] || lat < bbox[1] || lat > bbox[3] {
            continue;
        }
        inside = true;
        let l = frame.to_local(LonLat { lon, lat });
        rows.entry(mmsi)
            .or_default()
            .push((t, [l.x as f32, l.y as f32], i + 1));
    }
    if !any {
        return Err(TrafficFileError::Empty(path.to_path_buf()));
    }
    if !inside {
        return Err(TrafficFileError::OutsideMap(path.to_path_buf()));
    }
    let t0 = rows
        .values()
        .flatten()
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min);
    let mut tracks = Vec::with_capacity(rows.len());
    for (mmsi, mut pts) in rows {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup_by(|b, a| b.0 <= a.0);
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let metres = f64::from(b.1[0] - a.1[0]).hypot(f64::from(b.1[1] - a.1[1]));
            let speed = metres / (b.0 - a.0);
            if metres > MAX_AIS_SPEED_MPS * (b.0 - a.0) + AIS_JITTER_M {
                return Err(bad(
                    b.2,
                    &format!(
                        "mmsi {mmsi} is {metres:.0} m from its report at line {} in {:.1} s \
                         ({speed:.0} m/s; no vessel here sails faster than \
                         {MAX_AIS_SPEED_MPS} m/s): a position error?",
                        a.2,
                        b.0 - a.0
                    ),
                ));
            }
        }
        tracks.push(Track {
            mmsi,
            points: pts.into_iter().map(|(t, p, _)| (t - t0, p)).collect(),
        });
    }
    Ok(tracks)
}

/// A vessel that does not move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticVessel {
    /// Metres in the frame.
    pub position: [f32; 2],
    /// Hull radius, metres.
    pub radius: f32,
}

/// Reads the paper's static-scenario CSV (`id,lon,lat,radius_deg`).
pub fn read_static(
    path: &Path,
    frame: &LocalFrame,
    bbox: [f64; 4],
    metres_per_degree: f32,
) -> Result<Vec<StaticVessel>, TrafficFileError> {
    let text = read(path)?;
    let bad = |line: usize, reason: &str| TrafficFileError::BadRow {
        path: path.to_path_buf(),
        line,
        reason: reason.to_string(),
    };
    let mut out = Vec::new();
    let mut any = false;
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        any = true;
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let [_, lon, lat, r] = f[..] else {
            return Err(bad(i + 1, "expected id,lon,lat,radius_deg"));
        };
        let num = |s: &str, what: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(i + 1, what))
        };
        let (lon, lat, r) = (
            num(lon, "lon is not a number")?,
            num(lat, "lat is not a number")?,
            num(r, "radius is not a number")?,
        );
        // Over a degree (111 km) is no vessel, and far over one is infinite in f32 metres.
        if !(r > 0.0 && r <= 1.0) {
            return Err(bad(i + 1, "radius must be above 0 and at most 1 degree"));
        }
        if lon < bbox[0] || lon > bbox[2] || lat < bbox[1] || lat > bbox[3] {
            continue;
        }
        let l = frame.to_local(LonLat { lon, lat });
        out.push(StaticVessel {
            position: [l.x as f32, l.y as f32],
            radius: r as f32 * metres_per_degree,
        });
    }
    if !any {
        return Err(TrafficFileError::Empty(path.to_path_buf()));
    }
    if out.is_empty() {
        return Err(TrafficFileError::OutsideMap(path.to_path_buf()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times() {
        assert_eq!(parse_iso_time("1970-01-01T00:00:00Z"), Some(0.0));
        let t = parse_iso_time("2019-03-07T14:04:56.467Z").unwrap();
        assert!((t - 1_551_967_496.467).abs() < 1e-3, "{t}");
        assert_eq!(parse_iso_time("2019-13-07T14:04:56Z"), None);
        assert_eq!(parse_iso_time("yesterday"), None);
    }

    #[test]
    fn a_time_at_an_offset_from_utc_is_read_not_refused() {
        // `2019-03-07T14:04:56+00:00` is ISO 8601 too, and was refused as not being it.
        let utc = parse_iso_time("2019-03-07T14:04:56Z");
        assert!(utc.is_some());
        for s in [
            "2019-03-07T14:04:56+00:00",
            "2019-03-07T14:04:56+0000",
            "2019-03-07T14:04:56",
        ] {
            assert_eq!(parse_iso_time(s), utc, "{s}");
        }
        assert_eq!(parse_iso_time("2019-03-07T10:04:56-04:00"), utc);
        assert_eq!(parse_iso_time("2019-03-07T15:34:56+01:30"), utc);
        assert_eq!(parse_iso_time("2019-03-07T16:04:56+02"), utc);
        for bad in [
            "2019-03-07T14:04:56+25:00",
            "2019-03-07T14:04:56+1",
            "2019-03-07T14:04:56+0a:00",
            "2019-03-07T14:04:56+013:0",
            "2019-03-07T14:04:56+01::30",
            "2019-03-07T14:04:56+",
        ] {
            assert_eq!(parse_iso_time(bad), None, "{bad}");
        }
    }

    #[test]
    fn impossible_dates_are_refused_not_rolled_over_or_overflowed() {
        // 31 February became 3 March, and a 17-digit year overflowed the day arithmetic.
        assert_eq!(parse_iso_time("2019-02-31T00:00:00Z"), None);
        assert_eq!(parse_iso_time("2019-02-29T00:00:00Z"), None);
        assert!(parse_iso_time("2020-02-29T00:00:00Z").is_some());
        assert_eq!(parse_iso_time("2019-04-31T00:00:00Z"), None);
        assert_eq!(parse_iso_time("99999999999999999-03-07T14:09:32Z"), None);
        assert_eq!(parse_iso_time("-9223372036854775808-03-07T14:09:32Z"), None);
    }

    #[test]
    fn a_static_vessel_wider_than_a_degree_is_refused() {
        // radius_deg 1e40 is infinite in f32 metres and the vessel silently vanished.
        let dir = std::env::temp_dir().join(format!("vnplv-static-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let frame = LocalFrame::new(LonLat {
            lon: -63.59,
            lat: 44.655,
        })
        .unwrap();
        let bbox = [-63.7, 44.5, -63.4, 44.8];
        for r in ["1e40", "2", "0", "-1"] {
            let f = dir.join("static.csv");
            std::fs::write(&f, format!("id,lon,lat,radius_deg\n1,-63.59,44.655,{r}\n")).unwrap();
            let e = read_static(&f, &frame, bbox, 78_000.0).unwrap_err();
            assert!(e.to_string().contains("at most 1 degree"), "{r}: {e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// 100 m east in 10 s, then 50 m north in 10 s.
    fn l_track() -> Track {
        Track {
            mmsi: 1,
            points: vec![
                (0.0, [0.0, 0.0]),
                (10.0, [100.0, 0.0]),
                (20.0, [100.0, 50.0]),
            ],
        }
    }

    #[test]
    fn tracks_interpolate() {
        let tr = l_track();
        let (p, v) = tr.at(5.0);
        assert_eq!(p, [50.0, 0.0]);
        assert_eq!(v, [10.0, 0.0]);
        let (p, v) = tr.at(15.0);
        assert_eq!(p, [100.0, 25.0]);
        assert_eq!(v, [0.0, 5.0]);
    }

    #[test]
    fn a_replayed_track_turns_back_at_its_end_instead_of_jumping_to_its_start() {
        let tr = l_track();
        // Two seconds past the end it is two seconds back along its last leg, heading back.
        let (p, v) = tr.at(22.0);
        assert_eq!(p, [100.0, 40.0]);
        assert_eq!(v, [0.0, -5.0]);
        assert_eq!(tr.at(35.0), ([50.0, 0.0], [-10.0, 0.0]));
        // Back at its start it sails forwards again.
        assert_eq!(tr.at(45.0), tr.at(5.0));
        // A track first reported later waits at its first report, not on its mirror image.
        let late = Track {
            mmsi: 2,
            points: tr.points.iter().map(|&(t, p)| (t + 100.0, p)).collect(),
        };
        assert_eq!(late.first_seen(), 100.0);
        assert_eq!(late.at(50.0), ([0.0, 0.0], [0.0, 0.0]));
        assert_eq!(late.at(105.0), tr.at(5.0));
        // However long it is replayed, it never moves faster than its fastest leg.
        let mut last = tr.at(0.0).0;
        for k in 1..=2_000 {
            let p = tr.at(f64::from(k) * 0.1).0;
            assert!(
                (p[0] - last[0]).hypot(p[1] - last[1]) <= 1.0 + 1e-3,
                "at {k}"
            );
            last = p;
        }
    }
}
