//! The checksum of every file the onboard core reads: CRC-32 (ISO-HDLC, the zlib/PNG one).
//!
//! It catches the torn writes and bit flips that storage on a vessel suffers; it is not a
//! signature. The `crc` crate's table-driven implementation is `no_std` and allocation-free.

use crc::{CRC_32_ISO_HDLC, Crc, Digest};

const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// CRC-32 of the concatenation of `parts`, as if they were one buffer.
///
/// ```
/// use vnplv_interfaces::checksum::crc32;
/// assert_eq!(crc32(&[b"123456789"]), 0xCBF4_3926); // the standard check value
/// assert_eq!(crc32(&[b"1234", b"56789"]), 0xCBF4_3926);
/// ```
pub fn crc32(parts: &[&[u8]]) -> u32 {
    let mut d: Digest<'_, u32> = CRC32.digest();
    for p in parts {
        d.update(p);
    }
    d.finalize()
}
