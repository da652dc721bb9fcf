//! `vnplv map build`: a coastline to `map.bin`, `land.geojson`, `map.png` and `map.json`.
//!
//! Land is clipped to the box (plus a margin, so that the buffer of land just outside the box
//! still reaches in), projected to the map's local frame, buffered by the safety margin in
//! metres with geo's `Buffer`, clipped to the grid and rasterised: a cell is land when any part
//! of it is buffered land. The buffered polygons are written too: the simulator builds its
//! colliders from them, so "hit land" in physics and "land" in the raster come from the same
//! shapes, and a straight segment the raster calls water never touches them.
//!
//! `land.geojson` is a FeatureCollection of Polygons in WGS84 lon/lat (7 decimals), each
//! feature with the properties `kind` (`"land+buffer"`), `buffer_m` and `map_checksum`: the
//! checksum field of the `map.bin` written beside it, as `"0x%08x"`, and the map's box as its
//! `coverage` (see [`crate::coastline`]). The collection carries `map_checksum` too, and
//! `land_checksum`: the CRC-32 of its rings as loading reads them
//! (`vnplv_simulator::scene::land_checksum`), as `"0x%08x"`. Loading a map folder refuses a
//! layer whose `map_checksum` is another map's, or that names none, whose `land_checksum` is
//! missing or not its polygons', or whose vertices are not lon/lat.
//!
//! A box that reaches past the coverage a coastline file declares is refused: with no data
//! there, its land would be charted as water and planned across.

use std::path::{Path, PathBuf};

use geo::{BooleanOps, Buffer, Coord, MapCoords, MultiPolygon, Polygon, Rect, unary_union};
use serde::Serialize;
use vnplv_interfaces::{
    FrameError, LandGrid, Local, LocalFrame, LonLat, MapDecodeError, MapEncodeError, MapHeader,
};

use crate::atomic_file::StagedFiles;
use crate::bbox::BBox;
use crate::coastline::{CoastlineError, geojson_text, read_land};
use crate::picture::{PictureError, map_picture};
use crate::raster::{BitGrid, GridSpec};

/// What `map build` needs.
#[derive(Debug, Clone)]
pub struct BuildOptions {
    /// The land layer (GeoJSON or Shapefile).
    pub coastline: PathBuf,
    /// The map's box.
    pub bbox: BBox,
    /// Safety buffer around land, metres.
    pub buffer_m: f64,
    /// Cell side, metres.
    pub cell_m: f64,
    /// The output folder.
    pub out: PathBuf,
}

/// Why a map could not be built.
#[derive(Debug, thiserror::Error)]
pub enum MapBuildError {
    /// The land layer could not be read or written.
    #[error(transparent)]
    Coastline(#[from] CoastlineError),
    /// The box and the land layer do not overlap.
    #[error("box {bbox} lies outside the coastline data (which spans {extent})")]
    OutsideData {
        /// The requested box.
        bbox: BBox,
        /// What the data covers.
        extent: BBox,
    },
    /// The box reaches past what the land layer says it covers: land there is unknown, and
    /// would be charted as water.
    #[error(
        "box {bbox} reaches beyond the coastline data, which cover {coverage}: land there is unknown and would be charted as water (import a box that holds it)"
    )]
    BeyondData {
        /// The requested box.
        bbox: BBox,
        /// What the data cover.
        coverage: BBox,
    },
    /// Every cell is land.
    #[error("box {0} has no navigable water once land is buffered")]
    NoWater(BBox),
    /// A numeric option is out of range.
    #[error("{0}")]
    BadOption(&'static str),
    /// The grid would be too large.
    #[error("a {width} x {height} grid is too large (at most 32768 cells a side)")]
    TooLarge {
        /// Columns.
        width: u64,
        /// Rows.
        height: u64,
    },
    /// A coordinate could not be converted.
    #[error("local frame")]
    Frame(#[from] FrameError),
    /// The header could not be encoded.
    #[error(transparent)]
    Encode(#[from] MapEncodeError),
    /// The map written does not read back (a bug of the encoder).
    #[error("the map built does not read back: {0}")]
    ReadBack(#[from] MapDecodeError),
    /// The picture could not be made.
    #[error(transparent)]
    Picture(#[from] PictureError),
    /// An output file could not be written.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        err: std::io::Error,
    },
}

/// `map.json`: what a map is, in numbers.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MapSummary {
    /// File format of `map.bin`.
    pub format: String,
    /// The box, `[west, south, east, north]` degrees.
    pub bbox: [f64; 4],
    /// Where the local frame is tangent, `[lon, lat]`.
    pub reference: [f64; 2],
    /// Grid south-west corner, metres in the local frame.
    pub origin_m: [f64; 2],
    /// Cell side, metres.
    pub cell_m: f64,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Safety buffer around land, metres.
    pub buffer_m: f64,
    /// Cells whose centre is on land before buffering.
    pub land_cells: u64,
    /// Cells the buffer adds.
    pub buffer_cells: u64,
    /// Navigable cells.
    pub water_cells: u64,
    /// Navigable share of the grid.
    pub water_fraction: f64,
    /// Buffered land polygons in `land.geojson`.
    pub land_polygons: usize,
    /// The coastline file's name.
    pub coastline: String,
}

/// Builds the map folder; returns its summary (also written as `map.json`).
pub fn build(
    opts: &BuildOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<MapSummary, MapBuildError> {
    if !(opts.cell_m.is_finite() && opts.cell_m >= 1.0) {
        return Err(MapBuildError::BadOption(
            "--cell-m must be at least 1 metre",
        ));
    }
    if !(opts.buffer_m.is_finite() && opts.buffer_m >= 0.0 && opts.buffer_m <= 5_000.0) {
        return Err(MapBuildError::BadOption(
            "--buffer-m must be within 0..5000 metres",
        ));
    }
    let written_over = |name: &str| {
        let (a, b) = (
            opts.out.join(name).canonicalize(),
            opts.coastline.canonicalize(),
        );
        matches!((a, b), (Ok(a), Ok(b)) if a == b)
    };
    if ["land.geojson", "map.json", "map.png", "map.bin"]
        .into_iter()
        .any(written_over)
    {
        return Err(MapBuildError::BadOption(
            "--coastline is a file --out would replace; give another --out",
        ));
    }
    if opts.out.exists() && !opts.out.is_dir() {
        return Err(MapBuildError::Io {
            path: opts.out.clone(),
            err: std::io::Error::new(std::io::ErrorKind::AlreadyExists, "not a folder"),
        });
    }
    progress("reading coastline");
    let layer = read_land(&opts.coastline)?;
    let bbox = opts.bbox;
    match (layer.coverage, layer.extent) {
        (Some(extent), _) | (None, Some(extent)) if !extent.intersects(bbox) => {
            return Err(MapBuildError::OutsideData { bbox, extent });
        }
        (Some(coverage), _) if !coverage.holds(bbox) => {
            return Err(MapBuildError::BeyondData { bbox, coverage });
        }
        (Some(_), _) => {}
        (None, Some(extent)) if !extent.holds(bbox) => progress(&format!(
            "note: the land layer does not say what it covers; past its land ({extent}) all is charted as water"
        )),
        (None, _) => {}
    }
    let frame = LocalFrame::new(bbox.centre())?;
    let spec = grid_spec(&frame, bbox, opts.cell_m)?;

    // Land this far outside the grid can still buffer into it. The grid, not the box: the
    // grid is the metre rectangle around the box, and its corners lie past the box by more
    // than this pad once the box is wider than Halifax's (0.065° at 2° a side), where land
    // clipped to the box alone was charted as water.
    let reach = land_reach(&frame, &spec, bbox, opts.buffer_m)?;
    if let Some(coverage) = layer.coverage.filter(|c| !c.holds(reach)) {
        let margin = margin_of(bbox, reach);
        progress(&format!(
            "note: the land layer covers {coverage}, not {margin:.4}° around the box: land just outside it, which the buffer would reach into the edge cells, is unknown (import with a --margin-deg of {margin:.4} or more)"
        ));
    }
    progress("clipping and projecting land");
    let clip = reach.to_polygon();
    let clipped: Vec<Polygon<f64>> = layer
        .polygons
        .iter()
        .flat_map(|p| p.intersection(&clip).0)
        .collect();
    let land_geo = unary_union(&clipped);
    let land_m = land_geo.map_coords(|c| {
        let l = frame.to_local(LonLat { lon: c.x, lat: c.y });
        Coord { x: l.x, y: l.y }
    });

    progress("buffering land");
    let grid_rect = Rect::new(
        Coord {
            x: spec.origin[0],
            y: spec.origin[1],
        },
        Coord {
            x: spec.origin[0] + f64::from(spec.width) * spec.cell_m,
            y: spec.origin[1] + f64::from(spec.height) * spec.cell_m,
        },
    )
    .to_polygon();
    let buffered = if opts.buffer_m > 0.0 {
        land_m.buffer(opts.buffer_m)
    } else {
        land_m.clone()
    };
    let buffered = buffered.intersection(&grid_rect);

    progress("rasterising");
    let mut land_bits = BitGrid::new(spec);
    let mut buffered_bits = BitGrid::new(spec);
    land_m.0.iter().for_each(|p| land_bits.fill_polygon(p));
    for p in &buffered.0 {
        buffered_bits.fill_polygon(p);
        buffered_bits.stroke_polygon(p);
    }
    // Thin slivers of land can fall between cell centres the buffer covers; land is always
    // inside its own buffer.
    for (b, l) in buffered_bits.bits.iter_mut().zip(&land_bits.bits) {
        *b |= l;
    }
    let cells = u64::from(spec.width) * u64::from(spec.height);
    let land_cells = land_bits.count();
    let blocked = buffered_bits.count();
    if blocked >= cells {
        return Err(MapBuildError::NoWater(bbox));
    }

    progress("writing outputs");
    std::fs::create_dir_all(&opts.out).map_err(|err| MapBuildError::Io {
        path: opts.out.clone(),
        err,
    })?;
    let header = MapHeader {
        reference: frame.reference(),
        bbox: bbox.to_array(),
        origin: [spec.origin[0] as f32, spec.origin[1] as f32],
        cell_m: spec.cell_m as f32,
        width: spec.width,
        height: spec.height,
    };
    let mut bytes = header.encode(&buffered_bits.bits)?.to_vec();
    bytes.extend_from_slice(&buffered_bits.bits);
    // land.geojson names the map's checksum field, so that the pair is checked on load.
    let checksum = LandGrid::from_bytes(&bytes)?.checksum();
    // The four files are staged and renamed in at the end, map.bin last: a build that fails
    // before then leaves the folder's old map whole, and one whose rename fails part way
    // leaves a land.geojson that names another map.bin, which loading refuses.
    let mut files = StagedFiles::default();

    let buffered_geo = to_lon_lat(&frame, &buffered)?;
    let mut props = geojson::JsonObject::new();
    props.insert("kind".into(), "land+buffer".into());
    props.insert("buffer_m".into(), opts.buffer_m.into());
    let named = format!("{checksum:#010x}");
    props.insert("map_checksum".into(), named.clone().into());
    // On the collection too: a layer of open water has no feature to carry it, and was
    // accepted beside any map.bin.
    let mut members = geojson::JsonObject::new();
    members.insert("map_checksum".into(), named.into());
    // And a checksum of the polygons as loading reads them back, so that a layer edited
    // after (polygons cut out, its map_checksum kept) is refused too.
    let unsealed = geojson_text(&buffered_geo, props.clone(), bbox, members.clone());
    let sealed =
        vnplv_simulator::scene::land_checksum(&unsealed).map_err(|reason| MapBuildError::Io {
            path: opts.out.join("land.geojson"),
            err: std::io::Error::new(std::io::ErrorKind::InvalidData, reason),
        })?;
    members.insert("land_checksum".into(), format!("{sealed:#010x}").into());
    let land = geojson_text(&buffered_geo, props, bbox, members);
    stage(&mut files, &opts.out.join("land.geojson"), land.as_bytes())?;
    let picture = map_picture(&land_bits, &buffered_bits)?;
    let png = picture.encode_png().map_err(|e| PictureError::Write {
        path: opts.out.join("map.png"),
        reason: e.to_string(),
    })?;
    stage(&mut files, &opts.out.join("map.png"), &png)?;

    let summary = MapSummary {
        format: "vnplv map.bin v1".into(),
        bbox: bbox.to_array(),
        reference: [frame.reference().lon, frame.reference().lat],
        origin_m: spec.origin,
        cell_m: spec.cell_m,
        width: spec.width,
        height: spec.height,
        buffer_m: opts.buffer_m,
        land_cells,
        buffer_cells: blocked - land_cells,
        water_cells: cells - blocked,
        water_fraction: (cells - blocked) as f64 / cells as f64,
        land_polygons: buffered.0.len(),
        coastline: file_name(&opts.coastline),
    };
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    stage(&mut files, &opts.out.join("map.json"), json.as_bytes())?;
    stage(&mut files, &opts.out.join("map.bin"), &bytes)?;
    files.commit().map_err(|e| MapBuildError::Io {
        path: e.path,
        err: e.source,
    })?;
    Ok(summary)
}

/// The grid: the metre rectangle enclosing the box's projection, in whole cells.
pub fn grid_spec(frame: &LocalFrame, bbox: BBox, cell_m: f64) -> Result<GridSpec, MapBuildError> {
    const SAMPLES: usize = 64;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for i in 0..=SAMPLES {
        let t = i as f64 / SAMPLES as f64;
        let lon = bbox.west + t * (bbox.east - bbox.west);
        let lat = bbox.south + t * (bbox.north - bbox.south);
        for p in [
            LonLat {
                lon,
                lat: bbox.south,
            },
            LonLat {
                lon,
                lat: bbox.north,
            },
            LonLat {
                lon: bbox.west,
                lat,
            },
            LonLat {
                lon: bbox.east,
                lat,
            },
        ] {
            let l = frame.to_local(p);
            lo = [lo[0].min(l.x), lo[1].min(l.y)];
            hi = [hi[0].max(l.x), hi[1].max(l.y)];
        }
    }
    let width = ((hi[0] - lo[0]) / cell_m).ceil() as u64;
    let height = ((hi[1] - lo[1]) / cell_m).ceil() as u64;
    if width == 0 || height == 0 || width > 32_768 || height > 32_768 {
        return Err(MapBuildError::TooLarge { width, height });
    }
    Ok(GridSpec {
        origin: lo,
        cell_m,
        width: width as u32,
        height: height as u32,
    })
}

/// `map build`'s safety buffer around land when none is given, metres (the paper's).
pub const DEFAULT_BUFFER_M: f64 = 50.0;
/// `map build`'s raster cell side when none is given, metres.
pub const DEFAULT_CELL_M: f64 = 20.0;

/// The box of the land that can reach a map of `bbox` on grid `spec`: the grid's lon/lat
/// extent, padded by the buffer, four cells and 0.002°.
pub fn land_reach(
    frame: &LocalFrame,
    spec: &GridSpec,
    bbox: BBox,
    buffer_m: f64,
) -> Result<BBox, FrameError> {
    let metres_per_deg = 111_000.0 * bbox.centre().lat.to_radians().cos();
    let pad = (buffer_m + 4.0 * spec.cell_m) / metres_per_deg + 0.002;
    Ok(grid_extent(frame, spec)?.padded(pad))
}

/// How far `outer` reaches past `inner` on its widest side, degrees.
pub fn margin_of(inner: BBox, outer: BBox) -> f64 {
    [
        inner.west - outer.west,
        inner.south - outer.south,
        outer.east - inner.east,
        outer.north - inner.north,
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// The `--margin-deg` a coastline import needs for `map build` of `bbox` with `buffer_m` and
/// `cell_m` to know all the land that reaches its grid.
pub fn import_margin_deg(bbox: BBox, buffer_m: f64, cell_m: f64) -> Result<f64, MapBuildError> {
    let frame = LocalFrame::new(bbox.centre())?;
    let spec = grid_spec(&frame, bbox, cell_m)?;
    Ok(margin_of(bbox, land_reach(&frame, &spec, bbox, buffer_m)?))
}

/// The lon/lat box of the grid's rectangle, from points along its edges (a meridian bows
/// across the rectangle, so its corners alone are not enough).
pub fn grid_extent(frame: &LocalFrame, spec: &GridSpec) -> Result<BBox, FrameError> {
    const SAMPLES: u32 = 64;
    let (w, h) = (
        f64::from(spec.width) * spec.cell_m,
        f64::from(spec.height) * spec.cell_m,
    );
    let [x0, y0] = spec.origin;
    let mut b = BBox {
        west: f64::INFINITY,
        south: f64::INFINITY,
        east: f64::NEG_INFINITY,
        north: f64::NEG_INFINITY,
    };
    for i in 0..=SAMPLES {
        let t = f64::from(i) / f64::from(SAMPLES);
        for (x, y) in [(t * w, 0.0), (t * w, h), (0.0, t * h), (w, t * h)] {
            let g = frame.to_geo(Local {
                x: x0 + x,
                y: y0 + y,
            })?;
            b = BBox {
                west: b.west.min(g.lon),
                south: b.south.min(g.lat),
                east: b.east.max(g.lon),
                north: b.north.max(g.lat),
            };
        }
    }
    Ok(b)
}

/// Metres back to lon/lat.
pub fn to_lon_lat(
    frame: &LocalFrame,
    mp: &MultiPolygon<f64>,
) -> Result<MultiPolygon<f64>, FrameError> {
    mp.try_map_coords(|c| {
        let g = frame.to_geo(Local { x: c.x, y: c.y })?;
        Ok(Coord { x: g.lon, y: g.lat })
    })
}

fn stage(files: &mut StagedFiles, path: &Path, bytes: &[u8]) -> Result<(), MapBuildError> {
    files.stage(path, bytes).map_err(|e| MapBuildError::Io {
        path: e.path,
        err: e.source,
    })
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}
