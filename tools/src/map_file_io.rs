//! A map folder on disk: `map.bin` read into memory, validated once, viewed as a `LandGrid`.

use std::path::{Path, PathBuf};

use vnplv_interfaces::{FrameError, LandGrid, LocalFrame, MapDecodeError};

/// Why a map folder could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum MapOpenError {
    /// `map.bin` could not be read.
    #[error("{path}: {err}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        err: std::io::Error,
    },
    /// `map.bin` is not valid.
    #[error("{path}: {err}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// Why.
        err: MapDecodeError,
    },
    /// The header's reference point gives no frame (cannot happen for a decoded file).
    #[error("{path}: {err}")]
    Frame {
        /// The file.
        path: PathBuf,
        /// Why.
        err: FrameError,
    },
}

/// The bytes of a valid `map.bin`.
#[derive(Debug, Clone)]
pub struct MapFile {
    /// Where it was read from.
    pub path: PathBuf,
    bytes: Vec<u8>,
}

impl MapFile {
    /// Reads and validates `DIR/map.bin` (or the file itself if `path` is a file).
    pub fn open(path: &Path) -> Result<MapFile, MapOpenError> {
        let path = if path.is_dir() {
            path.join("map.bin")
        } else {
            path.to_path_buf()
        };
        let bytes = std::fs::read(&path).map_err(|err| MapOpenError::Io {
            path: path.clone(),
            err,
        })?;
        LandGrid::from_bytes(&bytes).map_err(|err| MapOpenError::Decode {
            path: path.clone(),
            err,
        })?;
        Ok(MapFile { path, bytes })
    }

    /// The land grid (decoded again: a header and a checksum, well under a millisecond).
    pub fn grid(&self) -> Result<LandGrid<'_>, MapOpenError> {
        LandGrid::from_bytes(&self.bytes).map_err(|err| MapOpenError::Decode {
            path: self.path.clone(),
            err,
        })
    }

    /// The map's local frame.
    pub fn frame(&self) -> Result<LocalFrame, MapOpenError> {
        LocalFrame::new(self.grid()?.header().reference).map_err(|err| MapOpenError::Frame {
            path: self.path.clone(),
            err,
        })
    }

    /// The raw bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}
