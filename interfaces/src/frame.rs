//! The local frame: WGS84 longitude/latitude ⇄ metres about a reference point.
//!
//! Everything inside vnplv works in metres, x east and y north, in the plane tangent to the
//! WGS84 ellipsoid at the map's reference point (the centre of its box). A point is mapped to
//! the plane by dropping its height above that plane (the east and north components of its
//! ECEF offset, an orthographic projection); the way back finds the one point of the ellipsoid
//! that projects there, in closed form, then its latitude by a fixed number of Bowring
//! iterations, so the conversion is deterministic and allocation-free.
//!
//! # Error bound
//!
//! * **Round trip** lon/lat → metres → lon/lat returns the input to within 1e-9° (0.1 mm)
//!   anywhere within 200 km of the reference point; the tests check it on random points.
//! * **Distances** measured in the plane differ from the geodesic ones by the projection's
//!   scale, cos θ ≈ 1 − θ²/2 with θ the angle at the earth's centre, and by the chord's
//!   shortfall from the arc: under 10 ppm (0.2 m in 20 km) between any two points within 20 km
//!   of the reference, a Halifax-sized box. The tests compare against GeographicLib's geodesics.
//!
//! The projection is only defined on the hemisphere facing the reference point; metres farther
//! than the ellipsoid's radius from it have no inverse and [`LocalFrame::to_geo`] says so.

use libm::{atan2, cos, sin, sqrt};

/// WGS84 semi-major axis, metres.
const A: f64 = 6_378_137.0;
/// WGS84 flattening.
const F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared.
const E2: f64 = F * (2.0 - F);
/// Semi-minor axis, metres.
const B: f64 = A * (1.0 - F);
/// Bowring iterations for latitude; on the surface each one gains more than three digits, four
/// reach the f64 floor.
const LATITUDE_ITERATIONS: usize = 4;

/// A geographic position in WGS84 degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LonLat {
    /// Longitude, degrees east, in [−180, 180].
    pub lon: f64,
    /// Latitude, degrees north, in [−90, 90].
    pub lat: f64,
}

/// A position in the local frame: metres east (`x`) and north (`y`) of the reference point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Local {
    /// Metres east of the reference point.
    pub x: f64,
    /// Metres north of the reference point.
    pub y: f64,
}

/// Why a conversion could not be made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameError {
    /// An input was NaN or infinite.
    NotFinite,
    /// The reference latitude is outside [−89.9°, 89.9°] or the longitude outside [−180°, 180°];
    /// east and north are undefined at a pole.
    BadReference,
    /// The metres lie beyond the tangent disk: no point of the ellipsoid projects there.
    OutsideTangentDisk,
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            FrameError::NotFinite => "coordinate is NaN or infinite",
            FrameError::BadReference => {
                "reference point must have |lat| <= 89.9 and |lon| <= 180 degrees"
            }
            FrameError::OutsideTangentDisk => "metres lie outside the local frame's tangent disk",
        })
    }
}

impl core::error::Error for FrameError {}

/// The tangent plane at one reference point, with its rotation precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    reference: LonLat,
    origin: [f64; 3],
    east: [f64; 3],
    north: [f64; 3],
    up: [f64; 3],
}

impl LocalFrame {
    /// The frame tangent to the ellipsoid at `reference`.
    ///
    /// ```
    /// use vnplv_interfaces::{FrameError, LocalFrame, LonLat};
    /// assert!(LocalFrame::new(LonLat { lon: -63.59, lat: 44.655 }).is_ok());
    /// assert_eq!(LocalFrame::new(LonLat { lon: 0.0, lat: 90.0 }), Err(FrameError::BadReference));
    /// ```
    pub fn new(reference: LonLat) -> Result<Self, FrameError> {
        if !reference.lon.is_finite() || !reference.lat.is_finite() {
            return Err(FrameError::NotFinite);
        }
        if reference.lat.abs() > 89.9 || reference.lon.abs() > 180.0 {
            return Err(FrameError::BadReference);
        }
        let (sl, cl) = sin_cos(reference.lon.to_radians());
        let (sp, cp) = sin_cos(reference.lat.to_radians());
        Ok(Self {
            reference,
            origin: ecef(reference),
            east: [-sl, cl, 0.0],
            north: [-sp * cl, -sp * sl, cp],
            up: [cp * cl, cp * sl, sp],
        })
    }

    /// The reference point the frame is tangent at.
    pub fn reference(&self) -> LonLat {
        self.reference
    }

    /// Metres in one degree "as the paper counts degrees": the paper measures distances in
    /// lon/lat space, where a degree of longitude and one of latitude count alike, so a degree
    /// here is the geometric mean of the two at the reference latitude (about 94 km at Halifax).
    /// Reports that quote degrees (moves, bins, ε) convert with this one number.
    pub fn metres_per_degree(&self) -> f64 {
        let lat = self.reference.lat.to_radians();
        // Meridian and parallel arc lengths of a degree on WGS84 (series to second order).
        let m_lat = 111_132.95 - 559.82 * cos(2.0 * lat) + 1.175 * cos(4.0 * lat);
        let m_lon = 111_412.84 * cos(lat) - 93.5 * cos(3.0 * lat);
        sqrt(m_lat * m_lon)
    }

    /// Metres east and north of the reference point. Non-finite input gives non-finite output.
    pub fn to_local(&self, p: LonLat) -> Local {
        let q = ecef(p);
        let d = [
            q[0] - self.origin[0],
            q[1] - self.origin[1],
            q[2] - self.origin[2],
        ];
        Local {
            x: dot(self.east, d),
            y: dot(self.north, d),
        }
    }

    /// The geographic point whose projection is `p`.
    pub fn to_geo(&self, p: Local) -> Result<LonLat, FrameError> {
        if !p.x.is_finite() || !p.y.is_finite() {
            return Err(FrameError::NotFinite);
        }
        // q lies in the tangent plane; walk along `up` until the ellipsoid is met:
        // (qx + t ux)² / a² + (qy + t uy)² / a² + (qz + t uz)² / b² = 1, a quadratic in t.
        let q = [
            self.origin[0] + p.x * self.east[0] + p.y * self.north[0],
            self.origin[1] + p.x * self.east[1] + p.y * self.north[1],
            self.origin[2] + p.x * self.east[2] + p.y * self.north[2],
        ];
        let u = self.up;
        let (a2, b2) = (A * A, B * B);
        let qa = (u[0] * u[0] + u[1] * u[1]) / a2 + u[2] * u[2] / b2;
        let qb = 2.0 * ((q[0] * u[0] + q[1] * u[1]) / a2 + q[2] * u[2] / b2);
        let qc = (q[0] * q[0] + q[1] * q[1]) / a2 + q[2] * q[2] / b2 - 1.0;
        let disc = qb * qb - 4.0 * qa * qc;
        // Negated so that NaN (metres so large that their squares overflow) is refused too.
        if !(disc >= 0.0 && qa > 0.0) {
            return Err(FrameError::OutsideTangentDisk);
        }
        // The root nearest the plane, in the form that does not cancel: qb > 0 on the facing side.
        let denom = -qb - sqrt(disc);
        if denom >= 0.0 {
            return Err(FrameError::OutsideTangentDisk);
        }
        let t = 2.0 * qc / denom;
        let s = [q[0] + t * u[0], q[1] + t * u[1], q[2] + t * u[2]];
        let g = geodetic_on_surface(s);
        if !(g.lon.is_finite() && g.lat.is_finite()) {
            return Err(FrameError::OutsideTangentDisk);
        }
        Ok(g)
    }
}

fn sin_cos(x: f64) -> (f64, f64) {
    (sin(x), cos(x))
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Earth-centred, earth-fixed coordinates of a point on the ellipsoid (height 0).
fn ecef(p: LonLat) -> [f64; 3] {
    let (sl, cl) = sin_cos(p.lon.to_radians());
    let (sp, cp) = sin_cos(p.lat.to_radians());
    let n = A / sqrt(1.0 - E2 * sp * sp);
    [n * cp * cl, n * cp * sl, n * (1.0 - E2) * sp]
}

/// Longitude and latitude of an ECEF point known to lie on the ellipsoid.
fn geodetic_on_surface(s: [f64; 3]) -> LonLat {
    let lon = atan2(s[1], s[0]);
    let p = sqrt(s[0] * s[0] + s[1] * s[1]);
    let mut lat = atan2(s[2], p * (1.0 - E2));
    for _ in 0..LATITUDE_ITERATIONS {
        let sp = sin(lat);
        let n = A / sqrt(1.0 - E2 * sp * sp);
        lat = atan2(s[2] + E2 * n * sp, p);
    }
    LonLat {
        lon: lon.to_degrees(),
        lat: lat.to_degrees(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geographiclib_rs::{Geodesic, InverseGeodesic};
    use proptest::prelude::*;

    const HALIFAX: LonLat = LonLat {
        lon: -63.59,
        lat: 44.655,
    };

    #[test]
    fn reference_maps_to_origin() {
        let f = LocalFrame::new(HALIFAX).unwrap();
        let o = f.to_local(HALIFAX);
        assert!(o.x.abs() < 1e-6 && o.y.abs() < 1e-6, "{o:?}");
        let back = f.to_geo(Local::default()).unwrap();
        assert!((back.lon - HALIFAX.lon).abs() < 1e-12 && (back.lat - HALIFAX.lat).abs() < 1e-12);
    }

    #[test]
    fn axes_point_east_and_north() {
        let f = LocalFrame::new(HALIFAX).unwrap();
        let e = f.to_local(LonLat {
            lon: HALIFAX.lon + 0.001,
            lat: HALIFAX.lat,
        });
        let n = f.to_local(LonLat {
            lon: HALIFAX.lon,
            lat: HALIFAX.lat + 0.001,
        });
        // 0.001° is 79.3 m of longitude and 111.1 m of latitude at 44.655° N.
        assert!((e.x - 79.3).abs() < 0.1 && e.y.abs() < 0.01, "{e:?}");
        assert!((n.y - 111.1).abs() < 0.1 && n.x.abs() < 1e-9, "{n:?}");
    }

    #[test]
    fn a_degree_is_the_mean_of_the_two_degrees() {
        let f = LocalFrame::new(HALIFAX).unwrap();
        let lat =
            f.to_local(LonLat {
                lon: HALIFAX.lon,
                lat: HALIFAX.lat + 0.01,
            })
            .y * 100.0;
        let lon =
            f.to_local(LonLat {
                lon: HALIFAX.lon + 0.01,
                lat: HALIFAX.lat,
            })
            .x * 100.0;
        let m = f.metres_per_degree();
        assert!((m - (lat * lon).sqrt()).abs() < 5.0, "{m} vs {lat} x {lon}");
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            LocalFrame::new(LonLat {
                lon: f64::NAN,
                lat: 0.0
            }),
            Err(FrameError::NotFinite)
        );
        assert_eq!(
            LocalFrame::new(LonLat {
                lon: 190.0,
                lat: 0.0
            }),
            Err(FrameError::BadReference)
        );
        let f = LocalFrame::new(HALIFAX).unwrap();
        assert_eq!(
            f.to_geo(Local {
                x: f64::INFINITY,
                y: 0.0
            }),
            Err(FrameError::NotFinite)
        );
        assert_eq!(
            f.to_geo(Local { x: 7.0e6, y: 0.0 }),
            Err(FrameError::OutsideTangentDisk)
        );
    }

    #[test]
    fn metres_whose_squares_overflow_are_outside_not_nan() {
        // 1e200² is infinite and ∞ − ∞ is NaN, which slipped past a `disc < 0` test.
        let f = LocalFrame::new(HALIFAX).unwrap();
        for (x, y) in [
            (0.0, 1e200),
            (1e200, 0.0),
            (-1e300, 1e300),
            (f64::MAX, f64::MAX),
        ] {
            assert_eq!(
                f.to_geo(Local { x, y }),
                Err(FrameError::OutsideTangentDisk),
                "{x} {y}"
            );
        }
    }

    proptest! {
        #[test]
        fn round_trip_within_200_km(
            lon0 in -180.0f64..180.0, lat0 in -80.0f64..80.0,
            dx in -200_000.0f64..200_000.0, dy in -200_000.0f64..200_000.0,
        ) {
            let f = LocalFrame::new(LonLat { lon: lon0, lat: lat0 }).unwrap();
            let g = f.to_geo(Local { x: dx, y: dy }).unwrap();
            let l = f.to_local(g);
            prop_assert!((l.x - dx).abs() < 1e-4 && (l.y - dy).abs() < 1e-4, "{l:?} vs {dx},{dy}");
            let back = f.to_geo(l).unwrap();
            let dlon = (back.lon - g.lon + 540.0) % 360.0 - 180.0;
            prop_assert!(dlon.abs() < 1e-9 && (back.lat - g.lat).abs() < 1e-9);
        }

        #[test]
        fn distances_match_geodesics_within_20_km(
            ax in -14_000.0f64..14_000.0, ay in -14_000.0f64..14_000.0,
            bx in -14_000.0f64..14_000.0, by in -14_000.0f64..14_000.0,
        ) {
            let f = LocalFrame::new(HALIFAX).unwrap();
            let a = f.to_geo(Local { x: ax, y: ay }).unwrap();
            let b = f.to_geo(Local { x: bx, y: by }).unwrap();
            let s: f64 = Geodesic::wgs84().inverse(a.lat, a.lon, b.lat, b.lon);
            let plane = ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt();
            prop_assume!(s > 1.0);
            prop_assert!(((plane - s) / s).abs() < 1e-5, "plane {plane} geodesic {s}");
        }
    }
}
