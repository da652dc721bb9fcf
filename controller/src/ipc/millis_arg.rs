//! The bound on the nodes' millisecond options: 1 ms to an hour.
//!
//! A deadline of `now + u64::MAX ms` overflows `Instant` (a panic), and 0 ms is a wait that
//! never waits. Both binaries refuse them at the command line; `vnplv node` (started by
//! `vnplv run`, which checks its own options first) holds them to the same range.

/// The longest wait, timeout or period a node takes, milliseconds: an hour.
pub const MAX_MS: u64 = 3_600_000;

/// clap's parser for a millisecond option, 1 ..= [`MAX_MS`].
pub fn millis_arg() -> clap::builder::RangedU64ValueParser {
    clap::value_parser!(u64).range(1..=MAX_MS)
}
