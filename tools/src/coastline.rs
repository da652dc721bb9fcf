//! Land layers on disk: GeoJSON (lon/lat, RFC 7946) and ESRI Shapefiles (any CRS its `.prj`
//! names that [`crate::crs`] can invert), read as lon/lat polygons; GeoJSON written back.
//!
//! A land layer says where land is; it cannot say where it has looked. The GeoJSON files this
//! project writes therefore carry the box their data cover, as the FeatureCollection's foreign
//! member `"coverage": [west, south, east, north]` (degrees): inside it, what is not land is
//! water; outside it, nothing is known. A map is only built inside it (see
//! [`crate::map_build`]), and a covered box with no land at all is a layer of open water.
//! `land.geojson` also names the `map.bin` it was built with, as the member
//! `"map_checksum": "0x…"` (hex of that file's checksum field) and as the same property on
//! each feature; the simulator refuses a layer that names another map, or none. It carries
//! `"land_checksum": "0x…"` too, the CRC-32 of its own rings as the simulator reads them
//! (`vnplv_simulator::scene::land_checksum`), and a layer whose polygons no longer give it, or
//! that names none, is refused as well.

use std::path::{Path, PathBuf};

use geo::{BoundingRect, MapCoords, MultiPolygon, Polygon};
use geojson::{Feature, FeatureCollection, GeoJson, Geometry, GeometryValue, JsonObject};

use crate::bbox::BBox;
use crate::crs::{Crs, CrsError};

/// Why a land layer could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum CoastlineError {
    /// The file could not be read or written.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        err: std::io::Error,
    },
    /// The extension is neither GeoJSON nor Shapefile.
    #[error("{0}: unknown land layer format (expected .geojson, .json or .shp)")]
    UnknownFormat(PathBuf),
    /// Not valid GeoJSON.
    #[error("{path}: not valid GeoJSON: {reason}")]
    GeoJson {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// Not a readable Shapefile.
    #[error("{path}: not a readable Shapefile: {reason}")]
    Shapefile {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        reason: String,
    },
    /// The `.prj` names a CRS that cannot be used.
    #[error("{path}: {err}")]
    Crs {
        /// The `.prj` file.
        path: PathBuf,
        /// Why.
        err: CrsError,
    },
    /// The `coverage` member is not a box.
    #[error("{path}: \"coverage\" must be [west, south, east, north] in degrees ({reason})")]
    BadCoverage {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// No `.prj` and coordinates that are not lon/lat.
    #[error("{0}: no .prj beside the Shapefile and its coordinates are not lon/lat degrees")]
    NoPrj(PathBuf),
    /// The layer holds no polygon.
    #[error("{0}: holds no polygon, nor a \"coverage\" saying the area is open water")]
    NoPolygons(PathBuf),
    /// Some coordinate is outside lon/lat range after conversion.
    #[error("{0}: coordinates fall outside lon -180..180 / lat -90..90 (wrong CRS?)")]
    NotLonLat(PathBuf),
}

/// Land polygons in lon/lat degrees, the box they span and the box the data cover.
#[derive(Debug, Clone)]
pub struct LandLayer {
    /// The polygons, each one read from the file (not merged).
    pub polygons: Vec<Polygon<f64>>,
    /// Their bounding box.
    pub extent: Option<BBox>,
    /// The box the file says its data cover (GeoJSON `coverage`), if it says.
    pub coverage: Option<BBox>,
}

/// Reads a land layer, choosing the format by extension.
pub fn read_land(path: &Path) -> Result<LandLayer, CoastlineError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (polygons, coverage) = match ext.as_deref() {
        Some("geojson" | "json") => read_geojson(path)?,
        Some("shp") => (read_shapefile(path)?, None),
        _ => return Err(CoastlineError::UnknownFormat(path.to_path_buf())),
    };
    // Without a coverage, no polygon is more likely a wrong file than open water.
    if polygons.is_empty() && coverage.is_none() {
        return Err(CoastlineError::NoPolygons(path.to_path_buf()));
    }
    let mp = MultiPolygon::new(polygons);
    let extent = mp
        .bounding_rect()
        .and_then(|r| BBox::covered([r.min().x, r.min().y, r.max().x, r.max().y]).ok());
    let in_range = mp.bounding_rect().is_none_or(|r| {
        r.min().x >= -180.0 && r.max().x <= 180.0 && r.min().y >= -90.0 && r.max().y <= 90.0
    });
    if !in_range {
        return Err(CoastlineError::NotLonLat(path.to_path_buf()));
    }
    Ok(LandLayer {
        polygons: mp.0,
        extent,
        coverage,
    })
}

/// The polygons, and the `coverage` member of a FeatureCollection.
fn read_geojson(path: &Path) -> Result<(Vec<Polygon<f64>>, Option<BBox>), CoastlineError> {
    let text = std::fs::read_to_string(path).map_err(|err| CoastlineError::Io {
        path: path.to_path_buf(),
        err,
    })?;
    let bad = |reason: String| CoastlineError::GeoJson {
        path: path.to_path_buf(),
        reason,
    };
    let gj: GeoJson = text
        .parse()
        .map_err(|e: geojson::Error| bad(e.to_string()))?;
    let mut coverage = None;
    let geometries: Vec<Geometry> = match gj {
        GeoJson::Geometry(g) => vec![g],
        GeoJson::Feature(f) => f.geometry.into_iter().collect(),
        GeoJson::FeatureCollection(fc) => {
            if let Some(c) = fc.foreign_members.as_ref().and_then(|m| m.get(COVERAGE)) {
                coverage = Some(read_coverage(path, c)?);
            }
            fc.features.into_iter().filter_map(|f| f.geometry).collect()
        }
    };
    let mut out = Vec::new();
    // A stack, reversed so that polygons come out in the file's order.
    let mut values: Vec<GeometryValue> = geometries.into_iter().rev().map(|g| g.value).collect();
    while let Some(value) = values.pop() {
        match value {
            GeometryValue::Polygon { .. } => {
                out.push(Polygon::try_from(&value).map_err(|e| bad(e.to_string()))?)
            }
            GeometryValue::MultiPolygon { .. } => out.extend(
                MultiPolygon::try_from(&value)
                    .map_err(|e| bad(e.to_string()))?
                    .0,
            ),
            // Skipped, a collection's polygons were charted as water.
            GeometryValue::GeometryCollection { geometries } => {
                values.extend(geometries.into_iter().rev().map(|g| g.value));
            }
            // A shoreline drawn as lines or points encloses no land: skipped, it was open sea.
            other => {
                return Err(bad(format!(
                    "a {} geometry: a land layer holds polygons only",
                    other.type_name()
                )));
            }
        }
    }
    Ok((out, coverage))
}

/// The FeatureCollection member naming the box the data cover.
const COVERAGE: &str = "coverage";

fn read_coverage(path: &Path, v: &geojson::JsonValue) -> Result<BBox, CoastlineError> {
    let bad = |reason: String| CoastlineError::BadCoverage {
        path: path.to_path_buf(),
        reason,
    };
    // Every member a number: one that is not was dropped, and [w, "x", s, e, n] read as a box.
    let a: Vec<f64> = v
        .as_array()
        .and_then(|a| a.iter().map(geojson::JsonValue::as_f64).collect())
        .unwrap_or_default();
    let a: [f64; 4] = a.try_into().map_err(|_| bad(format!("got {v}")))?;
    BBox::covered(a).map_err(|e| bad(e.to_string()))
}

fn read_shapefile(path: &Path) -> Result<Vec<Polygon<f64>>, CoastlineError> {
    let bad = |reason: String| CoastlineError::Shapefile {
        path: path.to_path_buf(),
        reason,
    };
    let shapes = shapefile::read_shapes(path).map_err(|e| match e {
        shapefile::Error::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            bad("the file is truncated".into())
        }
        shapefile::Error::IoError(err) => CoastlineError::Io {
            path: path.to_path_buf(),
            err,
        },
        other => bad(other.to_string()),
    })?;
    let mut polygons = Vec::new();
    for shape in shapes {
        let mp: MultiPolygon<f64> = match shape {
            shapefile::Shape::Polygon(p) => p.try_into(),
            shapefile::Shape::PolygonM(p) => p.try_into(),
            shapefile::Shape::PolygonZ(p) => p.try_into(),
            _ => continue,
        }
        .map_err(|e: shapefile::Error| bad(e.to_string()))?;
        polygons.extend(mp.0);
    }
    let prj = path.with_extension("prj");
    let crs = match std::fs::read_to_string(&prj) {
        Ok(wkt) => Crs::from_wkt(&wkt).map_err(|err| CoastlineError::Crs {
            path: prj.clone(),
            err,
        })?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let lon_lat = MultiPolygon::new(polygons.clone())
                .bounding_rect()
                .is_some_and(|r| {
                    r.min().x >= -180.0 && r.max().x <= 180.0 && r.max().y.abs() <= 90.0
                });
            if !lon_lat {
                return Err(CoastlineError::NoPrj(path.to_path_buf()));
            }
            Crs::Geographic
        }
        Err(err) => return Err(CoastlineError::Io { path: prj, err }),
    };
    Ok(polygons
        .into_iter()
        .map(|p| {
            p.map_coords(|c| {
                let (x, y) = crs.to_lon_lat(c.x, c.y);
                geo::Coord { x, y }
            })
        })
        .collect())
}

/// Writes lon/lat polygons as a GeoJSON FeatureCollection ([`geojson_text`]), replacing the
/// file whole ([`crate::atomic_file`]).
pub fn write_geojson(
    path: &Path,
    land: &MultiPolygon<f64>,
    properties: JsonObject,
    coverage: BBox,
    members: JsonObject,
) -> Result<(), CoastlineError> {
    let text = geojson_text(land, properties, coverage, members);
    crate::atomic_file::write_atomically(path, text.as_bytes()).map_err(|e| CoastlineError::Io {
        path: e.path,
        err: e.source,
    })
}

/// Lon/lat polygons as a GeoJSON FeatureCollection, one Feature a polygon, each with
/// `properties`; the collection carries the box the data cover and `members`, which say what
/// the file is even when it holds no polygon.
pub fn geojson_text(
    land: &MultiPolygon<f64>,
    properties: JsonObject,
    coverage: BBox,
    mut members: JsonObject,
) -> String {
    let features = land
        .0
        .iter()
        .map(|p| Feature {
            geometry: Some(Geometry::new(GeometryValue::from(&round_coords(p)))),
            properties: Some(properties.clone()),
            ..Default::default()
        })
        .collect();
    members.insert(COVERAGE.into(), coverage.to_array().to_vec().into());
    let fc = FeatureCollection {
        bbox: None,
        features,
        foreign_members: Some(members),
    };
    fc.to_string()
}

/// Rounds to 1e-7° (1 cm): more digits are noise and only make the shipped files bigger.
fn round_coords(p: &Polygon<f64>) -> Polygon<f64> {
    p.map_coords(|c| geo::Coord {
        x: (c.x * 1e7).round() / 1e7,
        y: (c.y * 1e7).round() / 1e7,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(name: &str, text: &str) -> Result<LandLayer, CoastlineError> {
        let path =
            std::env::temp_dir().join(format!("vnplv-coast-{}-{name}.geojson", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let l = read_land(&path);
        std::fs::remove_file(path).unwrap();
        l
    }

    const SQUARE: &str = r#"{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,1],[0,0]]]}"#;

    #[test]
    fn polygons_in_a_geometry_collection_are_land() {
        let text = format!(
            r#"{{"type":"FeatureCollection","coverage":[-1,-1,2,2],"features":[{{"type":"Feature","properties":{{}},"geometry":{{"type":"GeometryCollection","geometries":[{SQUARE},{SQUARE}]}}}}]}}"#
        );
        assert_eq!(layer("collection", &text).unwrap().polygons.len(), 2);
    }

    #[test]
    fn a_shoreline_of_lines_and_a_coverage_with_a_non_number_are_refused() {
        let lines = r#"{"type":"FeatureCollection","coverage":[-1,-1,2,2],"features":[{"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[0,0],[1,1]]}}]}"#;
        let e = layer("lines", lines).unwrap_err().to_string();
        assert!(
            e.contains("LineString") && e.contains("polygons only"),
            "{e}"
        );
        let text = format!(
            r#"{{"type":"FeatureCollection","coverage":[-1,"x",-1,2,2],"features":[{{"type":"Feature","properties":{{}},"geometry":{SQUARE}}}]}}"#
        );
        assert!(matches!(
            layer("coverage", &text),
            Err(CoastlineError::BadCoverage { .. })
        ));
    }
}
