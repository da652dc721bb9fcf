//! The `map.bin` format: a land raster in the local frame, readable in place.
//!
//! # Spec (version 1)
//!
//! A file is a 96-byte header followed by the payload. All numbers are little-endian; floats
//! are IEEE 754.
//!
//! | offset | size | type | field | rule |
//! | ---: | ---: | --- | --- | --- |
//! | 0 | 8 | `[u8; 8]` | magic | `VNPLVMAP` |
//! | 8 | 2 | `u16` | version | `1` |
//! | 10 | 2 | `u16` | header length | `96` |
//! | 12 | 4 | `u32` | flags | `0` (reserved) |
//! | 16 | 8 | `f64` | reference longitude | degrees, \|lon\| ≤ 180; the [`LocalFrame`](crate::LocalFrame) is tangent here |
//! | 24 | 8 | `f64` | reference latitude | degrees, \|lat\| ≤ 89.9 |
//! | 32 | 32 | `[f64; 4]` | box west, south, east, north | degrees, west < east, south < north |
//! | 64 | 4 | `f32` | grid origin x | metres east of the reference, finite: the grid's south-west corner |
//! | 68 | 4 | `f32` | grid origin y | metres north of the reference, finite |
//! | 72 | 4 | `f32` | cell size | metres, finite, > 0 |
//! | 76 | 4 | `u32` | width | columns, 1 ..= 32768 |
//! | 80 | 4 | `u32` | height | rows, 1 ..= 32768 |
//! | 84 | 4 | `u32` | payload length | `height × ⌈width / 8⌉` |
//! | 88 | 4 | `u32` | reserved | `0` |
//! | 92 | 4 | `u32` | checksum | CRC-32 ([`crate::checksum`]) of bytes 0..92 then the payload |
//!
//! The payload is the bit grid, one row after another from the southernmost (row 0) to the
//! northernmost; each row is `⌈width / 8⌉` bytes, column `c` in bit `c % 8` (least significant
//! first) of byte `c / 8`; bits past `width` are zero (a reader refuses a row with one set). A set bit is land, including the safety
//! buffer around it; a clear bit is navigable water. Cell `(c, r)` covers
//! `[x0 + c·s, x0 + (c+1)·s) × [y0 + r·s, y0 + (r+1)·s)` in metres, and its bit is set when
//! any part of that square is (buffered) land: a clear cell is water throughout, so a segment
//! whose cells are all clear touches no land at all. Everything off the grid is land.
//!
//! The file is exactly header + payload: a reader rejects a shorter file as truncated and a
//! longer one as oversized, so a file that was cut or appended to is never half-trusted.

use crate::LonLat;
use crate::checksum::crc32;
use crate::le_bytes::{f32_at, f64_at, u16_at, u32_at};

/// The first eight bytes of every `map.bin`.
pub const MAGIC: [u8; 8] = *b"VNPLVMAP";
/// The version this crate writes and reads.
pub const VERSION: u16 = 1;
/// Header length in bytes.
pub const HEADER_LEN: usize = 96;
/// Largest width or height, in cells: 32768 × 32768 bits is a 128 MiB payload, far past any
/// harbour, and it keeps every cell index inside `i32`.
pub const MAX_DIM: u32 = 32_768;
/// Offset of the checksum field; the checksum covers everything before it, then the payload.
const CRC_AT: usize = 92;

/// The decoded header of a `map.bin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapHeader {
    /// Where the local frame is tangent.
    pub reference: LonLat,
    /// The geographic box the map was built for: west, south, east, north, degrees.
    pub bbox: [f64; 4],
    /// The grid's south-west corner, metres in the local frame.
    pub origin: [f32; 2],
    /// Side of a square cell, metres.
    pub cell_m: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// A header whose fields break the spec's rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapHeaderError {
    /// The reference point is not finite or has |lat| > 89.9° or |lon| > 180°.
    BadReference,
    /// The box is not finite or not ordered (west < east, south < north).
    BadBox,
    /// The grid origin is not finite.
    BadOrigin,
    /// The cell size is not a finite positive number.
    BadCellSize,
    /// Width or height is 0 or above [`MAX_DIM`].
    BadDimensions,
}

impl core::fmt::Display for MapHeaderError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            MapHeaderError::BadReference => "reference point out of range",
            MapHeaderError::BadBox => "box is not finite or not ordered west<east, south<north",
            MapHeaderError::BadOrigin => "grid origin is not finite",
            MapHeaderError::BadCellSize => "cell size must be finite and positive",
            MapHeaderError::BadDimensions => "width and height must be 1..=32768",
        })
    }
}

impl core::error::Error for MapHeaderError {}

/// Why bytes are not a valid `map.bin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapDecodeError {
    /// Fewer bytes than the header, or than header + payload, need.
    Truncated {
        /// Bytes the file must have.
        needed: usize,
        /// Bytes it has.
        got: usize,
    },
    /// More bytes than header + payload.
    Oversized {
        /// Bytes the file must have.
        expected: usize,
        /// Bytes it has.
        got: usize,
    },
    /// The first eight bytes are not [`MAGIC`].
    BadMagic,
    /// A version this reader does not know.
    UnsupportedVersion(u16),
    /// The header-length field is not [`HEADER_LEN`].
    BadHeaderLength(u16),
    /// A reserved field is not zero.
    ReservedNotZero,
    /// A header field breaks its rule.
    BadHeader(MapHeaderError),
    /// The payload-length field disagrees with width and height.
    BadPayloadLength {
        /// What width and height imply.
        expected: u32,
        /// What the field says.
        stored: u32,
    },
    /// The stored checksum is not the checksum of the bytes.
    BadChecksum {
        /// The checksum field.
        stored: u32,
        /// The checksum of the bytes read.
        computed: u32,
    },
    /// A bit past `width` is set, in this row: one grid would otherwise have many files.
    PaddingNotZero {
        /// The row, from the south.
        row: u32,
    },
}

impl core::fmt::Display for MapDecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MapDecodeError::Truncated { needed, got } => {
                write!(f, "map.bin truncated: {got} bytes, needs {needed}")
            }
            MapDecodeError::Oversized { expected, got } => {
                write!(f, "map.bin oversized: {got} bytes, expected {expected}")
            }
            MapDecodeError::BadMagic => f.write_str("not a map.bin (bad magic)"),
            MapDecodeError::UnsupportedVersion(v) => {
                write!(
                    f,
                    "map.bin version {v} is not supported (this reader knows {VERSION})"
                )
            }
            MapDecodeError::BadHeaderLength(n) => {
                write!(f, "map.bin header length {n}, expected {HEADER_LEN}")
            }
            MapDecodeError::ReservedNotZero => f.write_str("map.bin reserved field is not zero"),
            MapDecodeError::BadHeader(e) => write!(f, "map.bin header: {e}"),
            MapDecodeError::BadPayloadLength { expected, stored } => {
                write!(f, "map.bin payload length {stored}, grid needs {expected}")
            }
            MapDecodeError::BadChecksum { stored, computed } => write!(
                f,
                "map.bin checksum mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            MapDecodeError::PaddingNotZero { row } => {
                write!(f, "map.bin row {row} has a bit set past the grid's width")
            }
        }
    }
}

impl core::error::Error for MapDecodeError {}

impl From<MapHeaderError> for MapDecodeError {
    fn from(e: MapHeaderError) -> Self {
        MapDecodeError::BadHeader(e)
    }
}

impl MapHeader {
    /// Bytes of one payload row.
    pub const fn row_stride(&self) -> usize {
        (self.width as usize).div_ceil(8)
    }

    /// Bytes of the payload. Cannot overflow for a header that passed [`MapHeader::validate`].
    pub const fn payload_len(&self) -> usize {
        self.row_stride() * self.height as usize
    }

    /// Checks every field against the spec's rules.
    pub fn validate(&self) -> Result<(), MapHeaderError> {
        let r = self.reference;
        if !(r.lon.is_finite() && r.lat.is_finite() && r.lon.abs() <= 180.0 && r.lat.abs() <= 89.9)
        {
            return Err(MapHeaderError::BadReference);
        }
        let [w, s, e, n] = self.bbox;
        if !(self.bbox.iter().all(|v| v.is_finite()) && w < e && s < n) {
            return Err(MapHeaderError::BadBox);
        }
        if !(self.origin[0].is_finite() && self.origin[1].is_finite()) {
            return Err(MapHeaderError::BadOrigin);
        }
        if !(self.cell_m.is_finite() && self.cell_m > 0.0) {
            return Err(MapHeaderError::BadCellSize);
        }
        if self.width == 0 || self.height == 0 || self.width > MAX_DIM || self.height > MAX_DIM {
            return Err(MapHeaderError::BadDimensions);
        }
        Ok(())
    }

    /// The 96 header bytes for this header and `payload`, checksum included.
    ///
    /// `payload` must be the grid's bits laid out as the spec says; a payload of the wrong
    /// length is refused so that no file written here can fail to decode.
    pub fn encode(&self, payload: &[u8]) -> Result<[u8; HEADER_LEN], MapEncodeError> {
        self.validate().map_err(MapEncodeError::BadHeader)?;
        if payload.len() != self.payload_len() {
            return Err(MapEncodeError::PayloadLength {
                expected: self.payload_len(),
                got: payload.len(),
            });
        }
        let mut h = [0u8; HEADER_LEN];
        h[0..8].copy_from_slice(&MAGIC);
        h[8..10].copy_from_slice(&VERSION.to_le_bytes());
        h[10..12].copy_from_slice(&(HEADER_LEN as u16).to_le_bytes());
        h[16..24].copy_from_slice(&self.reference.lon.to_le_bytes());
        h[24..32].copy_from_slice(&self.reference.lat.to_le_bytes());
        for (i, v) in self.bbox.iter().enumerate() {
            h[32 + 8 * i..40 + 8 * i].copy_from_slice(&v.to_le_bytes());
        }
        h[64..68].copy_from_slice(&self.origin[0].to_le_bytes());
        h[68..72].copy_from_slice(&self.origin[1].to_le_bytes());
        h[72..76].copy_from_slice(&self.cell_m.to_le_bytes());
        h[76..80].copy_from_slice(&self.width.to_le_bytes());
        h[80..84].copy_from_slice(&self.height.to_le_bytes());
        // Fits: validate() bounds the payload at 128 MiB.
        h[84..88].copy_from_slice(&(self.payload_len() as u32).to_le_bytes());
        let crc = crc32(&[&h[..CRC_AT], payload]);
        h[CRC_AT..].copy_from_slice(&crc.to_le_bytes());
        Ok(h)
    }

    /// Decodes and checks the header and payload of a whole file; returns the header and the
    /// payload slice borrowed from `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<(MapHeader, &[u8]), MapDecodeError> {
        let Some(h) = bytes.first_chunk::<HEADER_LEN>() else {
            return Err(MapDecodeError::Truncated {
                needed: HEADER_LEN,
                got: bytes.len(),
            });
        };
        if h[0..8] != MAGIC {
            return Err(MapDecodeError::BadMagic);
        }
        let version = u16_at(h, 8);
        if version != VERSION {
            return Err(MapDecodeError::UnsupportedVersion(version));
        }
        let header_len = u16_at(h, 10);
        if usize::from(header_len) != HEADER_LEN {
            return Err(MapDecodeError::BadHeaderLength(header_len));
        }
        if u32_at(h, 12) != 0 || u32_at(h, 88) != 0 {
            return Err(MapDecodeError::ReservedNotZero);
        }
        let header = MapHeader {
            reference: LonLat {
                lon: f64_at(h, 16),
                lat: f64_at(h, 24),
            },
            bbox: [f64_at(h, 32), f64_at(h, 40), f64_at(h, 48), f64_at(h, 56)],
            origin: [f32_at(h, 64), f32_at(h, 68)],
            cell_m: f32_at(h, 72),
            width: u32_at(h, 76),
            height: u32_at(h, 80),
        };
        header.validate()?;
        let expected = header.payload_len();
        let stored = u32_at(h, 84);
        if stored as usize != expected {
            return Err(MapDecodeError::BadPayloadLength {
                expected: expected as u32,
                stored,
            });
        }
        let total = HEADER_LEN + expected;
        if bytes.len() < total {
            return Err(MapDecodeError::Truncated {
                needed: total,
                got: bytes.len(),
            });
        }
        if bytes.len() > total {
            return Err(MapDecodeError::Oversized {
                expected: total,
                got: bytes.len(),
            });
        }
        let payload = &bytes[HEADER_LEN..];
        let stored = u32_at(h, CRC_AT);
        let computed = crc32(&[&h[..CRC_AT], payload]);
        if stored != computed {
            return Err(MapDecodeError::BadChecksum { stored, computed });
        }
        let used_bits = header.width % 8;
        if used_bits != 0 {
            let stride = header.width.div_ceil(8) as usize;
            let padded = payload
                .chunks_exact(stride)
                .position(|row| row.last().is_some_and(|&b| b >> used_bits != 0));
            if let Some(row) = padded {
                return Err(MapDecodeError::PaddingNotZero { row: row as u32 });
            }
        }
        Ok((header, payload))
    }
}

/// Why a header could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapEncodeError {
    /// A header field breaks its rule.
    BadHeader(MapHeaderError),
    /// The payload is not `height × ⌈width / 8⌉` bytes.
    PayloadLength {
        /// What width and height imply.
        expected: usize,
        /// What was given.
        got: usize,
    },
}

impl core::fmt::Display for MapEncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MapEncodeError::BadHeader(e) => write!(f, "cannot encode map header: {e}"),
            MapEncodeError::PayloadLength { expected, got } => {
                write!(f, "map payload is {got} bytes, the grid needs {expected}")
            }
        }
    }
}

impl core::error::Error for MapEncodeError {}

/// The checksum field of a file that [`MapHeader::decode`] accepted (0 for a shorter slice).
pub(crate) fn stored_checksum(bytes: &[u8]) -> u32 {
    bytes
        .first_chunk::<HEADER_LEN>()
        .map_or(0, |h| u32_at(h, CRC_AT))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn header() -> MapHeader {
        MapHeader {
            reference: LonLat {
                lon: -63.59,
                lat: 44.655,
            },
            bbox: [-63.69, 44.58, -63.49, 44.73],
            origin: [-100.0, -40.0],
            cell_m: 20.0,
            width: 10,
            height: 3,
        }
    }

    /// Three rows of ten cells; land in row 0 column 0 and row 2 column 9.
    fn payload() -> [u8; 6] {
        [0b0000_0001, 0, 0, 0, 0, 0b0000_0010]
    }

    fn file() -> [u8; HEADER_LEN + 6] {
        let mut f = [0u8; HEADER_LEN + 6];
        f[..HEADER_LEN].copy_from_slice(&header().encode(&payload()).unwrap());
        f[HEADER_LEN..].copy_from_slice(&payload());
        f
    }

    #[test]
    fn header_bytes_are_exactly_the_spec() {
        let h = header().encode(&payload()).unwrap();
        assert_eq!(&h[0..8], b"VNPLVMAP");
        assert_eq!(h[8..10], [1, 0]);
        assert_eq!(h[10..12], [96, 0]);
        assert_eq!(h[12..16], [0; 4]);
        assert_eq!(h[16..24], (-63.59f64).to_le_bytes());
        assert_eq!(h[24..32], 44.655f64.to_le_bytes());
        assert_eq!(h[32..40], (-63.69f64).to_le_bytes());
        assert_eq!(h[56..64], 44.73f64.to_le_bytes());
        assert_eq!(h[64..68], [0x00, 0x00, 0xC8, 0xC2]); // -100.0f32
        assert_eq!(h[68..72], [0x00, 0x00, 0x20, 0xC2]); // -40.0f32
        assert_eq!(h[72..76], [0x00, 0x00, 0xA0, 0x41]); // 20.0f32
        assert_eq!(h[76..80], [10, 0, 0, 0]);
        assert_eq!(h[80..84], [3, 0, 0, 0]);
        assert_eq!(h[84..88], [6, 0, 0, 0]); // 3 rows × 2 bytes
        assert_eq!(h[88..92], [0; 4]);
        assert_eq!(
            u32::from_le_bytes([h[92], h[93], h[94], h[95]]),
            crc32(&[&h[..92], &payload()])
        );
    }

    #[test]
    fn decodes_what_it_encodes() {
        let f = file();
        let (h, p) = MapHeader::decode(&f).unwrap();
        assert_eq!(h, header());
        assert_eq!(p, &payload());
    }

    #[test]
    fn rejects_each_malformation_with_its_error() {
        let f = file();
        assert_eq!(
            MapHeader::decode(&f[..50]),
            Err(MapDecodeError::Truncated {
                needed: 96,
                got: 50
            })
        );
        assert_eq!(
            MapHeader::decode(&f[..100]),
            Err(MapDecodeError::Truncated {
                needed: 102,
                got: 100
            })
        );
        let mut long = [0u8; HEADER_LEN + 7];
        long[..HEADER_LEN + 6].copy_from_slice(&f);
        assert_eq!(
            MapHeader::decode(&long),
            Err(MapDecodeError::Oversized {
                expected: 102,
                got: 103
            })
        );
        let mut m = f;
        m[0] = b'X';
        assert_eq!(MapHeader::decode(&m), Err(MapDecodeError::BadMagic));
        let mut m = f;
        m[8] = 2;
        assert_eq!(
            MapHeader::decode(&m),
            Err(MapDecodeError::UnsupportedVersion(2))
        );
        let mut m = f;
        m[10] = 64;
        assert_eq!(
            MapHeader::decode(&m),
            Err(MapDecodeError::BadHeaderLength(64))
        );
        let mut m = f;
        m[88] = 1;
        assert_eq!(MapHeader::decode(&m), Err(MapDecodeError::ReservedNotZero));
        let mut m = f;
        m[76..80].copy_from_slice(&0u32.to_le_bytes());
        assert_eq!(
            MapHeader::decode(&m),
            Err(MapDecodeError::BadHeader(MapHeaderError::BadDimensions))
        );
        let mut m = f;
        m[72..76].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(
            MapHeader::decode(&m),
            Err(MapDecodeError::BadHeader(MapHeaderError::BadCellSize))
        );
        let mut m = f;
        m[84] = 7;
        assert_eq!(
            MapHeader::decode(&m),
            Err(MapDecodeError::BadPayloadLength {
                expected: 6,
                stored: 7
            })
        );
        let mut m = f;
        m[HEADER_LEN + 2] ^= 0x10;
        assert!(matches!(
            MapHeader::decode(&m),
            Err(MapDecodeError::BadChecksum { .. })
        ));
    }

    #[test]
    fn a_bit_past_the_width_is_refused_though_the_checksum_covers_it() {
        for (byte, bit) in [(1, 2), (5, 7), (3, 4)] {
            let mut p = payload();
            p[byte] |= 1 << bit;
            let mut f = file();
            f[..HEADER_LEN].copy_from_slice(&header().encode(&p).unwrap());
            f[HEADER_LEN..].copy_from_slice(&p);
            let row = (byte / 2) as u32;
            assert_eq!(
                MapHeader::decode(&f),
                Err(MapDecodeError::PaddingNotZero { row })
            );
        }
        // Column 9 is the last in the grid, not padding.
        let mut p = payload();
        p[3] |= 0b10;
        let mut f = file();
        f[..HEADER_LEN].copy_from_slice(&header().encode(&p).unwrap());
        f[HEADER_LEN..].copy_from_slice(&p);
        assert!(MapHeader::decode(&f).is_ok());
    }

    #[test]
    fn encode_refuses_a_payload_of_the_wrong_length() {
        assert_eq!(
            header().encode(&[0; 5]),
            Err(MapEncodeError::PayloadLength {
                expected: 6,
                got: 5
            })
        );
        let mut h = header();
        h.bbox = [1.0, 0.0, 0.0, 1.0];
        assert_eq!(
            h.encode(&payload()),
            Err(MapEncodeError::BadHeader(MapHeaderError::BadBox))
        );
    }

    #[test]
    fn every_single_bit_flip_is_caught() {
        let f = file();
        for byte in 0..f.len() {
            for bit in 0..8 {
                let mut m = f;
                m[byte] ^= 1 << bit;
                assert!(MapHeader::decode(&m).is_err(), "flip {byte}:{bit} accepted");
            }
        }
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = MapHeader::decode(&bytes);
        }

        #[test]
        fn arbitrary_bytes_behind_a_valid_magic_never_panic(
            tail in proptest::collection::vec(any::<u8>(), 0..400),
        ) {
            let mut bytes = file().to_vec();
            bytes.truncate(12);
            bytes.extend_from_slice(&tail);
            let _ = MapHeader::decode(&bytes);
        }

        /// Past the checksum: fields set to any bytes, the file resealed, as a writer with a
        /// bug (or a hostile one) would make it.
        #[test]
        fn resealed_files_with_any_fields_never_panic_and_decode_only_to_valid_headers(
            edits in proptest::collection::vec((12usize..HEADER_LEN + 6, any::<u8>()), 1..6),
        ) {
            let mut f = file();
            for (at, v) in edits {
                f[at] = v;
            }
            let crc = crc32(&[&f[..CRC_AT], &f[HEADER_LEN..]]);
            f[CRC_AT..HEADER_LEN].copy_from_slice(&crc.to_le_bytes());
            if let Ok((h, p)) = MapHeader::decode(&f) {
                prop_assert_eq!(h.validate(), Ok(()));
                prop_assert_eq!(p.len(), h.payload_len());
            }
        }
    }
}
