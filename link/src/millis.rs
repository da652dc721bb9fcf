//! The bound on the nodes' millisecond options: 1 ms to an hour.
//!
//! A deadline of `now + u64::MAX ms` overflows `Instant` (a panic), and 0 ms is a wait that
//! never waits. Both binaries refuse them at the command line (clap takes [`parse_millis`] as
//! its value parser); `vnplv node` (started by `vnplv run`, which checks its own options first)
//! holds them to the same range.

/// The longest wait, timeout or period a node takes, milliseconds: an hour.
pub const MAX_MS: u64 = 3_600_000;

/// Why a millisecond option is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MillisError {
    /// Not a whole number.
    #[error("{0:?} is not a whole number of milliseconds")]
    NotANumber(String),
    /// Outside 1 ..= [`MAX_MS`].
    #[error("{0} ms is not in 1..={MAX_MS} (1 ms to an hour)")]
    OutOfRange(u64),
}

/// A millisecond option, 1 ..= [`MAX_MS`].
///
/// ```
/// use vnplv_link::{MAX_MS, MillisError, parse_millis};
/// assert_eq!(parse_millis("20"), Ok(20));
/// assert_eq!(parse_millis("0"), Err(MillisError::OutOfRange(0)));
/// assert!(parse_millis(&(MAX_MS + 1).to_string()).is_err());
/// assert!(parse_millis("1.5").is_err());
/// ```
pub fn parse_millis(s: &str) -> Result<u64, MillisError> {
    let ms: u64 = s
        .trim()
        .parse()
        .map_err(|_| MillisError::NotANumber(s.into()))?;
    if (1..=MAX_MS).contains(&ms) {
        Ok(ms)
    } else {
        Err(MillisError::OutOfRange(ms))
    }
}
