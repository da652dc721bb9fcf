//! `vnplv route`: one route query on a map folder, in lon/lat, as the controller would make it.

use std::path::{Path, PathBuf};

use serde::Serialize;
use vnplv_interfaces::{
    FrameError, Local, LocalFrame, LonLat, RouteBuffers, RouteError, RoutePlanner, RouteSetupError,
    WaypointDecodeError, WaypointTable,
};

use crate::map_file_io::{MapFile, MapOpenError};
use crate::picture::{Canvas, PictureError};

/// Path points the tool's buffers hold; Halifax's longest path has a few hundred.
pub const CAPACITY: usize = 4096;

/// Why a route query could not be answered.
#[derive(Debug, thiserror::Error)]
pub enum RouteQueryError {
    /// The map could not be read.
    #[error(transparent)]
    Map(#[from] MapOpenError),
    /// `waypoints.bin` could not be read.
    #[error("{path}: {err} (run vnplv plan first)")]
    TableIo {
        /// The file.
        path: PathBuf,
        /// What failed.
        err: std::io::Error,
    },
    /// `waypoints.bin` is not valid.
    #[error("{path}: {err}")]
    TableDecode {
        /// The file.
        path: PathBuf,
        /// Why.
        err: WaypointDecodeError,
    },
    /// The table belongs to another map.
    #[error(transparent)]
    Setup(#[from] RouteSetupError),
    /// No route.
    #[error("no route")]
    Route(#[from] RouteError),
    /// A point has no place in the frame.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The picture could not be drawn.
    #[error(transparent)]
    Picture(#[from] PictureError),
}

/// What `vnplv route --json` prints.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RouteReport {
    /// Waypoints, `[lon, lat]`, origin first.
    pub waypoints: Vec<[f64; 2]>,
    /// Length of the simplified route, metres.
    pub length_m: f64,
    /// The same, in degrees (sum of the segments' lengths in lon/lat, as the paper measures).
    pub length_deg: f64,
    /// Length of the unsimplified planner path, metres.
    pub path_length_m: f64,
    /// Points of the unsimplified path.
    pub path_points: usize,
    /// Query time, microseconds.
    pub query_us: f64,
}

/// Answers one query on the map folder `dir`; draws it into `png` if given.
pub fn route(
    dir: &Path,
    from: LonLat,
    to: LonLat,
    png: Option<&Path>,
) -> Result<RouteReport, RouteQueryError> {
    let map = MapFile::open(dir)?;
    let grid = map.grid()?;
    let frame = map.frame()?;
    let table_path = map.path.with_file_name("waypoints.bin");
    let bytes = std::fs::read(&table_path).map_err(|err| RouteQueryError::TableIo {
        path: table_path.clone(),
        err,
    })?;
    let table = WaypointTable::from_bytes(&bytes).map_err(|err| RouteQueryError::TableDecode {
        path: table_path.clone(),
        err,
    })?;
    let planner = RoutePlanner::new(table, grid)?;
    let mut buf = Box::new(RouteBuffers::<CAPACITY>::new());
    let (a, b) = (metres(&frame, from), metres(&frame, to));
    let t0 = std::time::Instant::now();
    let summary = planner.route(a, b, &mut buf)?;
    let query_us = t0.elapsed().as_secs_f64() * 1e6;
    let waypoints = buf
        .waypoints()
        .iter()
        .map(|p| {
            frame
                .to_geo(Local {
                    x: f64::from(p[0]),
                    y: f64::from(p[1]),
                })
                .map(|g| [g.lon, g.lat])
        })
        .collect::<Result<Vec<_>, _>>()?;
    let length_deg = waypoints
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    if let Some(png) = png {
        let mut canvas = Canvas::for_map(&grid, Some(&map.path.with_file_name("map.png")))?;
        canvas.line(buf.path(), [90, 90, 90, 200], 1.5);
        canvas.line(buf.waypoints(), [200, 30, 30, 255], 2.5);
        for p in buf.waypoints() {
            canvas.dot(*p, 3.5, [200, 30, 30, 255]);
        }
        canvas.dot(a, 6.0, [20, 140, 40, 255]);
        canvas.dot(b, 6.0, [20, 20, 20, 255]);
        canvas.save(png)?;
    }
    Ok(RouteReport {
        waypoints,
        length_m: f64::from(summary.length_m),
        length_deg,
        path_length_m: f64::from(summary.path_length_m),
        path_points: buf.path().len(),
        query_us,
    })
}

fn metres(frame: &LocalFrame, p: LonLat) -> [f32; 2] {
    let l = frame.to_local(p);
    [l.x as f32, l.y as f32]
}
