//! The weights blob: a Q-network's tensors for a target without std, readable in place.
//!
//! ONNX is the exchange format of policies, but parsing protobuf needs a heap; the blob carries
//! the same tensors, converted offline, with a versioned header and a checksum like every file
//! the onboard core reads. [`WeightsFile::from_bytes`] checks the whole file and then lends
//! tensors out of the caller's bytes without copying.
//!
//! # Spec (version 2)
//!
//! A 32-byte header, a tensor table, then the tensors' data. Little-endian throughout.
//!
//! | offset | size | type | field | rule |
//! | ---: | ---: | --- | --- | --- |
//! | 0 | 8 | `[u8; 8]` | magic | `VNPLVWTS` |
//! | 8 | 2 | `u16` | version | `2` (a reader also takes `1`, whose field 12 is always `0`) |
//! | 10 | 2 | `u16` | header length | `32` |
//! | 12 | 4 | `u32` | family parameter | [`FAMILY_VNPLV_CONV`]: the bits of the network's [view layout](crate::local_view::ViewLayout), 0 ..= 7 (0: the v1 snapshot view); [`FAMILY_VVN_MLP`]: `0` |
//! | 16 | 4 | `u32` | network family | [`FAMILY_VNPLV_CONV`] or [`FAMILY_VVN_MLP`] |
//! | 20 | 4 | `u32` | tensor count `t` | 1 ..= [`MAX_TENSORS`] |
//! | 24 | 4 | `u32` | payload length | `32 · t` + 4 × the tensors' element counts |
//! | 28 | 4 | `u32` | checksum | CRC-32 ([`crate::checksum`]) of bytes 0..28 then the payload |
//!
//! The payload starts with `t` records of [`RECORD_LEN`] = 32 bytes:
//!
//! | offset | size | type | field | rule |
//! | ---: | ---: | --- | --- | --- |
//! | 0 | 12 | `[u8; 12]` | name | ASCII `[a-z0-9._]`, at least one byte, NUL-padded |
//! | 12 | 1 | `u8` | rank `k` | 1 ..= [`MAX_RANK`] |
//! | 13 | 3 | `[u8; 3]` | reserved | `0` |
//! | 16 | 16 | `[u32; 4]` | dims | the first `k` are ≥ 1, the rest 0 |
//!
//! Then each tensor's elements in record order, row-major `f32`, all finite. Every element
//! starts at a multiple of 4 from the start of the file. Names are unique.
//!
//! The file is exactly header + payload; anything shorter is truncated, longer oversized.
//!
//! ```
//! use vnplv_interfaces::weights_file::{encode, encoded_len, TensorRef, WeightsFile, FAMILY_VVN_MLP};
//! let w = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0];
//! let tensors = [TensorRef { name: "fc.w", dims: &[2, 3], data: &w }];
//! let mut buf = [0u8; 128];
//! let n = encode(FAMILY_VVN_MLP, 0, &tensors, &mut buf).unwrap();
//! assert_eq!(n, encoded_len(&tensors).unwrap());
//! let file = WeightsFile::from_bytes(&buf[..n]).unwrap();
//! let t = file.tensor("fc.w").unwrap();
//! assert_eq!(t.dims(), &[2, 3]);
//! assert_eq!(t.get(4), Some(5.0));
//! assert!(WeightsFile::from_bytes(&buf[..n - 1]).is_err());
//! ```

use crate::checksum::crc32;
use crate::le_bytes::u32_at;

/// The first eight bytes of every weights blob.
pub const MAGIC: [u8; 8] = *b"VNPLVWTS";
/// The version this crate writes (it also reads version 1, whose family parameter is 0).
pub const VERSION: u16 = 2;
/// Header length in bytes.
pub const HEADER_LEN: usize = 32;
/// Bytes of one tensor record.
pub const RECORD_LEN: usize = 32;
/// Bytes of a tensor name.
pub const NAME_LEN: usize = 12;
/// Most tensors a blob holds.
pub const MAX_TENSORS: u32 = 64;
/// Highest tensor rank.
pub const MAX_RANK: usize = 4;
/// Most elements in one blob (64 Mi floats, 256 MiB): keeps every offset inside `u32`.
pub const MAX_ELEMENTS: u64 = 1 << 26;
/// Family of the VNPLV convolutional network over the local view.
pub const FAMILY_VNPLV_CONV: u32 = 1;
/// Family of the VVN multilayer perceptron over four coordinates.
pub const FAMILY_VVN_MLP: u32 = 2;
const CRC_AT: usize = 28;

/// Why bytes are not a valid weights blob.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightsDecodeError {
    /// Fewer bytes than the header, or header + payload, need.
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
    /// A reserved field or byte is not zero.
    ReservedNotZero,
    /// The family is none this crate knows.
    UnknownFamily(u32),
    /// The family parameter is none the family knows.
    UnknownParameter {
        /// The family.
        family: u32,
        /// Its parameter.
        parameter: u32,
    },
    /// The tensor count is 0 or above [`MAX_TENSORS`].
    BadTensorCount(u32),
    /// A record breaks its rules (name, rank, dims, or the element total).
    BadRecord {
        /// Index of the record.
        index: u32,
    },
    /// Two records share a name.
    DuplicateName {
        /// Index of the second record.
        index: u32,
    },
    /// The payload-length field disagrees with the records.
    BadPayloadLength {
        /// What the records imply.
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
    /// A tensor holds a NaN or an infinity.
    NotFinite {
        /// Index of the tensor.
        index: u32,
    },
}

impl core::fmt::Display for WeightsDecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Truncated { needed, got } => {
                write!(f, "weights blob truncated: {got} bytes, needs {needed}")
            }
            Self::Oversized { expected, got } => {
                write!(
                    f,
                    "weights blob oversized: {got} bytes, expected {expected}"
                )
            }
            Self::BadMagic => f.write_str("not a weights blob (bad magic)"),
            Self::UnsupportedVersion(v) => write!(
                f,
                "weights blob version {v} is not supported (this reader knows {VERSION})"
            ),
            Self::BadHeaderLength(n) => {
                write!(f, "weights blob header length {n}, expected {HEADER_LEN}")
            }
            Self::ReservedNotZero => f.write_str("weights blob reserved field is not zero"),
            Self::UnknownFamily(v) => write!(f, "weights blob network family {v} is unknown"),
            Self::UnknownParameter { family, parameter } => write!(
                f,
                "weights blob network family {family} has no parameter {parameter} (a VNPLV view layout is 0..=7)"
            ),
            Self::BadTensorCount(n) => {
                write!(
                    f,
                    "weights blob holds {n} tensors, must be 1..={MAX_TENSORS}"
                )
            }
            Self::BadRecord { index } => {
                write!(f, "weights blob tensor record {index} is malformed")
            }
            Self::DuplicateName { index } => {
                write!(f, "weights blob tensor record {index} repeats a name")
            }
            Self::BadPayloadLength { expected, stored } => write!(
                f,
                "weights blob payload length {stored}, records need {expected}"
            ),
            Self::BadChecksum { stored, computed } => write!(
                f,
                "weights blob checksum mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            Self::NotFinite { index } => {
                write!(f, "weights blob tensor {index} holds a NaN or infinity")
            }
        }
    }
}

impl core::error::Error for WeightsDecodeError {}

/// Why tensors could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightsEncodeError {
    /// The family is none this crate knows.
    UnknownFamily(u32),
    /// The family parameter is none the family knows.
    UnknownParameter {
        /// The family.
        family: u32,
        /// Its parameter.
        parameter: u32,
    },
    /// No tensors, or more than [`MAX_TENSORS`].
    BadTensorCount(usize),
    /// A tensor's name, rank, dims or data length breaks the spec.
    BadTensor {
        /// Index of the tensor.
        index: usize,
    },
    /// Two tensors share a name.
    DuplicateName {
        /// Index of the second.
        index: usize,
    },
    /// A tensor holds a NaN or an infinity.
    NotFinite {
        /// Index of the tensor.
        index: usize,
    },
    /// The output buffer is too small.
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
}

impl core::fmt::Display for WeightsEncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::UnknownFamily(v) => write!(f, "network family {v} is unknown"),
            Self::UnknownParameter { family, parameter } => {
                write!(f, "network family {family} has no parameter {parameter}")
            }
            Self::BadTensorCount(n) => write!(f, "{n} tensors, must be 1..={MAX_TENSORS}"),
            Self::BadTensor { index } => {
                write!(
                    f,
                    "tensor {index}: name, rank, dims or data length breaks the spec"
                )
            }
            Self::DuplicateName { index } => write!(f, "tensor {index} repeats a name"),
            Self::NotFinite { index } => write!(f, "tensor {index} holds a NaN or infinity"),
            Self::BufferTooSmall { needed, got } => {
                write!(f, "weights blob needs {needed} bytes, buffer holds {got}")
            }
        }
    }
}

impl core::error::Error for WeightsEncodeError {}

/// A tensor to encode.
#[derive(Debug, Clone, Copy)]
pub struct TensorRef<'a> {
    /// Name, ASCII `[a-z0-9._]`, 1..=12 bytes.
    pub name: &'a str,
    /// Dimensions, 1..=4 of them, each ≥ 1.
    pub dims: &'a [u32],
    /// Row-major elements; as many as the dims' product.
    pub data: &'a [f32],
}

/// A tensor lent from a decoded blob.
#[derive(Debug, Clone, Copy)]
pub struct TensorView<'a> {
    name: &'a [u8],
    dims: [u32; MAX_RANK],
    rank: usize,
    data: &'a [u8],
}

impl<'a> TensorView<'a> {
    /// The name's bytes, without padding.
    pub fn name(&self) -> &'a [u8] {
        self.name
    }

    /// The dimensions.
    pub fn dims(&self) -> &[u32] {
        &self.dims[..self.rank]
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.data.len() / 4
    }

    /// Whether the tensor has no elements (never, for a decoded blob).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Element `k` in row-major order.
    pub fn get(&self, k: usize) -> Option<f32> {
        let at = k.checked_mul(4)?;
        let b = self.data.get(at..at.checked_add(4)?)?;
        Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The elements in row-major order.
    pub fn values(&self) -> impl Iterator<Item = f32> + use<'a> {
        let data: &'a [u8] = self.data;
        data.chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// A decoded weights blob, borrowed from its bytes.
#[derive(Debug, Clone, Copy)]
pub struct WeightsFile<'a> {
    family: u32,
    parameter: u32,
    count: usize,
    records: &'a [u8],
    data: &'a [u8],
}

impl<'a> WeightsFile<'a> {
    /// Decodes and checks a whole blob.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, WeightsDecodeError> {
        let Some(h) = bytes.first_chunk::<HEADER_LEN>() else {
            return Err(WeightsDecodeError::Truncated {
                needed: HEADER_LEN,
                got: bytes.len(),
            });
        };
        if h[0..8] != MAGIC {
            return Err(WeightsDecodeError::BadMagic);
        }
        let version = u16::from_le_bytes([h[8], h[9]]);
        if version != VERSION && version != 1 {
            return Err(WeightsDecodeError::UnsupportedVersion(version));
        }
        let header_len = u16::from_le_bytes([h[10], h[11]]);
        if usize::from(header_len) != HEADER_LEN {
            return Err(WeightsDecodeError::BadHeaderLength(header_len));
        }
        let parameter = u32_at(h, 12);
        if version == 1 && parameter != 0 {
            return Err(WeightsDecodeError::ReservedNotZero);
        }
        let family = u32_at(h, 16);
        if !known_family(family) {
            return Err(WeightsDecodeError::UnknownFamily(family));
        }
        if !known_parameter(family, parameter) {
            return Err(WeightsDecodeError::UnknownParameter { family, parameter });
        }
        let count = u32_at(h, 20);
        if count == 0 || count > MAX_TENSORS {
            return Err(WeightsDecodeError::BadTensorCount(count));
        }
        let table_len = count as usize * RECORD_LEN;
        let needed = HEADER_LEN + table_len;
        let Some(records) = bytes.get(HEADER_LEN..needed) else {
            return Err(WeightsDecodeError::Truncated {
                needed,
                got: bytes.len(),
            });
        };
        let mut elements: u64 = 0;
        for i in 0..count as usize {
            let r = &records[i * RECORD_LEN..(i + 1) * RECORD_LEN];
            let (_, dims, rank) =
                parse_record(r).ok_or(WeightsDecodeError::BadRecord { index: i as u32 })?;
            elements = element_count(&dims[..rank])
                .and_then(|n| n.checked_add(elements))
                .filter(|&n| n <= MAX_ELEMENTS)
                .ok_or(WeightsDecodeError::BadRecord { index: i as u32 })?;
            let name = record_name(r);
            let repeated = (0..i).any(|k| record_name(&records[k * RECORD_LEN..]) == name);
            if repeated {
                return Err(WeightsDecodeError::DuplicateName { index: i as u32 });
            }
        }
        // Bounded by MAX_TENSORS and MAX_ELEMENTS (each product checked): fits u32.
        let expected = (table_len as u64 + 4 * elements) as u32;
        let stored = u32_at(h, 24);
        if stored != expected {
            return Err(WeightsDecodeError::BadPayloadLength { expected, stored });
        }
        let total = HEADER_LEN + expected as usize;
        if bytes.len() < total {
            return Err(WeightsDecodeError::Truncated {
                needed: total,
                got: bytes.len(),
            });
        }
        if bytes.len() > total {
            return Err(WeightsDecodeError::Oversized {
                expected: total,
                got: bytes.len(),
            });
        }
        let stored = u32_at(h, CRC_AT);
        let computed = crc32(&[&h[..CRC_AT], &bytes[HEADER_LEN..]]);
        if stored != computed {
            return Err(WeightsDecodeError::BadChecksum { stored, computed });
        }
        let file = Self {
            family,
            parameter,
            count: count as usize,
            records,
            data: &bytes[needed..],
        };
        for i in 0..file.count {
            let finite = file
                .tensor_at(i)
                .is_some_and(|t| t.values().all(f32::is_finite));
            if !finite {
                return Err(WeightsDecodeError::NotFinite { index: i as u32 });
            }
        }
        Ok(file)
    }

    /// The network family.
    pub fn family(&self) -> u32 {
        self.family
    }

    /// The family's parameter (a VNPLV network's view layout bits).
    pub fn family_parameter(&self) -> u32 {
        self.parameter
    }

    /// Number of tensors.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether the blob holds no tensors (never, for a decoded blob).
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Tensor `i` in record order.
    pub fn tensor_at(&self, i: usize) -> Option<TensorView<'a>> {
        if i >= self.count {
            return None;
        }
        let mut offset = 0usize;
        for k in 0..=i {
            let r = self.records.get(k * RECORD_LEN..(k + 1) * RECORD_LEN)?;
            let (name, dims, rank) = parse_record(r)?;
            let len = 4 * dims[..rank].iter().map(|&d| d as usize).product::<usize>();
            if k == i {
                return Some(TensorView {
                    name,
                    dims,
                    rank,
                    data: self.data.get(offset..offset + len)?,
                });
            }
            offset += len;
        }
        None
    }

    /// The tensor called `name`.
    pub fn tensor(&self, name: &str) -> Option<TensorView<'a>> {
        (0..self.count)
            .filter_map(|i| self.tensor_at(i))
            .find(|t| t.name() == name.as_bytes())
    }
}

/// Bytes [`encode`] writes for `tensors`.
pub fn encoded_len(tensors: &[TensorRef<'_>]) -> Result<usize, WeightsEncodeError> {
    check_tensors(tensors)?;
    Ok(HEADER_LEN
        + tensors.len() * RECORD_LEN
        + tensors.iter().map(|t| 4 * t.data.len()).sum::<usize>())
}

/// Writes a blob of `family` with its `parameter` holding `tensors` into `out`; returns the
/// bytes written.
pub fn encode(
    family: u32,
    parameter: u32,
    tensors: &[TensorRef<'_>],
    out: &mut [u8],
) -> Result<usize, WeightsEncodeError> {
    if !known_family(family) {
        return Err(WeightsEncodeError::UnknownFamily(family));
    }
    if !known_parameter(family, parameter) {
        return Err(WeightsEncodeError::UnknownParameter { family, parameter });
    }
    let total = encoded_len(tensors)?;
    let Some(out) = out.get_mut(..total) else {
        return Err(WeightsEncodeError::BufferTooSmall {
            needed: total,
            got: out.len(),
        });
    };
    out.fill(0);
    out[0..8].copy_from_slice(&MAGIC);
    out[8..10].copy_from_slice(&VERSION.to_le_bytes());
    out[10..12].copy_from_slice(&(HEADER_LEN as u16).to_le_bytes());
    out[12..16].copy_from_slice(&parameter.to_le_bytes());
    out[16..20].copy_from_slice(&family.to_le_bytes());
    out[20..24].copy_from_slice(&(tensors.len() as u32).to_le_bytes());
    out[24..28].copy_from_slice(&((total - HEADER_LEN) as u32).to_le_bytes());
    let mut at = HEADER_LEN + tensors.len() * RECORD_LEN;
    for (i, t) in tensors.iter().enumerate() {
        let r = &mut out[HEADER_LEN + i * RECORD_LEN..HEADER_LEN + (i + 1) * RECORD_LEN];
        r[..t.name.len()].copy_from_slice(t.name.as_bytes());
        r[12] = t.dims.len() as u8;
        for (k, d) in t.dims.iter().enumerate() {
            r[16 + 4 * k..20 + 4 * k].copy_from_slice(&d.to_le_bytes());
        }
        for v in t.data {
            out[at..at + 4].copy_from_slice(&v.to_le_bytes());
            at += 4;
        }
    }
    let crc = crc32(&[&out[..CRC_AT], &out[HEADER_LEN..]]);
    out[CRC_AT..HEADER_LEN].copy_from_slice(&crc.to_le_bytes());
    Ok(total)
}

fn check_tensors(tensors: &[TensorRef<'_>]) -> Result<(), WeightsEncodeError> {
    if tensors.is_empty() || tensors.len() > MAX_TENSORS as usize {
        return Err(WeightsEncodeError::BadTensorCount(tensors.len()));
    }
    let mut elements = 0u64;
    for (i, t) in tensors.iter().enumerate() {
        let name_ok = (1..=NAME_LEN).contains(&t.name.len()) && t.name.bytes().all(name_byte);
        let rank_ok = (1..=MAX_RANK).contains(&t.dims.len()) && t.dims.iter().all(|&d| d >= 1);
        let n = element_count(t.dims).filter(|&n| n == t.data.len() as u64);
        let total = n.and_then(|n| n.checked_add(elements));
        let Some(total) = total.filter(|&e| name_ok && rank_ok && e <= MAX_ELEMENTS) else {
            return Err(WeightsEncodeError::BadTensor { index: i });
        };
        elements = total;
        if tensors[..i].iter().any(|o| o.name == t.name) {
            return Err(WeightsEncodeError::DuplicateName { index: i });
        }
        if !t.data.iter().all(|v| v.is_finite()) {
            return Err(WeightsEncodeError::NotFinite { index: i });
        }
    }
    Ok(())
}

/// The product of `dims`, or `None` past `u64`: four `u32` dimensions from a file can reach
/// 2¹²⁸, and a wrapped product would let a tiny payload pass for a huge tensor.
fn element_count(dims: &[u32]) -> Option<u64> {
    dims.iter()
        .try_fold(1u64, |n, &d| n.checked_mul(u64::from(d)))
}

fn known_family(f: u32) -> bool {
    f == FAMILY_VNPLV_CONV || f == FAMILY_VVN_MLP
}

fn known_parameter(family: u32, parameter: u32) -> bool {
    match family {
        FAMILY_VNPLV_CONV => u8::try_from(parameter)
            .ok()
            .and_then(crate::local_view::ViewLayout::from_bits)
            .is_some(),
        _ => parameter == 0,
    }
}

fn name_byte(b: u8) -> bool {
    b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'.' || b == b'_'
}

fn record_name(r: &[u8]) -> &[u8] {
    let name = r.get(..NAME_LEN).unwrap_or(&[]);
    let end = name.iter().position(|&b| b == 0).unwrap_or(name.len());
    &name[..end]
}

/// Name, dims and rank of a record that follows the spec.
fn parse_record(r: &[u8]) -> Option<(&[u8], [u32; MAX_RANK], usize)> {
    if r.len() < RECORD_LEN {
        return None;
    }
    let name = record_name(r);
    let padding_clear = r[name.len()..NAME_LEN].iter().all(|&b| b == 0);
    if name.is_empty() || !padding_clear || !name.iter().all(|&b| name_byte(b)) {
        return None;
    }
    let rank = usize::from(r[12]);
    if !(1..=MAX_RANK).contains(&rank) || r[13..16] != [0; 3] {
        return None;
    }
    let mut dims = [0u32; MAX_RANK];
    for (k, d) in dims.iter_mut().enumerate() {
        *d = u32::from_le_bytes([r[16 + 4 * k], r[17 + 4 * k], r[18 + 4 * k], r[19 + 4 * k]]);
        let ok = if k < rank { *d >= 1 } else { *d == 0 };
        if !ok {
            return None;
        }
    }
    Some((name, dims, rank))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const W: [f32; 6] = [1.0, -2.0, 3.5, 0.0, 5.0, 6.0];
    const B: [f32; 2] = [0.25, -0.5];

    fn blob() -> ([u8; 256], usize) {
        let t = [
            TensorRef {
                name: "fc.w",
                dims: &[2, 3],
                data: &W,
            },
            TensorRef {
                name: "fc.b",
                dims: &[2],
                data: &B,
            },
        ];
        let mut buf = [0u8; 256];
        let n = encode(FAMILY_VNPLV_CONV, 0, &t, &mut buf).unwrap();
        (buf, n)
    }

    #[test]
    fn decodes_what_it_encodes() {
        let (buf, n) = blob();
        assert_eq!(n, HEADER_LEN + 2 * RECORD_LEN + 4 * 8);
        let f = WeightsFile::from_bytes(&buf[..n]).unwrap();
        assert_eq!(f.family(), FAMILY_VNPLV_CONV);
        assert_eq!(f.len(), 2);
        let w = f.tensor("fc.w").unwrap();
        assert_eq!(w.dims(), &[2, 3]);
        assert!(w.values().eq(W.iter().copied()));
        let b = f.tensor_at(1).unwrap();
        assert_eq!(b.name(), b"fc.b");
        assert!(b.values().eq(B.iter().copied()));
        assert!(f.tensor("nope").is_none() && f.tensor_at(2).is_none());
        assert_eq!(&buf[0..8], b"VNPLVWTS");
    }

    #[test]
    fn rejects_each_malformation_with_its_error() {
        let (buf, n) = blob();
        let f = &buf[..n];
        let at =
            |m: &mut [u8], off: usize, v: u32| m[off..off + 4].copy_from_slice(&v.to_le_bytes());
        assert!(matches!(
            WeightsFile::from_bytes(&f[..10]),
            Err(WeightsDecodeError::Truncated {
                needed: 32,
                got: 10
            })
        ));
        assert!(matches!(
            WeightsFile::from_bytes(&f[..n - 4]),
            Err(WeightsDecodeError::Truncated { .. })
        ));
        let mut long = [0u8; 256];
        long[..n].copy_from_slice(f);
        assert!(matches!(
            WeightsFile::from_bytes(&long[..n + 1]),
            Err(WeightsDecodeError::Oversized { .. })
        ));
        let mut m = buf;
        m[0] = b'X';
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::BadMagic
        );
        let mut m = buf;
        m[8] = 9;
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::UnsupportedVersion(9)
        );
        let mut m = buf;
        m[10] = 33;
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::BadHeaderLength(33)
        );
        let mut m = buf;
        at(&mut m, 12, 8);
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::UnknownParameter {
                family: FAMILY_VNPLV_CONV,
                parameter: 8
            }
        );
        // Version 1 had no parameter: its field 12 was reserved.
        let mut m = buf;
        at(&mut m, 12, 1);
        m[8] = 1;
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::ReservedNotZero
        );
        let mut m = buf;
        at(&mut m, 16, 7);
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::UnknownFamily(7)
        );
        let mut m = buf;
        at(&mut m, 20, 0);
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::BadTensorCount(0)
        );
        let mut m = buf;
        m[HEADER_LEN + 12] = 5; // rank 5
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::BadRecord { index: 0 }
        );
        let mut m = buf;
        m[HEADER_LEN + RECORD_LEN + 3] = b'w'; // second name becomes "fc.w"
        assert_eq!(
            WeightsFile::from_bytes(&m[..n]).unwrap_err(),
            WeightsDecodeError::DuplicateName { index: 1 }
        );
        let mut m = buf;
        at(&mut m, 24, 4);
        assert!(matches!(
            WeightsFile::from_bytes(&m[..n]),
            Err(WeightsDecodeError::BadPayloadLength { stored: 4, .. })
        ));
        let mut m = buf;
        m[n - 1] ^= 1;
        assert!(matches!(
            WeightsFile::from_bytes(&m[..n]),
            Err(WeightsDecodeError::BadChecksum { .. })
        ));
    }

    #[test]
    fn encode_refuses_what_it_could_not_decode() {
        let mut buf = [0u8; 256];
        let nan = [f32::NAN];
        let bad =
            |name, dims: &'static [u32], data: &'static [f32]| [TensorRef { name, dims, data }];
        assert!(matches!(
            encode(FAMILY_VVN_MLP, 0, &bad("Upper", &[1], &[0.0]), &mut buf),
            Err(WeightsEncodeError::BadTensor { index: 0 })
        ));
        assert!(matches!(
            encode(FAMILY_VVN_MLP, 0, &bad("a", &[2], &[0.0]), &mut buf),
            Err(WeightsEncodeError::BadTensor { index: 0 })
        ));
        assert!(matches!(
            encode(
                FAMILY_VVN_MLP,
                0,
                &[TensorRef {
                    name: "a",
                    dims: &[1],
                    data: &nan
                }],
                &mut buf
            ),
            Err(WeightsEncodeError::NotFinite { index: 0 })
        ));
        assert!(matches!(
            encode(FAMILY_VVN_MLP, 0, &bad("a", &[1], &[0.0]), &mut buf[..10]),
            Err(WeightsEncodeError::BufferTooSmall { .. })
        ));
        assert!(matches!(
            encode(3, 0, &bad("a", &[1], &[0.0]), &mut buf),
            Err(WeightsEncodeError::UnknownFamily(3))
        ));
        assert!(matches!(
            encode(FAMILY_VVN_MLP, 0, &[], &mut buf),
            Err(WeightsEncodeError::BadTensorCount(0))
        ));
    }

    /// Put `rank` and `dims` in the first record of a valid blob.
    fn with_first_dims(rank: u8, dims: [u32; 4]) -> ([u8; 256], usize) {
        let (mut buf, n) = blob();
        buf[HEADER_LEN + 12] = rank;
        for (k, d) in dims.iter().enumerate() {
            let at = HEADER_LEN + 16 + 4 * k;
            buf[at..at + 4].copy_from_slice(&d.to_le_bytes());
        }
        (buf, n)
    }

    #[test]
    fn dimensions_whose_product_overflows_are_refused_not_wrapped() {
        // Three u32::MAX overflow u64 (a panic in debug builds); four 65,536s wrap to exactly
        // 0 in release, which passed for an empty tensor.
        for (rank, dims) in [(3, [u32::MAX, u32::MAX, u32::MAX, 0]), (4, [1 << 16; 4])] {
            let (buf, n) = with_first_dims(rank, dims);
            assert_eq!(
                WeightsFile::from_bytes(&buf[..n]).err(),
                Some(WeightsDecodeError::BadRecord { index: 0 }),
                "{dims:?}"
            );
        }
        let mut out = [0u8; 256];
        let huge = [TensorRef {
            name: "a",
            dims: &[u32::MAX; 3],
            data: &[0.0],
        }];
        assert_eq!(
            encode(FAMILY_VVN_MLP, 0, &huge, &mut out).err(),
            Some(WeightsEncodeError::BadTensor { index: 0 })
        );
        assert_eq!(
            encoded_len(&huge).err(),
            Some(WeightsEncodeError::BadTensor { index: 0 })
        );
    }

    #[test]
    fn an_element_past_the_end_is_none_whatever_its_index() {
        let (buf, n) = blob();
        let f = WeightsFile::from_bytes(&buf[..n]).unwrap();
        let w = f.tensor("fc.w").unwrap();
        assert_eq!(w.get(5), Some(6.0));
        for k in [6, usize::MAX / 4, usize::MAX / 4 + 1, usize::MAX] {
            assert_eq!(w.get(k), None, "{k}");
        }
    }

    #[test]
    fn every_single_bit_flip_is_caught() {
        let (buf, n) = blob();
        for byte in 0..n {
            for bit in 0..8 {
                let mut m = buf;
                m[byte] ^= 1 << bit;
                assert!(
                    WeightsFile::from_bytes(&m[..n]).is_err(),
                    "flip {byte}:{bit} accepted"
                );
            }
        }
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = WeightsFile::from_bytes(&bytes);
        }

        #[test]
        fn arbitrary_dimensions_never_panic(rank in 0u8..6, dims in any::<[u32; 4]>()) {
            let (buf, n) = with_first_dims(rank, dims);
            let _ = WeightsFile::from_bytes(&buf[..n]);
        }

        #[test]
        fn arbitrary_bytes_behind_a_valid_header_never_panic(
            tail in proptest::collection::vec(any::<u8>(), 0..400),
        ) {
            let (buf, _) = blob();
            let mut bytes = buf[..24].to_vec();
            bytes.extend_from_slice(&tail);
            let _ = WeightsFile::from_bytes(&bytes);
        }
    }
}
