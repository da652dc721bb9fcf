//! Little-endian fields at fixed offsets of a file header, the one way every format here reads
//! its header. The offsets are constants of each format, inside the fixed-size header array.

/// The `u16` at `at`.
pub(crate) fn u16_at<const N: usize>(h: &[u8; N], at: usize) -> u16 {
    u16::from_le_bytes([h[at], h[at + 1]])
}

/// The `u32` at `at`.
pub(crate) fn u32_at<const N: usize>(h: &[u8; N], at: usize) -> u32 {
    u32::from_le_bytes([h[at], h[at + 1], h[at + 2], h[at + 3]])
}

/// The `f32` at `at`.
pub(crate) fn f32_at<const N: usize>(h: &[u8; N], at: usize) -> f32 {
    f32::from_bits(u32_at(h, at))
}

/// The `f64` at `at`.
pub(crate) fn f64_at<const N: usize>(h: &[u8; N], at: usize) -> f64 {
    f64::from_bits(u64::from(u32_at(h, at)) | (u64::from(u32_at(h, at + 4)) << 32))
}
