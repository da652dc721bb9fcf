//! A map folder loaded for simulation: the land raster, the waypoint table, the buffered land
//! polygons as one rapier polyline, and the local frame.
//!
//! [`MapData`] owns the bytes; [`Scene`] borrows them as zero-copy views, so that many
//! environments (one per worker thread) share one copy of the map and one collision shape.

use std::path::{Path, PathBuf};

use rapier2d::prelude::{SharedShape, Vector};
use vnplv_interfaces::{
    LandGrid, LocalFrame, LonLat, MapDecodeError, RoutePlanner, RouteSetupError,
    WaypointDecodeError, WaypointTable,
};

/// Why a map folder could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        err: std::io::Error,
    },
    /// The map was given as a file, not as its folder.
    #[error("{0} is a file: give the folder that holds map.bin, waypoints.bin and land.geojson")]
    NotAFolder(PathBuf),
    /// The folder has a map but no waypoint table yet.
    #[error("{0}: missing (run vnplv plan first)")]
    NoTable(PathBuf),
    /// `map.bin` is invalid.
    #[error("{path}: {err}")]
    Map {
        /// The file.
        path: PathBuf,
        /// Why.
        err: MapDecodeError,
    },
    /// `waypoints.bin` is invalid.
    #[error("{path}: {err}")]
    Table {
        /// The file.
        path: PathBuf,
        /// Why.
        err: WaypointDecodeError,
    },
    /// The table was planned on another map, or does not keep to its water.
    #[error("{0}")]
    Mismatch(RouteSetupError),
    /// `land.geojson` was built with another `map.bin`.
    #[error(
        "{path} belongs to the map with checksum {land:#010x}, not to this map.bin ({map:#010x}): rebuild the folder with vnplv map build"
    )]
    LandMismatch {
        /// The file.
        path: PathBuf,
        /// The `map_checksum` its polygons carry.
        land: u32,
        /// The checksum field of `map.bin`.
        map: u32,
    },
    /// `land.geojson` names no `map.bin` (`map_checksum`), so nothing ties its shores to the
    /// raster's.
    #[error(
        "{0} names no map_checksum, so it cannot be checked against map.bin: rebuild the folder with vnplv map build"
    )]
    LandUnnamed(PathBuf),
    /// `land.geojson`'s polygons are not those `vnplv map build` wrote (`land_checksum`):
    /// with polygons cut out, and its `map_checksum` kept, hulls sailed through shores the
    /// controller's raster has.
    #[error(
        "{path}: its polygons are not the ones map build wrote (land_checksum {named:#010x}, they give {found:#010x}): rebuild the folder with vnplv map build"
    )]
    LandAltered {
        /// The file.
        path: PathBuf,
        /// The `land_checksum` it names.
        named: u32,
        /// The checksum of the polygons it holds.
        found: u32,
    },
    /// `land.geojson` names no `land_checksum`, so its polygons cannot be checked.
    #[error(
        "{0} names no land_checksum, so its polygons cannot be checked: rebuild the folder with vnplv map build"
    )]
    LandUnsealed(PathBuf),
    /// `land.geojson` is not GeoJSON land polygons.
    #[error("{path}: {reason}")]
    Land {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// The files of a map folder, in memory.
#[derive(Debug, Clone)]
pub struct MapData {
    /// Where they were read from.
    pub dir: PathBuf,
    map: Vec<u8>,
    table: Vec<u8>,
    /// Rings of the buffered land polygons, lon/lat.
    land: Vec<Vec<[f64; 2]>>,
}

impl MapData {
    /// Reads `map.bin`, `waypoints.bin` and `land.geojson` from `dir`.
    pub fn load(dir: &Path) -> Result<MapData, SceneError> {
        if dir.is_file() {
            return Err(SceneError::NotAFolder(dir.to_path_buf()));
        }
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read(&path).map_err(|err| SceneError::Io { path, err })
        };
        let map = read("map.bin")?;
        let table_path = dir.join("waypoints.bin");
        if !table_path.exists() {
            return Err(SceneError::NoTable(table_path));
        }
        let table = read("waypoints.bin")?;
        let land_path = dir.join("land.geojson");
        let text = String::from_utf8(read("land.geojson")?).map_err(|_| SceneError::Land {
            path: land_path.clone(),
            reason: "not UTF-8".into(),
        })?;
        let layer = land_rings(&text).map_err(|reason| SceneError::Land {
            path: land_path.clone(),
            reason,
        })?;
        let data = MapData {
            dir: dir.to_path_buf(),
            map,
            table,
            land: layer.rings,
        };
        // Decode once now so that every later view is known to succeed.
        let scene = data.scene()?;
        // The colliders and the raster must be one map: another folder's land.geojson would
        // put the simulator's shores where the controller's map has none.
        // A layer that names no map was accepted beside any: an empty collection, or one with
        // polygons cut out, sailed hulls through shores the controller's raster has; and one
        // naming the right map, its polygons cut out, did the same.
        let map_checksum = scene.grid.checksum();
        match layer.map_checksum {
            None => return Err(SceneError::LandUnnamed(land_path)),
            Some(land) if land != map_checksum => {
                return Err(SceneError::LandMismatch {
                    path: land_path,
                    land,
                    map: map_checksum,
                });
            }
            Some(_) => {}
        }
        let found = rings_checksum(&data.land);
        match layer.land_checksum {
            Some(named) if named == found => Ok(data),
            Some(named) => Err(SceneError::LandAltered {
                path: land_path,
                named,
                found,
            }),
            None => Err(SceneError::LandUnsealed(land_path)),
        }
    }

    /// The views over the bytes.
    pub fn scene(&self) -> Result<Scene<'_>, SceneError> {
        let grid = LandGrid::from_bytes(&self.map).map_err(|err| SceneError::Map {
            path: self.dir.join("map.bin"),
            err,
        })?;
        let table = WaypointTable::from_bytes(&self.table).map_err(|err| SceneError::Table {
            path: self.dir.join("waypoints.bin"),
            err,
        })?;
        let planner = RoutePlanner::new(table, grid).map_err(SceneError::Mismatch)?;
        let frame = LocalFrame::new(grid.header().reference).map_err(|e| SceneError::Land {
            path: self.dir.join("map.bin"),
            reason: e.to_string(),
        })?;
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        for ring in &self.land {
            let first = vertices.len() as u32;
            for p in ring {
                let l = frame.to_local(LonLat {
                    lon: p[0],
                    lat: p[1],
                });
                vertices.push(Vector::new(l.x as f32, l.y as f32));
            }
            let n = vertices.len() as u32 - first;
            for i in 0..n {
                indices.push([first + i, first + (i + 1) % n]);
            }
        }
        let land_segments = indices.len();
        let land = (land_segments > 0).then(|| SharedShape::polyline(vertices, Some(indices)));
        Ok(Scene {
            grid,
            planner,
            frame,
            land,
            land_segments,
            metres_per_degree: frame.metres_per_degree() as f32,
        })
    }
}

/// The CRC-32 of a land layer's rings as [`land_checksum`] reads them: each ring's length,
/// then its vertices, as little-endian `u64` and `f64`.
fn rings_checksum(rings: &[Vec<[f64; 2]>]) -> u32 {
    let mut bytes = Vec::new();
    for ring in rings {
        bytes.extend_from_slice(&(ring.len() as u64).to_le_bytes());
        for p in ring {
            bytes.extend_from_slice(&p[0].to_le_bytes());
            bytes.extend_from_slice(&p[1].to_le_bytes());
        }
    }
    vnplv_interfaces::checksum::crc32(&[&bytes])
}

/// The `land_checksum` of a GeoJSON land layer's text: what `vnplv map build` writes into
/// the collection, and loading a map folder checks.
pub fn land_checksum(text: &str) -> Result<u32, String> {
    Ok(rings_checksum(&land_rings(text)?.rings))
}

/// The rings of every polygon of a GeoJSON land layer, closing vertex dropped, and the
/// `map_checksum` the collection and its features name (`vnplv map build` writes it on both; a
/// layer from elsewhere may have none). Names that disagree are refused.
fn land_rings(text: &str) -> Result<LandLayer, String> {
    let gj: geojson::GeoJson = text.parse().map_err(|e: geojson::Error| e.to_string())?;
    let (features, members) = match gj {
        geojson::GeoJson::FeatureCollection(fc) => (fc.features, fc.foreign_members),
        geojson::GeoJson::Feature(f) => (vec![f], None),
        geojson::GeoJson::Geometry(g) => (vec![geojson::Feature::from(g)], None),
    };
    let land_checksum = match members.as_ref().and_then(|m| m.get("land_checksum")) {
        None => None,
        Some(v) => Some(
            v.as_str()
                .and_then(|s| s.strip_prefix("0x"))
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("land_checksum {v} is not a 0x-prefixed hex u32"))?,
        ),
    };
    let on_collection = members.as_ref().and_then(|m| m.get("map_checksum"));
    let mut checksum = None;
    for v in on_collection
        .into_iter()
        .chain(features.iter().filter_map(|f| f.property("map_checksum")))
    {
        let c = v
            .as_str()
            .and_then(|s| s.strip_prefix("0x"))
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or_else(|| format!("map_checksum {v} is not a 0x-prefixed hex u32"))?;
        if checksum.is_some_and(|k| k != c) {
            return Err("it names different map checksums".into());
        }
        checksum = Some(c);
    }
    let geometries: Vec<geojson::Geometry> =
        features.into_iter().filter_map(|f| f.geometry).collect();
    let mut rings = Vec::new();
    for g in geometries {
        let polys: Vec<geo::Polygon<f64>> = match &g.value {
            geojson::GeometryValue::Polygon { .. } => {
                vec![geo::Polygon::try_from(&g.value).map_err(|e| e.to_string())?]
            }
            geojson::GeometryValue::MultiPolygon { .. } => {
                geo::MultiPolygon::try_from(&g.value)
                    .map_err(|e| e.to_string())?
                    .0
            }
            _ => continue,
        };
        for p in polys {
            for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
                let mut pts: Vec<[f64; 2]> = ring.coords().map(|c| [c.x, c.y]).collect();
                if let Some(p) = pts
                    .iter()
                    .find(|p| !(p[0].abs() <= 180.0 && p[1].abs() <= 90.0))
                {
                    return Err(format!("vertex {p:?} is not a lon/lat"));
                }
                if pts.len() > 1 && pts.first() == pts.last() {
                    pts.pop();
                }
                if pts.len() >= 2 {
                    rings.push(pts);
                }
            }
        }
    }
    Ok(LandLayer {
        rings,
        map_checksum: checksum,
        land_checksum,
    })
}

/// What [`land_rings`] reads of a land layer.
struct LandLayer {
    rings: Vec<Vec<[f64; 2]>>,
    map_checksum: Option<u32>,
    land_checksum: Option<u32>,
}

/// A loaded map, borrowed from its [`MapData`].
#[derive(Clone)]
pub struct Scene<'a> {
    /// The land raster.
    pub grid: LandGrid<'a>,
    /// The waypoint table with its map.
    pub planner: RoutePlanner<'a>,
    /// The map's local frame.
    pub frame: LocalFrame,
    /// Buffered land as one polyline, in metres (`None` for a map without land).
    pub land: Option<SharedShape>,
    /// Segments of that polyline.
    pub land_segments: usize,
    /// Metres in one of the paper's degrees.
    pub metres_per_degree: f32,
}

impl std::fmt::Debug for Scene<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("grid", self.grid.header())
            .field("land_segments", &self.land_segments)
            .field("metres_per_degree", &self.metres_per_degree)
            .finish()
    }
}
