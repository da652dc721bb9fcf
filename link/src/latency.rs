//! Round-trip samples in a fixed-size log-linear histogram, and their percentiles.
//!
//! Fixed size because a soak records millions of ticks: the histogram's memory is allocated
//! once, so recording neither allocates nor grows the process. Values below 1,024 ns are exact;
//! above, each power of two is cut into 64 buckets (1.6% resolution), up to 2⁴⁰ ns (18 min).

use serde::Serialize;

const EXACT: usize = 1024;
const SUB: usize = 64;
const TOP_EXP: usize = 40;
const BUCKETS: usize = EXACT + (TOP_EXP - 10) * SUB;

/// Nanosecond samples.
#[derive(Debug, Clone)]
pub struct Latencies {
    counts: Box<[u64]>,
    n: u64,
    max: u64,
}

/// p50, p99 and max of some samples, nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
pub struct LatencySummary {
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Largest.
    pub max: u64,
    /// How many samples.
    pub samples: u64,
}

impl Default for Latencies {
    fn default() -> Self {
        Self {
            counts: vec![0; BUCKETS].into_boxed_slice(),
            n: 0,
            max: 0,
        }
    }
}

fn bucket(v: u64) -> usize {
    if (v as usize) < EXACT {
        return v as usize;
    }
    let e = 63 - v.leading_zeros() as usize;
    if e >= TOP_EXP {
        return BUCKETS - 1;
    }
    let mantissa = ((v >> (e - 6)) as usize) & (SUB - 1);
    EXACT + (e - 10) * SUB + mantissa
}

fn lower_bound(b: usize) -> u64 {
    if b < EXACT {
        return b as u64;
    }
    let (e, m) = ((b - EXACT) / SUB + 10, (b - EXACT) % SUB);
    (1u64 << e) + ((m as u64) << (e - 6))
}

impl Latencies {
    /// One sample.
    pub fn record(&mut self, ns: u64) {
        self.counts[bucket(ns)] += 1;
        self.n += 1;
        self.max = self.max.max(ns);
    }

    /// Adds another set's samples.
    pub fn merge(&mut self, other: &Latencies) {
        for (a, b) in self.counts.iter_mut().zip(other.counts.iter()) {
            *a += b;
        }
        self.n += other.n;
        self.max = self.max.max(other.max);
    }

    /// Samples recorded.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Nearest-rank percentiles, each the lower bound of its bucket (all 0 without samples).
    pub fn summary(&self) -> LatencySummary {
        let rank = |p: f64| {
            let want = ((p * self.n as f64).ceil() as u64).max(1);
            let mut seen = 0;
            for (b, c) in self.counts.iter().enumerate() {
                seen += c;
                if seen >= want {
                    return lower_bound(b).min(self.max);
                }
            }
            self.max
        };
        if self.n == 0 {
            return LatencySummary::default();
        }
        LatencySummary {
            p50: rank(0.50),
            p99: rank(0.99),
            max: self.max,
            samples: self.n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let mut l = Latencies::default();
        assert_eq!(l.summary(), LatencySummary::default());
        for v in 1..=100 {
            l.record(v);
        }
        let s = l.summary();
        assert_eq!((s.p50, s.p99, s.max, s.samples), (50, 99, 100, 100));
    }

    #[test]
    fn large_values_keep_two_percent() {
        for v in [1_024u64, 5_000, 123_456, 9_999_999, 1 << 39] {
            let lb = lower_bound(bucket(v));
            assert!(lb <= v && v - lb <= v / 60, "{v} -> {lb}");
        }
        let mut l = Latencies::default();
        l.record(u64::MAX);
        assert_eq!(l.summary().max, u64::MAX);
    }
}
