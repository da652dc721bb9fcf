//! A geographic box, `W,S,E,N` in degrees, as the commands take it.

use std::str::FromStr;

use geo::{Coord, Polygon, Rect};
use vnplv_interfaces::LonLat;

/// The widest box accepted, degrees on each side: the local frame stays within 150 ppm of the
/// geodesic distance across it, and the raster within memory.
pub const MAX_SPAN_DEG: f64 = 2.0;

/// A lon/lat box.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BBox {
    /// Western edge, degrees east.
    pub west: f64,
    /// Southern edge, degrees north.
    pub south: f64,
    /// Eastern edge, degrees east.
    pub east: f64,
    /// Northern edge, degrees north.
    pub north: f64,
}

/// Why a box was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BBoxError {
    /// Not four comma-separated numbers.
    #[error("box must be four numbers W,S,E,N (got {0:?})")]
    Format(String),
    /// Not west < east and south < north.
    #[error("box must have west < east and south < north")]
    Order,
    /// Outside [−180, 180] × [−89, 89].
    #[error("box must lie within longitude -180..180 and latitude -89..89")]
    OutOfRange,
    /// Wider than [`MAX_SPAN_DEG`].
    #[error("box is wider than {MAX_SPAN_DEG} degrees on a side")]
    TooLarge,
    /// A box of data off the globe: outside [−180, 180] × [−90, 90].
    #[error("box must lie within longitude -180..180 and latitude -90..90")]
    OffGlobe,
}

impl FromStr for BBox {
    type Err = BBoxError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: Vec<f64> = s
            .split(',')
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| BBoxError::Format(s.to_string()))?;
        let [west, south, east, north] = v[..] else {
            return Err(BBoxError::Format(s.to_string()));
        };
        BBox::new(west, south, east, north)
    }
}

impl BBox {
    /// A checked box.
    pub fn new(west: f64, south: f64, east: f64, north: f64) -> Result<Self, BBoxError> {
        if ![west, south, east, north].iter().all(|v| v.is_finite()) {
            return Err(BBoxError::Format(format!("{west},{south},{east},{north}")));
        }
        if west.abs() > 180.0 || east.abs() > 180.0 || south.abs() > 89.0 || north.abs() > 89.0 {
            return Err(BBoxError::OutOfRange);
        }
        if !(west < east && south < north) {
            return Err(BBoxError::Order);
        }
        if east - west > MAX_SPAN_DEG || north - south > MAX_SPAN_DEG {
            return Err(BBoxError::TooLarge);
        }
        Ok(Self {
            west,
            south,
            east,
            north,
        })
    }

    /// The box as `[west, south, east, north]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.west, self.south, self.east, self.north]
    }

    /// The same box from `[west, south, east, north]`.
    pub fn from_array(a: [f64; 4]) -> Result<Self, BBoxError> {
        BBox::new(a[0], a[1], a[2], a[3])
    }

    /// A box that data cover (a land layer's `coverage`, its polygons' extent): of any size,
    /// and to the poles, where [`BBox::new`] is for the box of one map.
    pub fn covered(a: [f64; 4]) -> Result<Self, BBoxError> {
        let [west, south, east, north] = a;
        if !a.iter().all(|v| v.is_finite()) {
            return Err(BBoxError::Format(format!("{west},{south},{east},{north}")));
        }
        if west.abs() > 180.0 || east.abs() > 180.0 || south.abs() > 90.0 || north.abs() > 90.0 {
            return Err(BBoxError::OffGlobe);
        }
        if !(west < east && south < north) {
            return Err(BBoxError::Order);
        }
        Ok(Self {
            west,
            south,
            east,
            north,
        })
    }

    /// The centre, where a map's local frame is tangent.
    pub fn centre(self) -> LonLat {
        LonLat {
            lon: (self.west + self.east) / 2.0,
            lat: (self.south + self.north) / 2.0,
        }
    }

    /// Whether the point lies in the box (edges included).
    pub fn contains(self, p: LonLat) -> bool {
        p.lon >= self.west && p.lon <= self.east && p.lat >= self.south && p.lat <= self.north
    }

    /// Whether `o` lies inside this box (edges included).
    pub fn holds(self, o: BBox) -> bool {
        self.west <= o.west && o.east <= self.east && self.south <= o.south && o.north <= self.north
    }

    /// Whether the two boxes share any point.
    pub fn intersects(self, o: BBox) -> bool {
        self.west <= o.east && o.west <= self.east && self.south <= o.north && o.south <= self.north
    }

    /// The box grown by `deg` on every side (not checked against the limits).
    pub fn padded(self, deg: f64) -> BBox {
        BBox {
            west: self.west - deg,
            south: self.south - deg,
            east: self.east + deg,
            north: self.north + deg,
        }
    }

    /// The box grown by `deg` on every side, kept within the longitudes and latitudes
    /// [`BBox::new`] accepts (not its span: a padded box may be wider), its sides rounded to
    /// 1e-7° (44.58 − 0.02 is 44.559999999999995 otherwise).
    pub fn padded_within_globe(self, deg: f64) -> BBox {
        let p = self.padded(deg);
        let r = |v: f64| (v * 1e7).round() / 1e7;
        BBox {
            west: r(p.west.max(-180.0)),
            south: r(p.south.max(-89.0)),
            east: r(p.east.min(180.0)),
            north: r(p.north.min(89.0)),
        }
    }

    /// The box as a polygon, for clipping.
    pub fn to_polygon(self) -> Polygon<f64> {
        Rect::new(
            Coord {
                x: self.west,
                y: self.south,
            },
            Coord {
                x: self.east,
                y: self.north,
            },
        )
        .to_polygon()
    }
}

impl std::fmt::Display for BBox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{},{},{},{}",
            self.west, self.south, self.east, self.north
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_padded_box_stays_on_the_globe_and_in_round_degrees() {
        let b = BBox::new(179.99, 88.99, 180.0, 89.0).unwrap();
        let p = b.padded_within_globe(0.02);
        assert_eq!(p.to_array(), [179.97, 88.97, 180.0, 89.0]);
        assert!(BBox::from_array(p.to_array()).is_ok());
        let wide = BBox::new(-64.5, 44.0, -62.5, 45.5)
            .unwrap()
            .padded_within_globe(0.02);
        assert_eq!(BBox::from_array(wide.to_array()), Err(BBoxError::TooLarge));
        assert_eq!(BBox::covered(wide.to_array()), Ok(wide));
        let h = BBox::new(-63.69, 44.58, -63.49, 44.73).unwrap();
        assert_eq!(
            h.padded_within_globe(0.02).to_array(),
            [-63.71, 44.56, -63.47, 44.75]
        );
    }

    #[test]
    fn parses_and_checks() {
        let b: BBox = "-63.69,44.58,-63.49,44.73".parse().unwrap();
        assert_eq!(b.to_array(), [-63.69, 44.58, -63.49, 44.73]);
        assert!((b.centre().lon + 63.59).abs() < 1e-12);
        assert!(matches!("1,2,3".parse::<BBox>(), Err(BBoxError::Format(_))));
        assert!(matches!(
            "a,2,3,4".parse::<BBox>(),
            Err(BBoxError::Format(_))
        ));
        assert_eq!("3,2,1,4".parse::<BBox>(), Err(BBoxError::Order));
        assert_eq!("0,0,181,1".parse::<BBox>(), Err(BBoxError::OutOfRange));
        assert_eq!("0,0,5,1".parse::<BBox>(), Err(BBoxError::TooLarge));
        assert!(matches!(
            "0,0,NaN,1".parse::<BBox>(),
            Err(BBoxError::Format(_))
        ));
    }

    #[test]
    fn a_covered_box_may_span_the_globe_but_not_leave_it() {
        assert!(BBox::covered([-180.0, -90.0, 180.0, 90.0]).is_ok());
        assert_eq!(
            BBox::covered([-180.0, -90.5, 180.0, 90.0]),
            Err(BBoxError::OffGlobe)
        );
        assert_eq!(BBox::covered([1.0, 0.0, 1.0, 1.0]), Err(BBoxError::Order));
        assert!(matches!(
            BBox::covered([f64::NAN, 0.0, 1.0, 1.0]),
            Err(BBoxError::Format(_))
        ));
    }
}
