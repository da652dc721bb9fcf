//! The `waypoints.bin` format: the planner's all-pairs next-hop table, readable in place.
//!
//! # Spec (version 2)
//!
//! A 64-byte header, then four sections back to back. Little-endian throughout.
//!
//! | offset | size | type | field | rule |
//! | ---: | ---: | --- | --- | --- |
//! | 0 | 8 | `[u8; 8]` | magic | `VNPLVWPT` |
//! | 8 | 2 | `u16` | version | `2` |
//! | 10 | 2 | `u16` | header length | `64` |
//! | 12 | 4 | `u32` | flags | bit 0: the lengths section is present; other bits 0 |
//! | 16 | 4 | `u32` | node count `n` | 1 ..= 65534 |
//! | 20 | 2 | `u16` | lattice columns `w` | ≥ 1 |
//! | 22 | 2 | `u16` | lattice rows `h` | ≥ 1, `w × h ≥ n` |
//! | 24 | 4 | `u32` | map checksum | the checksum field of the `map.bin` the table was planned on |
//! | 28 | 4 | `f32` | lattice origin x | metres, finite: where node (0, 0) of the lattice lies, roughly |
//! | 32 | 4 | `f32` | lattice origin y | metres, finite |
//! | 36 | 4 | `f32` | lattice step x | metres a column, > 0 |
//! | 40 | 4 | `f32` | lattice step y | metres a row, > 0 |
//! | 44 | 4 | `f32` | simplification ε | metres, ≥ 0: the RDP tolerance routes use |
//! | 48 | 4 | `f32` | length unit | metres per unit of the lengths section, > 0 |
//! | 52 | 8 | `f64` | lattice spacing | degrees, finite, > 0 (informational: the planner grid the table was made on) |
//! | 60 | 4 | `u32` | checksum | CRC-32 ([`crate::checksum`]) of bytes 0..60 then every section |
//!
//! Sections:
//!
//! 1. **Nodes**, `n × 44` bytes ([`NODE_LEN`]): for node `i`
//!
//!    | offset | size | type | field | rule |
//!    | ---: | ---: | --- | --- | --- |
//!    | 0 | 4 | `f32` | `x` | metres east in the map's local frame, finite |
//!    | 4 | 4 | `f32` | `y` | metres north, finite |
//!    | 8 | 2 | `u16` | `col` | the lattice cell the node lies in (columns run east) |
//!    | 10 | 2 | `u16` | `row` | (rows run north); that cell of section 2 names `i` |
//!    | 12 | 1 | `u8` | degree `d` | neighbours, 0 ..= [`MAX_DEGREE`] |
//!    | 13 | 3 | `[u8; 3]` | reserved | 0 |
//!    | 16 | 28 | `[u16; 14]` | neighbours | the first `d`: node indices, each `< n` and `≠ i`, no two equal; the rest `0xFFFF` |
//!
//!    Neighbour `k` is the node the next-hop code `k` steps to. `vnplv plan` lists a lattice
//!    node's neighbours in [`Action`] order (N, S, E, W, NE, NW, SE, SW of the step to each),
//!    so on a uniform lattice code `k` is a compass step.
//! 2. **Lattice**, `w × h × 2` bytes: row-major from row 0, the `u16` index of the node whose
//!    block holds each lattice cell, or `0xFFFF` for a cell with no node (land). A node of the
//!    uniform lattice holds its own cell; a node of open water (`vnplv plan --coarsen`) holds
//!    a square block of cells. Every index named is `< n`.
//! 3. **Next hops**, `n × ⌈n / 2⌉` bytes: row `i` (from node `i`) holds a 4-bit code per
//!    destination `j`, two per byte, even `j` in the low nibble. Codes `0 ..= d − 1` name the
//!    neighbour of `i` that is the next node of a best path from `i` to `j`; [`CODE_HERE`]
//!    (14) is `i == j`; [`CODE_NONE`] (15) means `j` cannot be reached from `i`. Following
//!    codes from any `i` reaches `j` in fewer than `n` steps.
//! 4. **Lengths** (flag bit 0), `n × n × 2` bytes: row-major `u16`, the length of the next-hop
//!    path from `i` to `j` in length units, rounded; `0xFFFF` for no route.
//!
//! The file is exactly header + sections; anything shorter is truncated, longer oversized.
//! A table refers to one map: a reader compares the map checksum with its `map.bin` before
//! trusting any coordinate, and [`crate::RoutePlanner::new`] also checks that every node lies
//! in the map's water and every edge to a neighbour sails a straight line of water.
//!
//! Version 1 (read by no current reader) had 12-byte node records without neighbours, one
//! node a lattice cell, and codes 0..=7 naming a compass step to the neighbouring cell (8
//! here); a table of it is refused, naming both versions, and `vnplv plan` makes it again.

#[cfg(doc)]
use crate::Action;
use crate::checksum::crc32;
use crate::le_bytes::{f32_at, f64_at, u16_at, u32_at};

/// The first eight bytes of every `waypoints.bin`.
pub const MAGIC: [u8; 8] = *b"VNPLVWPT";
/// The version this crate writes and reads.
pub const VERSION: u16 = 2;
/// Header length in bytes.
pub const HEADER_LEN: usize = 64;
/// Most nodes a table may hold: node indices are `u16` and `0xFFFF` marks an empty cell.
pub const MAX_NODES: u32 = 65_534;
/// Most neighbours a node may have: the codes below [`CODE_HERE`].
pub const MAX_DEGREE: usize = 14;
/// Next-hop code of a node to itself.
pub const CODE_HERE: u8 = 14;
/// Next-hop code of an unreachable destination.
pub const CODE_NONE: u8 = 15;
/// The lattice's empty-cell mark.
pub const NO_NODE: u16 = 0xFFFF;
/// The lengths section's no-route mark.
pub const NO_LENGTH: u16 = 0xFFFF;
const FLAG_LENGTHS: u32 = 1;

/// Index of a node of the table.
pub type NodeIndex = u16;
const CRC_AT: usize = 60;
/// Bytes of one node record.
pub const NODE_LEN: usize = 44;
const NEIGHBOURS_AT: usize = 16;

/// The decoded header of a `waypoints.bin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointHeader {
    /// Nodes.
    pub nodes: u32,
    /// Lattice columns and rows.
    pub lattice: [u16; 2],
    /// The checksum field of the `map.bin` the table belongs to.
    pub map_checksum: u32,
    /// Roughly where lattice cell (0, 0) lies, metres.
    pub lattice_origin: [f32; 2],
    /// Metres per lattice column and row.
    pub lattice_step: [f32; 2],
    /// RDP tolerance of routes, metres.
    pub epsilon_m: f32,
    /// Metres per unit of the lengths section.
    pub length_unit_m: f32,
    /// The planner grid's spacing, degrees.
    pub grid_deg: f64,
    /// Whether the lengths section is present.
    pub has_lengths: bool,
}

/// Why bytes are not a valid `waypoints.bin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaypointDecodeError {
    /// Fewer bytes than header + sections need.
    Truncated {
        /// Bytes the file must have.
        needed: usize,
        /// Bytes it has.
        got: usize,
    },
    /// More bytes than header + sections.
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
    /// Unknown flag bits are set.
    UnknownFlags(u32),
    /// A header field breaks its rule.
    BadHeader(WaypointHeaderError),
    /// The stored checksum is not the checksum of the bytes.
    BadChecksum {
        /// The checksum field.
        stored: u32,
        /// The checksum of the bytes read.
        computed: u32,
    },
    /// A node lies outside the lattice, or the lattice names a node that is not there.
    InconsistentLattice {
        /// The first node or lattice cell at fault.
        index: u32,
    },
    /// A node's neighbour list breaks its rules (degree, reserved bytes, indices, padding).
    BadNeighbours {
        /// The node.
        node: u32,
    },
}

impl core::fmt::Display for WaypointDecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Truncated { needed, got } => {
                write!(f, "waypoints.bin truncated: {got} bytes, needs {needed}")
            }
            Self::Oversized { expected, got } => {
                write!(
                    f,
                    "waypoints.bin oversized: {got} bytes, expected {expected}"
                )
            }
            Self::BadMagic => f.write_str("not a waypoints.bin (bad magic)"),
            Self::UnsupportedVersion(v) => write!(
                f,
                "waypoints.bin version {v} is not supported (this reader knows version {VERSION}); run vnplv plan again"
            ),
            Self::BadHeaderLength(n) => {
                write!(f, "waypoints.bin header length {n}, expected {HEADER_LEN}")
            }
            Self::UnknownFlags(v) => write!(f, "waypoints.bin has unknown flags {v:#x}"),
            Self::BadHeader(e) => write!(f, "waypoints.bin header: {e}"),
            Self::BadChecksum { stored, computed } => write!(
                f,
                "waypoints.bin checksum mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            Self::InconsistentLattice { index } => {
                write!(f, "waypoints.bin lattice and nodes disagree at {index}")
            }
            Self::BadNeighbours { node } => {
                write!(
                    f,
                    "waypoints.bin node {node} has a malformed neighbour list"
                )
            }
        }
    }
}

impl core::error::Error for WaypointDecodeError {}

/// A header whose fields break the spec's rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaypointHeaderError {
    /// The node count is 0 or above [`MAX_NODES`].
    BadNodeCount,
    /// The lattice is empty or has fewer cells than there are nodes.
    BadLattice,
    /// The lattice origin is not finite.
    BadOrigin,
    /// A lattice step is not a finite positive number.
    BadStep,
    /// The simplification ε is not a finite non-negative number.
    BadEpsilon,
    /// The length unit is not a finite positive number.
    BadLengthUnit,
    /// The lattice spacing is not a finite positive number.
    BadGridSpacing,
    /// The sections are longer than this machine can address (a 32-bit target).
    TooLarge,
}

impl core::fmt::Display for WaypointHeaderError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::BadNodeCount => "node count must be 1..=65534",
            Self::BadLattice => "lattice is empty or smaller than the node count",
            Self::BadOrigin => "lattice origin is not finite",
            Self::BadStep => "lattice step must be finite and positive",
            Self::BadEpsilon => "epsilon must be finite and non-negative",
            Self::BadLengthUnit => "length unit must be finite and positive",
            Self::BadGridSpacing => "grid spacing must be finite and positive",
            Self::TooLarge => "the sections are larger than this machine can address",
        })
    }
}

impl core::error::Error for WaypointHeaderError {}

/// The lengths of the four sections of a table with this header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SectionLengths {
    /// Node records.
    pub nodes: usize,
    /// Lattice cells.
    pub lattice: usize,
    /// Next-hop codes.
    pub next: usize,
    /// Path lengths (0 when absent).
    pub lengths: usize,
}

impl SectionLengths {
    /// All four together (`usize::MAX` if that does not fit).
    pub const fn total(&self) -> usize {
        self.nodes
            .saturating_add(self.lattice)
            .saturating_add(self.next)
            .saturating_add(self.lengths)
    }
}

impl WaypointHeader {
    /// Checks every field against the spec's rules.
    pub fn validate(&self) -> Result<(), WaypointHeaderError> {
        if self.nodes == 0 || self.nodes > MAX_NODES {
            return Err(WaypointHeaderError::BadNodeCount);
        }
        let [w, h] = self.lattice;
        if w == 0 || h == 0 || u32::from(w) * u32::from(h) < self.nodes {
            return Err(WaypointHeaderError::BadLattice);
        }
        if !self.lattice_origin.iter().all(|v| v.is_finite()) {
            return Err(WaypointHeaderError::BadOrigin);
        }
        if !self.lattice_step.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(WaypointHeaderError::BadStep);
        }
        if !(self.epsilon_m.is_finite() && self.epsilon_m >= 0.0) {
            return Err(WaypointHeaderError::BadEpsilon);
        }
        if !(self.length_unit_m.is_finite() && self.length_unit_m > 0.0) {
            return Err(WaypointHeaderError::BadLengthUnit);
        }
        if !(self.grid_deg.is_finite() && self.grid_deg > 0.0) {
            return Err(WaypointHeaderError::BadGridSpacing);
        }
        // A slice is at most isize::MAX bytes; a saturated section is more.
        if HEADER_LEN.saturating_add(self.sections().total()) > isize::MAX as usize {
            return Err(WaypointHeaderError::TooLarge);
        }
        Ok(())
    }

    /// The section lengths this header implies, each `usize::MAX` where it does not fit (on a
    /// 32-bit target a valid node count and lattice can describe over 4 GiB, and a wrapped sum
    /// would pass for a short file).
    pub const fn sections(&self) -> SectionLengths {
        let n = self.nodes as u64;
        let lengths = if self.has_lengths {
            n.saturating_mul(n).saturating_mul(2)
        } else {
            0
        };
        SectionLengths {
            nodes: to_usize(n.saturating_mul(NODE_LEN as u64)),
            lattice: to_usize(self.lattice[0] as u64 * self.lattice[1] as u64 * 2),
            next: to_usize(n.saturating_mul(n.div_ceil(2))),
            lengths: to_usize(lengths),
        }
    }

    /// The header bytes for this header and its sections (in order), checksum included.
    pub fn encode(&self, sections: &[&[u8]]) -> Result<[u8; HEADER_LEN], WaypointEncodeError> {
        self.validate().map_err(WaypointEncodeError::BadHeader)?;
        let s = self.sections();
        let expected = [s.nodes, s.lattice, s.next, s.lengths];
        let given = [0, 1, 2, 3].map(|i| sections.get(i).map_or(0, |p| p.len()));
        if sections.len() > 4 || expected != given {
            return Err(WaypointEncodeError::SectionLengths);
        }
        let mut h = [0u8; HEADER_LEN];
        h[0..8].copy_from_slice(&MAGIC);
        h[8..10].copy_from_slice(&VERSION.to_le_bytes());
        h[10..12].copy_from_slice(&(HEADER_LEN as u16).to_le_bytes());
        let flags = if self.has_lengths { FLAG_LENGTHS } else { 0 };
        h[12..16].copy_from_slice(&flags.to_le_bytes());
        h[16..20].copy_from_slice(&self.nodes.to_le_bytes());
        h[20..22].copy_from_slice(&self.lattice[0].to_le_bytes());
        h[22..24].copy_from_slice(&self.lattice[1].to_le_bytes());
        h[24..28].copy_from_slice(&self.map_checksum.to_le_bytes());
        h[28..32].copy_from_slice(&self.lattice_origin[0].to_le_bytes());
        h[32..36].copy_from_slice(&self.lattice_origin[1].to_le_bytes());
        h[36..40].copy_from_slice(&self.lattice_step[0].to_le_bytes());
        h[40..44].copy_from_slice(&self.lattice_step[1].to_le_bytes());
        h[44..48].copy_from_slice(&self.epsilon_m.to_le_bytes());
        h[48..52].copy_from_slice(&self.length_unit_m.to_le_bytes());
        h[52..60].copy_from_slice(&self.grid_deg.to_le_bytes());
        let mut parts: [&[u8]; 5] = [&[]; 5];
        parts[0] = &h[..CRC_AT];
        for (i, p) in sections.iter().enumerate() {
            parts[i + 1] = p;
        }
        let crc = crc32(&parts);
        h[CRC_AT..].copy_from_slice(&crc.to_le_bytes());
        Ok(h)
    }
}

const fn to_usize(v: u64) -> usize {
    if v > usize::MAX as u64 {
        usize::MAX
    } else {
        v as usize
    }
}

/// Why a table could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaypointEncodeError {
    /// A header field breaks its rule.
    BadHeader(WaypointHeaderError),
    /// The sections are not the lengths the header implies.
    SectionLengths,
}

impl core::fmt::Display for WaypointEncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BadHeader(e) => write!(f, "cannot encode waypoint header: {e}"),
            Self::SectionLengths => f.write_str("waypoint sections do not match the header"),
        }
    }
}

impl core::error::Error for WaypointEncodeError {}

/// One node of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Metres east in the map's frame.
    pub x: f32,
    /// Metres north.
    pub y: f32,
    /// Lattice column.
    pub col: u16,
    /// Lattice row.
    pub row: u16,
}

/// The record of node `node` (section 1), `None` with more than [`MAX_DEGREE`] neighbours.
///
/// ```
/// use vnplv_interfaces::waypoint_file::{Node, encode_node, NODE_LEN};
/// let r = encode_node(&Node { x: 1.0, y: 2.0, col: 3, row: 4 }, &[7, 9]).unwrap();
/// assert_eq!(r.len(), NODE_LEN);
/// assert_eq!((r[12], &r[16..20], &r[20..22]), (2, &[7, 0, 9, 0][..], &[0xFF, 0xFF][..]));
/// assert!(encode_node(&Node { x: 0.0, y: 0.0, col: 0, row: 0 }, &[1; 15]).is_none());
/// ```
pub fn encode_node(node: &Node, neighbours: &[u16]) -> Option<[u8; NODE_LEN]> {
    if neighbours.len() > MAX_DEGREE {
        return None;
    }
    let mut r = [0u8; NODE_LEN];
    r[0..4].copy_from_slice(&node.x.to_le_bytes());
    r[4..8].copy_from_slice(&node.y.to_le_bytes());
    r[8..10].copy_from_slice(&node.col.to_le_bytes());
    r[10..12].copy_from_slice(&node.row.to_le_bytes());
    r[12] = neighbours.len() as u8;
    for k in 0..MAX_DEGREE {
        let v = neighbours.get(k).copied().unwrap_or(NO_NODE);
        r[NEIGHBOURS_AT + 2 * k..NEIGHBOURS_AT + 2 * k + 2].copy_from_slice(&v.to_le_bytes());
    }
    Some(r)
}

/// Where the next hop from one node toward another leads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NextHop {
    /// The two nodes are the same.
    Here,
    /// Step to this node (a neighbour of the one stepped from).
    Step(NodeIndex),
    /// The destination cannot be reached.
    Unreachable,
}

/// A decoded `waypoints.bin`, borrowed from its bytes.
#[derive(Debug, Clone, Copy)]
pub struct WaypointTable<'a> {
    header: WaypointHeader,
    nodes: &'a [u8],
    lattice: &'a [u8],
    next: &'a [u8],
    lengths: &'a [u8],
}

impl<'a> WaypointTable<'a> {
    /// Decodes and checks a whole file, lattice consistency included.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, WaypointDecodeError> {
        let Some(h) = bytes.first_chunk::<HEADER_LEN>() else {
            return Err(WaypointDecodeError::Truncated {
                needed: HEADER_LEN,
                got: bytes.len(),
            });
        };
        if h[0..8] != MAGIC {
            return Err(WaypointDecodeError::BadMagic);
        }
        let version = u16_at(h, 8);
        if version != VERSION {
            return Err(WaypointDecodeError::UnsupportedVersion(version));
        }
        let header_len = u16_at(h, 10);
        if usize::from(header_len) != HEADER_LEN {
            return Err(WaypointDecodeError::BadHeaderLength(header_len));
        }
        let flags = u32_at(h, 12);
        if flags & !FLAG_LENGTHS != 0 {
            return Err(WaypointDecodeError::UnknownFlags(flags));
        }
        let header = WaypointHeader {
            nodes: u32_at(h, 16),
            lattice: [u16_at(h, 20), u16_at(h, 22)],
            map_checksum: u32_at(h, 24),
            lattice_origin: [f32_at(h, 28), f32_at(h, 32)],
            lattice_step: [f32_at(h, 36), f32_at(h, 40)],
            epsilon_m: f32_at(h, 44),
            length_unit_m: f32_at(h, 48),
            grid_deg: f64_at(h, 52),
            has_lengths: flags & FLAG_LENGTHS != 0,
        };
        header.validate().map_err(WaypointDecodeError::BadHeader)?;
        let s = header.sections();
        let total = HEADER_LEN + s.total();
        if bytes.len() < total {
            return Err(WaypointDecodeError::Truncated {
                needed: total,
                got: bytes.len(),
            });
        }
        if bytes.len() > total {
            return Err(WaypointDecodeError::Oversized {
                expected: total,
                got: bytes.len(),
            });
        }
        let stored = u32_at(h, CRC_AT);
        let computed = crc32(&[&h[..CRC_AT], &bytes[HEADER_LEN..]]);
        if stored != computed {
            return Err(WaypointDecodeError::BadChecksum { stored, computed });
        }
        let (nodes, rest) = bytes[HEADER_LEN..].split_at(s.nodes);
        let (lattice, rest) = rest.split_at(s.lattice);
        let (next, lengths) = rest.split_at(s.next);
        let table = Self {
            header,
            nodes,
            lattice,
            next,
            lengths,
        };
        table.check_lattice()?;
        table.check_neighbours()?;
        Ok(table)
    }

    fn check_lattice(&self) -> Result<(), WaypointDecodeError> {
        let [w, h] = self.header.lattice;
        for i in 0..self.node_count() {
            let n = self.node(i);
            let ok = n.col < w
                && n.row < h
                && self.node_at(i32::from(n.col), i32::from(n.row)) == Some(i)
                && n.x.is_finite()
                && n.y.is_finite();
            if !ok {
                return Err(WaypointDecodeError::InconsistentLattice {
                    index: u32::from(i),
                });
            }
        }
        let nodes = self.header.nodes;
        let stray = self
            .lattice
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .position(|v| v != NO_NODE && u32::from(v) >= nodes);
        if let Some(cell) = stray {
            return Err(WaypointDecodeError::InconsistentLattice { index: cell as u32 });
        }
        Ok(())
    }

    fn check_neighbours(&self) -> Result<(), WaypointDecodeError> {
        let n = self.header.nodes;
        for (i, r) in self.nodes.chunks_exact(NODE_LEN).enumerate() {
            let d = usize::from(r[12]);
            let list = |k: usize| {
                u16::from_le_bytes([r[NEIGHBOURS_AT + 2 * k], r[NEIGHBOURS_AT + 2 * k + 1]])
            };
            let named_ok = (0..d.min(MAX_DEGREE)).all(|k| {
                let v = list(k);
                u32::from(v) < n && usize::from(v) != i && (0..k).all(|e| list(e) != v)
            });
            let ok = d <= MAX_DEGREE
                && r[13..16] == [0; 3]
                && named_ok
                && (d..MAX_DEGREE).all(|k| list(k) == NO_NODE);
            if !ok {
                return Err(WaypointDecodeError::BadNeighbours { node: i as u32 });
            }
        }
        Ok(())
    }

    /// The header.
    pub fn header(&self) -> &WaypointHeader {
        &self.header
    }

    /// Number of nodes (fits `u16` by the spec).
    pub fn node_count(&self) -> u16 {
        self.header.nodes as u16
    }

    /// Node `i`. An index past the end gives a node with NaN coordinates and no lattice cell,
    /// so the query stays total.
    pub fn node(&self, i: u16) -> Node {
        let at = usize::from(i) * NODE_LEN;
        let Some(b) = self.nodes.get(at..at + NODE_LEN) else {
            return Node {
                x: f32::NAN,
                y: f32::NAN,
                col: u16::MAX,
                row: u16::MAX,
            };
        };
        Node {
            x: f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            y: f32::from_le_bytes([b[4], b[5], b[6], b[7]]),
            col: u16::from_le_bytes([b[8], b[9]]),
            row: u16::from_le_bytes([b[10], b[11]]),
        }
    }

    /// The node in lattice cell `(col, row)`, if any.
    pub fn node_at(&self, col: i32, row: i32) -> Option<u16> {
        let [w, h] = self.header.lattice;
        if col < 0 || row < 0 || col >= i32::from(w) || row >= i32::from(h) {
            return None;
        }
        let at = (row as usize * usize::from(w) + col as usize) * 2;
        let b = self.lattice.get(at..at + 2)?;
        let v = u16::from_le_bytes([b[0], b[1]]);
        (v != NO_NODE && u32::from(v) < self.header.nodes).then_some(v)
    }

    /// Neighbours of node `i` (0 past the last node).
    pub fn degree(&self, i: u16) -> u8 {
        let at = usize::from(i) * NODE_LEN + 12;
        self.nodes.get(at).copied().unwrap_or(0)
    }

    /// Neighbour `k` of node `i`: the node next-hop code `k` steps to.
    pub fn neighbour(&self, i: u16, k: u8) -> Option<u16> {
        if k >= self.degree(i) {
            return None;
        }
        let at = usize::from(i) * NODE_LEN + NEIGHBOURS_AT + 2 * usize::from(k);
        let b = self.nodes.get(at..at + 2)?;
        let v = u16::from_le_bytes([b[0], b[1]]);
        (u32::from(v) < self.header.nodes).then_some(v)
    }

    /// The neighbours of node `i`, in code order.
    pub fn neighbours(&self, i: u16) -> impl Iterator<Item = u16> + '_ {
        (0..self.degree(i)).filter_map(move |k| self.neighbour(i, k))
    }

    /// The raw 4-bit next-hop code from `from` toward `to`.
    pub fn code(&self, from: u16, to: u16) -> u8 {
        let n = self.header.nodes as usize;
        if usize::from(from) >= n || usize::from(to) >= n {
            return CODE_NONE;
        }
        let at = usize::from(from) * n.div_ceil(2) + usize::from(to) / 2;
        match self.next.get(at) {
            Some(b) if to.is_multiple_of(2) => b & 0x0F,
            Some(b) => b >> 4,
            None => CODE_NONE,
        }
    }

    /// The next hop from `from` toward `to`.
    pub fn next_hop(&self, from: u16, to: u16) -> NextHop {
        match self.code(from, to) {
            CODE_HERE if from == to => NextHop::Here,
            c => match self.neighbour(from, c) {
                Some(next) => NextHop::Step(next),
                None => NextHop::Unreachable,
            },
        }
    }

    /// The length of the next-hop path in metres, if the table stores lengths and a route exists.
    pub fn path_length_m(&self, from: u16, to: u16) -> Option<f32> {
        let n = self.header.nodes as usize;
        if usize::from(from) >= n || usize::from(to) >= n {
            return None;
        }
        // Checked: on a 16-bit or 32-bit target n² × 2 bytes can pass usize.
        let at = usize::from(from)
            .checked_mul(n)?
            .checked_add(usize::from(to))?
            .checked_mul(2)?;
        let b = self.lengths.get(at..at.checked_add(2)?)?;
        let v = u16::from_le_bytes([b[0], b[1]]);
        (v != NO_LENGTH).then(|| f32::from(v) * self.header.length_unit_m)
    }

    /// The lattice cell nearest to `(x, y)` metres by the header's affine approximation,
    /// clamped into the lattice; `None` for non-finite input.
    pub fn approx_cell(&self, x: f32, y: f32) -> Option<(i32, i32)> {
        let h = &self.header;
        let c = libm::roundf((x - h.lattice_origin[0]) / h.lattice_step[0]);
        let r = libm::roundf((y - h.lattice_origin[1]) / h.lattice_step[1]);
        if !(c.is_finite() && r.is_finite()) {
            return None;
        }
        let clamp = |v: f32, n: u16| v.clamp(0.0, f32::from(n) - 1.0) as i32;
        Some((clamp(c, h.lattice[0]), clamp(r, h.lattice[1])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;
    use proptest::prelude::*;
    use std::vec::Vec;

    /// A 3 × 2 lattice with a node in every cell but (1, 1).
    fn file() -> Vec<u8> {
        let map = fixtures::map(6, 4, |_, _| false);
        fixtures::table(&map, 3, 2, |c, r| (c, r) != (1, 1))
    }

    #[test]
    fn decodes_nodes_lattice_and_hops() {
        let f = file();
        let t = WaypointTable::from_bytes(&f).unwrap();
        assert_eq!(t.node_count(), 5);
        assert_eq!(
            t.node(3),
            Node {
                x: 10.0,
                y: 30.0,
                col: 0,
                row: 1
            }
        );
        assert_eq!(t.node_at(1, 1), None);
        assert_eq!(t.node_at(2, 1), Some(4));
        assert!(t.node(9).x.is_nan());
        assert_eq!(t.next_hop(0, 0), NextHop::Here);
        // Node 0 (0, 0) sees node 3 north and node 1 east, in that (Action) order.
        assert_eq!(t.neighbours(0).collect::<Vec<_>>(), [3, 1]);
        assert_eq!(t.next_hop(0, 2), NextHop::Step(1));
        assert_eq!(t.code(0, 2), 1);
        // Node 3 (0, 1): node 0 south, node 1 south-east.
        assert_eq!(t.next_hop(3, 4), NextHop::Step(1));
        assert_eq!(t.neighbour(0, 2), None);
        assert_eq!(t.next_hop(0, 99), NextHop::Unreachable);
        assert_eq!(t.path_length_m(0, 1), None);
        assert_eq!(t.approx_cell(51.0, -400.0), Some((2, 0)));
        assert_eq!(t.approx_cell(f32::NAN, 0.0), None);
    }

    #[test]
    fn neighbour_lists_are_checked() {
        let f = file();
        let t = WaypointTable::from_bytes(&f).unwrap();
        assert_eq!(t.degree(2), 2);
        assert_eq!(t.degree(99), 0);
        // Node 0's record: a neighbour past the node count, itself, twice the same, a
        // degree past the padding, a reserved byte.
        let at = HEADER_LEN;
        for (offset, value) in [(16, 9u8), (16, 0), (18, 3), (12, 3), (12, 15), (13, 1)] {
            let mut m = f.clone();
            m[at + offset] = value;
            let crc = crc32(&[&m[..60], &m[64..]]);
            m[60..64].copy_from_slice(&crc.to_le_bytes());
            assert_eq!(
                WaypointTable::from_bytes(&m).map(|_| ()),
                Err(WaypointDecodeError::BadNeighbours { node: 0 }),
                "byte {offset} = {value}"
            );
        }
    }

    #[test]
    fn header_bytes_are_exactly_the_spec() {
        let f = file();
        assert_eq!(&f[0..8], b"VNPLVWPT");
        assert_eq!(f[8..12], [2, 0, 64, 0]);
        assert_eq!(f[12..16], [0; 4]);
        assert_eq!(f[16..20], [5, 0, 0, 0]);
        assert_eq!(f[20..24], [3, 0, 2, 0]);
        assert_eq!(f[36..40], 20.0f32.to_le_bytes());
        assert_eq!(f[44..48], 5.0f32.to_le_bytes());
        assert_eq!(f[52..60], 0.0002f64.to_le_bytes());
        // 5 nodes × 44, 6 lattice cells × 2, 5 rows × 3 bytes of codes.
        assert_eq!(f.len(), 64 + 220 + 12 + 15);
        assert_eq!(
            u32::from_le_bytes([f[60], f[61], f[62], f[63]]),
            crc32(&[&f[..60], &f[64..]])
        );
    }

    #[test]
    fn section_lengths_past_four_gib_are_summed_not_wrapped() {
        // Valid fields whose sections add up to 2³² + 2 bytes: on a 32-bit target the sum
        // wrapped to 2, a 66-byte file passed the length check and slicing its sections
        // panicked.
        let mut bytes = file()[..66].to_vec();
        bytes[16..20].copy_from_slice(&65_528u32.to_le_bytes());
        bytes[20..22].copy_from_slice(&37_749u16.to_le_bytes());
        bytes[22..24].copy_from_slice(&28_413u16.to_le_bytes());
        let mut h = *WaypointTable::from_bytes(&file()).unwrap().header();
        (h.nodes, h.lattice) = (65_528, [37_749, 28_413]);
        assert_eq!(h.validate(), Ok(()));
        assert_eq!(h.sections().total() as u64, (1 << 32) + 2);
        assert_eq!(
            WaypointTable::from_bytes(&bytes).err(),
            Some(WaypointDecodeError::Truncated {
                needed: HEADER_LEN + (1 << 32) + 2,
                got: 66
            })
        );
        h.nodes = u32::MAX;
        h.lattice = [u16::MAX; 2];
        h.has_lengths = true;
        assert_eq!(h.sections().lengths, usize::MAX);
        assert_eq!(h.validate(), Err(WaypointHeaderError::BadNodeCount));
    }

    #[test]
    fn rejects_each_malformation_with_its_error() {
        let f = file();
        let decode = |b: &[u8]| WaypointTable::from_bytes(b).map(|_| ());
        assert_eq!(
            decode(&f[..10]),
            Err(WaypointDecodeError::Truncated {
                needed: 64,
                got: 10
            })
        );
        assert!(matches!(
            decode(&f[..f.len() - 1]),
            Err(WaypointDecodeError::Truncated { .. })
        ));
        let mut long = f.clone();
        long.push(0);
        assert!(matches!(
            decode(&long),
            Err(WaypointDecodeError::Oversized { .. })
        ));
        let mut m = f.clone();
        m[1] = b'X';
        assert_eq!(decode(&m), Err(WaypointDecodeError::BadMagic));
        let mut m = f.clone();
        m[8] = 9;
        assert_eq!(decode(&m), Err(WaypointDecodeError::UnsupportedVersion(9)));
        let mut m = f.clone();
        m[10] = 96;
        assert_eq!(decode(&m), Err(WaypointDecodeError::BadHeaderLength(96)));
        let mut m = f.clone();
        m[12] = 2;
        assert_eq!(decode(&m), Err(WaypointDecodeError::UnknownFlags(2)));
        let mut m = f.clone();
        m[16..20].copy_from_slice(&0u32.to_le_bytes());
        assert_eq!(
            decode(&m),
            Err(WaypointDecodeError::BadHeader(
                WaypointHeaderError::BadNodeCount
            ))
        );
        let mut m = f.clone();
        m[36..40].copy_from_slice(&(-1.0f32).to_le_bytes());
        assert_eq!(
            decode(&m),
            Err(WaypointDecodeError::BadHeader(WaypointHeaderError::BadStep))
        );
        let mut m = f.clone();
        m[70] ^= 1;
        assert!(matches!(
            decode(&m),
            Err(WaypointDecodeError::BadChecksum { .. })
        ));
    }

    #[test]
    fn a_lattice_that_disagrees_with_its_nodes_is_refused() {
        let f = file();
        let t = WaypointTable::from_bytes(&f).unwrap();
        let header = *t.header();
        let (nodes, rest) = f[64..].split_at(220);
        let (lattice, next) = rest.split_at(12);
        let mut lattice = lattice.to_vec();
        lattice.swap(0, 2);
        lattice.swap(1, 3);
        let mut g = header.encode(&[nodes, &lattice, next]).unwrap().to_vec();
        g.extend_from_slice(nodes);
        g.extend_from_slice(&lattice);
        g.extend_from_slice(next);
        assert_eq!(
            WaypointTable::from_bytes(&g).map(|_| ()),
            Err(WaypointDecodeError::InconsistentLattice { index: 0 })
        );
        assert_eq!(
            header.encode(&[nodes, &lattice]),
            Err(WaypointEncodeError::SectionLengths)
        );
    }

    #[test]
    fn every_single_bit_flip_is_caught() {
        let f = file();
        for byte in 0..f.len() {
            for bit in 0..8 {
                let mut m = f.clone();
                m[byte] ^= 1 << bit;
                assert!(WaypointTable::from_bytes(&m).is_err(), "flip {byte}:{bit}");
            }
        }
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let _ = WaypointTable::from_bytes(&bytes);
        }

        #[test]
        fn arbitrary_tails_behind_a_valid_header_never_panic(
            cut in 0usize..=311, tail in proptest::collection::vec(any::<u8>(), 0..200),
        ) {
            let mut bytes = file();
            bytes.truncate(cut);
            bytes.extend_from_slice(&tail);
            if let Ok(t) = WaypointTable::from_bytes(&bytes) {
                for i in 0..t.node_count() {
                    for j in 0..t.node_count() {
                        let _ = t.next_hop(i, j);
                    }
                }
            }
        }
    }
}
