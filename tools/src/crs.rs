//! Coordinate reference systems of foreign land layers: what a Shapefile's `.prj` says, and
//! the way from its coordinates to WGS84 lon/lat.
//!
//! Two families cover the layers this project meets: geographic lon/lat (GSHHG, GeoJSON) and
//! Transverse Mercator (every UTM zone; the paper's layer is NAD83 / UTM 20N). The PROJ library
//! does everything but is a C dependency this project's targets should not need, and no
//! pure-Rust crate reads a `.prj`, so this module parses the few WKT parameters it needs and
//! runs Krüger's series (third order in the third flattening: millimetre accuracy across a UTM
//! zone). Datum shifts between NAD83 and WGS84 (about a metre here) are below a map cell and
//! are ignored.

/// Why a `.prj` cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CrsError {
    /// The text is not a WKT `PROJCS[...]` or `GEOGCS[...]`.
    #[error("not a WKT coordinate system (expected PROJCS[...] or GEOGCS[...])")]
    NotWkt,
    /// A projection other than Transverse Mercator.
    #[error("projection {0:?} is not supported (only Transverse_Mercator and geographic lon/lat)")]
    UnsupportedProjection(String),
    /// A parameter the projection needs is missing or not a number.
    #[error("WKT parameter {0} is missing or not a number")]
    MissingParameter(&'static str),
    /// The spheroid's numbers are missing or absurd.
    #[error("WKT SPHEROID is missing or invalid")]
    BadSpheroid,
    /// Grid coordinates in a unit other than the metre (US survey feet, say): read as metres,
    /// the layer landed degrees away, still inside lon/lat range.
    #[error("linear unit {0} is not the metre (only metre grids are supported)")]
    NotMetres(String),
    /// Angles in a unit other than the degree.
    #[error("angular unit {0} is not the degree")]
    NotDegrees(String),
    /// Longitudes counted from a meridian other than Greenwich.
    #[error("prime meridian {0}° is not Greenwich")]
    NotGreenwich(f64),
}

/// A coordinate reference system this module can invert to lon/lat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Crs {
    /// Longitude and latitude in degrees, x = lon.
    Geographic,
    /// A Transverse Mercator grid in metres.
    TransverseMercator(TransverseMercator),
}

impl Crs {
    /// Reads the CRS from the WKT text of a `.prj` file.
    pub fn from_wkt(wkt: &str) -> Result<Crs, CrsError> {
        let t = wkt.trim();
        if !t.starts_with("GEOGCS[") && !t.starts_with("PROJCS[") {
            return Err(CrsError::NotWkt);
        }
        // The geographic part (all of a GEOGCS, the first UNIT of a PROJCS's GEOGCS) counts
        // in degrees from Greenwich; a PROJCS's own UNIT, its last, in metres.
        if let Some(meridian) = list_after(t, "PRIMEM[").and_then(|l| number_at(l, 1))
            && meridian != 0.0
        {
            return Err(CrsError::NotGreenwich(meridian));
        }
        if let Some(angle) = list_after(t, "UNIT[")
            && number_at(angle, 1).is_none_or(|r| (r - 1f64.to_radians()).abs() > 1e-12)
        {
            return Err(CrsError::NotDegrees(angle.to_string()));
        }
        if t.starts_with("GEOGCS[") {
            return Ok(Crs::Geographic);
        }
        if let Some(linear) = t
            .rfind("UNIT[")
            .map(|i| &t[i..])
            .and_then(|u| list_after(u, "UNIT["))
            && number_at(linear, 1).is_none_or(|m| (m - 1.0).abs() > 1e-12)
        {
            return Err(CrsError::NotMetres(linear.to_string()));
        }
        let projection = quoted_after(t, "PROJECTION[").ok_or(CrsError::NotWkt)?;
        if !projection.eq_ignore_ascii_case("Transverse_Mercator") {
            return Err(CrsError::UnsupportedProjection(projection.to_string()));
        }
        let spheroid = list_after(t, "SPHEROID[").ok_or(CrsError::BadSpheroid)?;
        let nums: Vec<f64> = spheroid
            .split(',')
            .skip(1)
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        let (a, inv_f) = match nums.as_slice() {
            [a, inv_f, ..] if *a > 6.0e6 && *a < 7.0e6 && *inv_f > 250.0 => (*a, *inv_f),
            _ => return Err(CrsError::BadSpheroid),
        };
        let p = |name: &'static str| parameter(t, name).ok_or(CrsError::MissingParameter(name));
        Ok(Crs::TransverseMercator(TransverseMercator::new(
            a,
            1.0 / inv_f,
            p("Central_Meridian")?,
            p("Latitude_Of_Origin")?,
            p("Scale_Factor")?,
            p("False_Easting")?,
            p("False_Northing")?,
        )))
    }

    /// Longitude and latitude, degrees, of a point given in this CRS.
    pub fn to_lon_lat(&self, x: f64, y: f64) -> (f64, f64) {
        match self {
            Crs::Geographic => (x, y),
            Crs::TransverseMercator(tm) => tm.inverse(x, y),
        }
    }
}

/// The quoted name right after `key`, as in `PROJECTION["Transverse_Mercator"]`.
fn quoted_after<'a>(t: &'a str, key: &str) -> Option<&'a str> {
    let rest = &t[t.find(key)? + key.len()..];
    let rest = rest.strip_prefix('"')?;
    Some(&rest[..rest.find('"')?])
}

/// The comma-separated contents of the bracket opened by `key`, up to its first `]`.
fn list_after<'a>(t: &'a str, key: &str) -> Option<&'a str> {
    let rest = &t[t.find(key)? + key.len()..];
    Some(&rest[..rest.find(']')?])
}

/// The number in field `k` (from 0) of a comma-separated WKT list.
fn number_at(list: &str, k: usize) -> Option<f64> {
    list.split(',').nth(k)?.trim().parse().ok()
}

/// `PARAMETER["name",value]`, matching the name without regard to case.
fn parameter(t: &str, name: &str) -> Option<f64> {
    let lower = t.to_ascii_lowercase();
    let key = format!("parameter[\"{}\",", name.to_ascii_lowercase());
    let at = lower.find(&key)? + key.len();
    let rest = &t[at..];
    rest[..rest.find(']')?].trim().parse().ok()
}

/// A Transverse Mercator projection on an ellipsoid, by Krüger's series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransverseMercator {
    lon0: f64,
    k0: f64,
    false_easting: f64,
    /// False northing less the scaled meridian arc to the latitude of origin.
    northing_at_equator: f64,
    /// Rectifying radius.
    big_a: f64,
    /// 2√n / (1 + n), the conformal-latitude factor.
    conformal: f64,
    alpha: [f64; 3],
    beta: [f64; 3],
    delta: [f64; 3],
}

impl TransverseMercator {
    /// A projection with its WKT parameters: semi-major axis `a` (m), flattening `f`, central
    /// meridian and latitude of origin (degrees), scale factor, false easting and northing (m).
    pub fn new(
        a: f64,
        f: f64,
        central_meridian: f64,
        latitude_of_origin: f64,
        k0: f64,
        false_easting: f64,
        false_northing: f64,
    ) -> Self {
        let n = f / (2.0 - f);
        let (n2, n3) = (n * n, n * n * n);
        let mut tm = Self {
            lon0: central_meridian.to_radians(),
            k0,
            false_easting,
            northing_at_equator: false_northing,
            big_a: a / (1.0 + n) * (1.0 + n2 / 4.0 + n2 * n2 / 64.0),
            conformal: 2.0 * n.sqrt() / (1.0 + n),
            alpha: [
                n / 2.0 - 2.0 * n2 / 3.0 + 5.0 * n3 / 16.0,
                13.0 * n2 / 48.0 - 3.0 * n3 / 5.0,
                61.0 * n3 / 240.0,
            ],
            beta: [
                n / 2.0 - 2.0 * n2 / 3.0 + 37.0 * n3 / 96.0,
                n2 / 48.0 + n3 / 15.0,
                17.0 * n3 / 480.0,
            ],
            delta: [
                2.0 * n - 2.0 * n2 / 3.0 - 2.0 * n3,
                7.0 * n2 / 3.0 - 8.0 * n3 / 5.0,
                56.0 * n3 / 15.0,
            ],
        };
        let (_, y0) = tm.forward(central_meridian, latitude_of_origin);
        tm.northing_at_equator = false_northing - (y0 - false_northing);
        tm
    }

    /// Easting and northing (m) of a lon/lat (degrees).
    pub fn forward(&self, lon: f64, lat: f64) -> (f64, f64) {
        let phi = lat.to_radians();
        let dl = lon.to_radians() - self.lon0;
        let c = self.conformal;
        let t = (phi.sin().atanh() - c * (c * phi.sin()).atanh()).sinh();
        let xi_p = t.atan2(dl.cos());
        let eta_p = (dl.sin() / (1.0 + t * t).sqrt()).atanh();
        let (mut xi, mut eta) = (xi_p, eta_p);
        for (j, a) in self.alpha.iter().enumerate() {
            let k = 2.0 * (j as f64 + 1.0);
            xi += a * (k * xi_p).sin() * (k * eta_p).cosh();
            eta += a * (k * xi_p).cos() * (k * eta_p).sinh();
        }
        let s = self.k0 * self.big_a;
        (
            self.false_easting + s * eta,
            self.northing_at_equator + s * xi,
        )
    }

    /// Lon/lat (degrees) of an easting and northing (m).
    pub fn inverse(&self, easting: f64, northing: f64) -> (f64, f64) {
        let s = self.k0 * self.big_a;
        let xi = (northing - self.northing_at_equator) / s;
        let eta = (easting - self.false_easting) / s;
        let (mut xi_p, mut eta_p) = (xi, eta);
        for (j, b) in self.beta.iter().enumerate() {
            let k = 2.0 * (j as f64 + 1.0);
            xi_p -= b * (k * xi).sin() * (k * eta).cosh();
            eta_p -= b * (k * xi).cos() * (k * eta).sinh();
        }
        let chi = (xi_p.sin() / eta_p.cosh()).asin();
        let mut phi = chi;
        for (j, d) in self.delta.iter().enumerate() {
            phi += d * (2.0 * (j as f64 + 1.0) * chi).sin();
        }
        let lon = self.lon0 + eta_p.sinh().atan2(xi_p.cos());
        (wrap_degrees(lon.to_degrees()), phi.to_degrees())
    }
}

fn wrap_degrees(lon: f64) -> f64 {
    let w = (lon + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 && lon > 0.0 { 180.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER_PRJ: &str = r#"PROJCS["NAD_1983_UTM_Zone_20N",GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983",SPHEROID["GRS_1980",6378137.0,298.257222101]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",500000.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",-63.0],PARAMETER["Scale_Factor",0.9996],PARAMETER["Latitude_Of_Origin",0.0],UNIT["Meter",1.0]]"#;

    /// Reference points computed with PROJ 9 (pyproj, EPSG:4269 → EPSG:26920).
    const PROJ_POINTS: [((f64, f64), (f64, f64)); 4] = [
        ((-63.59, 44.655), (453_220.753_8, 4_944_795.719_0)),
        ((-63.69, 44.58), (445_221.592_1, 4_936_526.969_8)),
        ((-63.49, 44.73), (461_199.553_0, 4_953_074.299_9)),
        ((-60.0, 10.0), (828_928.736_1, 1_106_908.854_2)),
    ];

    #[test]
    fn reads_the_papers_prj_and_matches_proj() {
        let Crs::TransverseMercator(tm) = Crs::from_wkt(PAPER_PRJ).unwrap() else {
            panic!("expected Transverse Mercator");
        };
        for ((lon, lat), (e, n)) in PROJ_POINTS {
            let (fe, fnn) = tm.forward(lon, lat);
            assert!(
                (fe - e).abs() < 0.005 && (fnn - n).abs() < 0.005,
                "{fe} {fnn}"
            );
            let (ilon, ilat) = tm.inverse(e, n);
            assert!(
                (ilon - lon).abs() < 1e-8 && (ilat - lat).abs() < 1e-8,
                "{ilon} {ilat}"
            );
        }
    }

    #[test]
    fn latitude_of_origin_shifts_northings() {
        let tm = TransverseMercator::new(
            6_378_137.0,
            1.0 / 298.257_222_101,
            -63.0,
            44.0,
            1.0,
            0.0,
            100.0,
        );
        let (e, n) = tm.forward(-63.0, 44.0);
        assert!(e.abs() < 1e-6 && (n - 100.0).abs() < 1e-6);
        let (lon, lat) = tm.inverse(1_000.0, 2_000.0);
        let (e, n) = tm.forward(lon, lat);
        // Third-order series: sub-millimetre, 5,000 km from the equator.
        assert!(
            (e - 1_000.0).abs() < 1e-3 && (n - 2_000.0).abs() < 1e-3,
            "{e} {n}"
        );
    }

    #[test]
    fn a_grid_in_feet_or_from_another_meridian_is_refused_not_read_as_metres() {
        let feet = PAPER_PRJ.replace(
            r#"UNIT["Meter",1.0]]"#,
            r#"UNIT["Foot_US",0.3048006096012192]]"#,
        );
        assert!(matches!(Crs::from_wkt(&feet), Err(CrsError::NotMetres(_))));
        let paris = PAPER_PRJ.replace(
            r#"PRIMEM["Greenwich",0.0]"#,
            r#"PRIMEM["Paris",2.33722917]"#,
        );
        assert_eq!(
            Crs::from_wkt(&paris),
            Err(CrsError::NotGreenwich(2.33722917))
        );
        let grads = r#"GEOGCS["NTF",DATUM["x",SPHEROID["Clarke",6378249.2,293.46]],PRIMEM["Greenwich",0.0],UNIT["Grad",0.01570796326794897]]"#;
        assert!(matches!(Crs::from_wkt(grads), Err(CrsError::NotDegrees(_))));
        let wgs84 = r#"GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",6378137.0,298.257223563]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]]"#;
        assert_eq!(Crs::from_wkt(wgs84), Ok(Crs::Geographic));
    }

    #[test]
    fn refuses_what_it_cannot_invert() {
        assert_eq!(Crs::from_wkt("hello"), Err(CrsError::NotWkt));
        assert_eq!(Crs::from_wkt(r#"GEOGCS["WGS 84"]"#), Ok(Crs::Geographic));
        let lcc = PAPER_PRJ.replace("Transverse_Mercator", "Lambert_Conformal_Conic");
        assert_eq!(
            Crs::from_wkt(&lcc),
            Err(CrsError::UnsupportedProjection(
                "Lambert_Conformal_Conic".into()
            ))
        );
        let no_k = PAPER_PRJ.replace("PARAMETER[\"Scale_Factor\",0.9996],", "");
        assert_eq!(
            Crs::from_wkt(&no_k),
            Err(CrsError::MissingParameter("Scale_Factor"))
        );
    }
}
