//! [`RssTrack`]: one process's memory through a soak, from samples to its [`Rss`].

use serde::Serialize;

/// Memory of one process, KiB.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Rss {
    /// After the first tenth of the soak (warm: maps loaded, buffers sized).
    pub warm_kib: u64,
    /// At the end: the last warm sample taken before the last mission ended.
    pub end_kib: u64,
    /// Largest seen.
    pub peak_kib: u64,
    /// `end - warm`, KiB (negative: it shrank).
    pub growth_kib: i64,
}

/// Folds one process's memory samples, as a soak takes them, into its [`Rss`].
///
/// The end is not simply the last sample: one taken after the last mission can fall in the
/// process's exit, after its iceoryx2 ports are freed, 1–1.5 MiB below, more than the soak's
/// 1 MiB goal, so that a leak of that size read as none. A sample becomes the end once a
/// later mission has ended (it was taken while sailing), and only if it was past the warm
/// point (comparable with the warm sample).
#[derive(Debug, Clone, Copy, Default)]
pub struct RssTrack {
    rss: Rss,
    /// The last sample before the warm point: the baseline of a soak too short to reach one
    /// after it.
    cold_kib: u64,
    /// The latest sample, the missions done when it was taken, and whether it was warm.
    latest: (Option<u64>, usize, bool),
}

impl RssTrack {
    /// One sample, `kib` (`None`: unreadable), taken with `missions` ended, `warm` when past
    /// the warm point.
    pub fn sample(&mut self, kib: Option<u64>, missions: usize, warm: bool) {
        if let (Some(end), done, true) = self.latest
            && missions > done
        {
            self.rss.end_kib = end;
        }
        self.latest = (kib, missions, warm);
        if let Some(kib) = kib {
            if !warm {
                self.cold_kib = kib;
            } else if self.rss.warm_kib == 0 {
                self.rss.warm_kib = kib;
            }
            self.rss.peak_kib = self.rss.peak_kib.max(kib);
        }
    }

    /// The memory figures: a soak with no warm sample is warm at its last cold one, and one
    /// with no end ends where it was warm.
    pub fn finish(self) -> Rss {
        let mut r = self.rss;
        if r.warm_kib == 0 {
            r.warm_kib = self.cold_kib;
        }
        if r.end_kib == 0 {
            r.end_kib = r.warm_kib;
        }
        r.growth_kib = r.end_kib as i64 - r.warm_kib as i64;
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(samples: &[(u64, usize, bool)]) -> Rss {
        let mut t = RssTrack::default();
        for &(kib, missions, warm) in samples {
            t.sample(Some(kib), missions, warm);
        }
        t.finish()
    }

    #[test]
    fn the_end_is_the_last_sample_taken_while_sailing_not_one_from_the_exit() {
        // The node's exit, after the last mission (30), freed 1.5 MiB: not the end.
        let r = track(&[
            (10_000, 0, false),
            (15_000, 10, true),
            (15_100, 20, true),
            (15_100, 29, true),
            (13_600, 30, true),
            (13_500, 30, true),
        ]);
        assert_eq!(
            r,
            Rss {
                warm_kib: 15_000,
                end_kib: 15_100,
                peak_kib: 15_100,
                growth_kib: 100,
            }
        );
    }

    #[test]
    fn an_end_is_never_a_sample_from_before_the_warm_point() {
        // Every mission ended between the cold sample and the first warm one.
        let r = track(&[(10_000, 0, false), (14_000, 5, true), (13_000, 5, true)]);
        assert_eq!((r.warm_kib, r.end_kib, r.growth_kib), (14_000, 14_000, 0));
    }

    #[test]
    fn a_soak_too_short_for_a_warm_sample_is_measured_from_its_last_cold_one() {
        let r = track(&[(9_000, 0, false), (10_000, 1, false)]);
        assert_eq!((r.warm_kib, r.end_kib, r.growth_kib), (10_000, 10_000, 0));
        assert_eq!(RssTrack::default().finish(), Rss::default());
    }
}
