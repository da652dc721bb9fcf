//! The machine's own hiccups: how often, and for how long, a thread that never yields is kept
//! from running (interrupts, the hypervisor taking the vCPU, another task scheduled in).
//!
//! A round trip of a few microseconds is only as steady as the cores it runs on: a hiccup of
//! 10 µs that lands in one delays it by 10 µs, whatever the code does. `vnplv bench ipc`
//! measures them beside the round trips, so a p99 can be read against the machine it came from
//! (the job `sysjitter` and `cyclictest` do for real-time Linux, without a C tool to install).
//!
//! Which CPUs a hiccup stops matters as much as how long it is. A round trip between two CPUs
//! is delayed by a hiccup that stops one of them while the other goes on; one that stops both
//! at once (a virtual machine paused whole, timer ticks that fire together) delays it only
//! when it falls inside the round trip itself. So the measure also counts, per thread, the
//! hiccups no other thread had at the same time ([`unshared`]).
//!
//! ```
//! use vnplv_tools::hiccups::GapTally;
//!
//! // Clock reads 30 ns apart, but for one 12 µs gap.
//! let mut reads: Vec<u64> = (0..1000).map(|i| i * 30).collect();
//! for r in &mut reads[500..] {
//!     *r += 12_000;
//! }
//! let t = GapTally::of_reads(reads);
//! assert_eq!((t.over_2us, t.over_5us, t.over_20us), (1, 1, 0));
//! assert_eq!(t.longest_ns, 12_030);
//! ```

use std::time::{Duration, Instant};

use serde::Serialize;

/// A gap shorter than this is the reading loop itself, not a hiccup.
const HICCUP_NS: u64 = 2_000;

/// The gaps between successive reads of a clock by one thread.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GapTally {
    /// Gaps of at least 2 µs.
    pub over_2us: u64,
    /// Gaps of at least 5 µs.
    pub over_5us: u64,
    /// Gaps of at least 20 µs.
    pub over_20us: u64,
    /// The longest gap, ns.
    pub longest_ns: u64,
    /// The gaps of at least 2 µs put together, ns.
    pub lost_ns: u64,
    /// From the first read to the last, ns.
    pub span_ns: u64,
}

impl GapTally {
    /// Counts the gap between two successive reads.
    pub fn add(&mut self, gap_ns: u64) {
        self.span_ns += gap_ns;
        self.longest_ns = self.longest_ns.max(gap_ns);
        if gap_ns >= HICCUP_NS {
            self.over_2us += 1;
            self.lost_ns += gap_ns;
        }
        self.over_5us += u64::from(gap_ns >= 5_000);
        self.over_20us += u64::from(gap_ns >= 20_000);
    }

    /// The tally of clock reads (ns, non-decreasing; a read earlier than the one before counts
    /// as no gap).
    pub fn of_reads(reads: impl IntoIterator<Item = u64>) -> Self {
        let mut t = Self::default();
        let mut reads = reads.into_iter();
        let Some(mut last) = reads.next() else {
            return t;
        };
        for r in reads {
            t.add(r.saturating_sub(last));
            last = last.max(r);
        }
        t
    }

    /// Both tallies as one.
    pub fn merged(self, o: Self) -> Self {
        Self {
            over_2us: self.over_2us + o.over_2us,
            over_5us: self.over_5us + o.over_5us,
            over_20us: self.over_20us + o.over_20us,
            longest_ns: self.longest_ns.max(o.longest_ns),
            lost_ns: self.lost_ns + o.lost_ns,
            span_ns: self.span_ns + o.span_ns,
        }
    }
}

/// One hiccup of one thread: from `start_ns` (since the measure's common start) for `len_ns`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gap {
    /// When the thread stopped running, ns since the measure began.
    pub start_ns: u64,
    /// For how long, ns.
    pub len_ns: u64,
}

impl Gap {
    fn overlaps(self, o: Self) -> bool {
        self.start_ns < o.start_ns + o.len_ns && o.start_ns < self.start_ns + self.len_ns
    }
}

/// Of each thread's gaps (each list in order of start, as a thread records them), those that
/// overlap no other thread's gap: the hiccups that kept one thread from running while the
/// others ran.
///
/// ```
/// use vnplv_tools::hiccups::{Gap, unshared};
///
/// let g = |start_ns, len_ns| Gap { start_ns, len_ns };
/// // Both threads stopped around 10 µs; only the second at 50 µs.
/// let a = vec![g(10_000, 3_000)];
/// let b = vec![g(11_000, 4_000), g(50_000, 2_500)];
/// assert_eq!(unshared(&[a, b]), vec![vec![], vec![g(50_000, 2_500)]]);
/// ```
pub fn unshared(threads: &[Vec<Gap>]) -> Vec<Vec<Gap>> {
    threads
        .iter()
        .enumerate()
        .map(|(i, gaps)| {
            // One cursor per other thread: gaps come in order, so each list is walked once.
            let mut next = vec![0usize; threads.len()];
            gaps.iter()
                .copied()
                .filter(|&g| {
                    !threads.iter().enumerate().any(|(j, others)| {
                        if j == i {
                            return false;
                        }
                        while others
                            .get(next[j])
                            .is_some_and(|o| o.start_ns + o.len_ns <= g.start_ns)
                        {
                            next[j] += 1;
                        }
                        others.get(next[j]).is_some_and(|&o| o.overlaps(g))
                    })
                })
                .collect()
        })
        .collect()
}

/// What the spinning threads met, per thread and second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hiccups {
    /// Threads spinning at once (one per CPU, as the loop's two busy-polling processes are).
    pub threads: usize,
    /// How long each spun, s.
    pub seconds: f64,
    /// Hiccups of at least 2 µs, per thread and second.
    pub over_2us_per_s: f64,
    /// Of at least 5 µs.
    pub over_5us_per_s: f64,
    /// Of at least 20 µs.
    pub over_20us_per_s: f64,
    /// The longest, ns.
    pub longest_ns: u64,
    /// Share of the time the threads were kept from running.
    pub lost_share: f64,
    /// Hiccups of at least 2 µs that no other CPU's thread had at the same time, per thread
    /// and second: on two CPUs, those are the ones that delay a round trip between them while
    /// it waits (on more, a stall shared with a CPU the round trip does not use counts as
    /// shared). `None` with one thread, or when a thread met more than it could keep.
    pub alone_over_2us_per_s: Option<f64>,
    /// Of at least 20 µs, no other thread having one at the same time.
    pub alone_over_20us_per_s: Option<f64>,
}

impl Hiccups {
    /// The summary of `tally`, summed over `threads` threads, and of the gaps each thread had
    /// alone (`None`: not known).
    pub fn of_tally(tally: GapTally, threads: usize, alone: Option<&[Vec<Gap>]>) -> Self {
        let thread_s = (tally.span_ns as f64 / 1e9).max(f64::MIN_POSITIVE);
        // Rounded to what the measure can tell: a tenth of a hiccup a second, a millisecond.
        let per_s = |n: u64| (n as f64 / thread_s * 10.0).round() / 10.0;
        let alone_at_least = |ns: u64| {
            alone.map(|a| per_s(a.iter().flatten().filter(|g| g.len_ns >= ns).count() as u64))
        };
        Self {
            threads,
            seconds: (thread_s / threads.max(1) as f64 * 1e3).round() / 1e3,
            over_2us_per_s: per_s(tally.over_2us),
            over_5us_per_s: per_s(tally.over_5us),
            over_20us_per_s: per_s(tally.over_20us),
            longest_ns: tally.longest_ns,
            lost_share: tally.lost_ns as f64 / tally.span_ns.max(1) as f64,
            alone_over_2us_per_s: alone_at_least(HICCUP_NS),
            alone_over_20us_per_s: alone_at_least(20_000),
        }
    }
}

/// Gaps a thread keeps a second of measure: well above the 2,000–5,000 a second met on a noisy
/// virtual machine.
const GAPS_KEPT_PER_S: f64 = 50_000.0;

/// Spins `threads` threads at once for `time`, each reading the clock as fast as it can.
pub fn measure(threads: usize, time: Duration) -> Hiccups {
    let threads = threads.max(1);
    let epoch = Instant::now();
    // At most 16 MB a thread; a measure longer than 20 s that meets more gives no alone counts.
    let kept = (time.as_secs_f64() * GAPS_KEPT_PER_S).clamp(1_000.0, 1e6) as usize;
    // All start together: a thread spinning while another has not begun would count its
    // gaps as alone.
    let start_line = std::sync::Barrier::new(threads);
    let spin = || {
        // Kept in room taken and touched beforehand: a reallocation, or the first write to a
        // page, would be a hiccup of its own.
        let mut gaps = vec![
            Gap {
                start_ns: 0,
                len_ns: 0
            };
            kept
        ];
        gaps.clear();
        let mut lost_some = false;
        start_line.wait();
        let start = Instant::now();
        let mut last = start;
        let mut t = GapTally::default();
        while last.duration_since(start) < time {
            let now = Instant::now();
            let gap_ns = now.duration_since(last).as_nanos() as u64;
            t.add(gap_ns);
            if gap_ns >= HICCUP_NS {
                if gaps.len() < gaps.capacity() {
                    let start_ns = last.duration_since(epoch).as_nanos() as u64;
                    gaps.push(Gap {
                        start_ns,
                        len_ns: gap_ns,
                    });
                } else {
                    lost_some = true;
                }
            }
            last = now;
        }
        (t, (!lost_some).then_some(gaps))
    };
    let runs: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads).map(|_| s.spawn(spin)).collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    let tally = runs
        .iter()
        .map(|r| r.0)
        .fold(GapTally::default(), GapTally::merged);
    let gaps: Option<Vec<Vec<Gap>>> = runs.into_iter().map(|r| r.1).collect();
    let alone = gaps.filter(|g| g.len() >= 2).map(|g| unshared(&g));
    Hiccups::of_tally(tally, threads, alone.as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_fall_in_every_band_they_reach() {
        let t = GapTally::of_reads([0, 1_000, 3_000, 8_000, 30_000, 30_050]);
        assert_eq!((t.over_2us, t.over_5us, t.over_20us), (3, 2, 1));
        assert_eq!(t.longest_ns, 22_000);
        assert_eq!(t.lost_ns, 2_000 + 5_000 + 22_000);
        assert_eq!(t.span_ns, 30_050);
    }

    #[test]
    fn no_reads_or_one_read_is_no_gap() {
        assert_eq!(GapTally::of_reads([]), GapTally::default());
        assert_eq!(GapTally::of_reads([7]), GapTally::default());
    }

    #[test]
    fn a_clock_going_back_counts_no_gap_and_no_span() {
        let t = GapTally::of_reads([10_000, 4_000, 10_500]);
        assert_eq!(t.span_ns, 500);
        assert_eq!(t.over_2us, 0);
    }

    #[test]
    fn rates_are_per_thread_and_second() {
        let one = GapTally::of_reads([0, 5_000, 1_000_000_000]);
        let h = Hiccups::of_tally(one.merged(one), 2, None);
        assert_eq!(h.seconds, 1.0);
        assert_eq!(h.over_5us_per_s, 2.0);
        assert_eq!(h.over_20us_per_s, 1.0);
        assert!((h.lost_share - 1.0).abs() < 1e-12);
        assert_eq!(h.alone_over_2us_per_s, None);
    }

    #[test]
    fn hiccups_alone_are_counted_per_thread_and_second_by_length() {
        let span = GapTally::of_reads([0, 1_000_000_000]);
        let g = |start_ns, len_ns| Gap { start_ns, len_ns };
        let alone = [vec![g(0, 2_000), g(10, 30_000)], vec![g(5, 25_000)]];
        let h = Hiccups::of_tally(span.merged(span), 2, Some(&alone));
        assert_eq!(h.alone_over_2us_per_s, Some(1.5));
        assert_eq!(h.alone_over_20us_per_s, Some(1.0));
    }

    fn g(start_ns: u64, len_ns: u64) -> Gap {
        Gap { start_ns, len_ns }
    }

    #[test]
    fn gaps_that_only_touch_end_to_start_are_not_shared() {
        let a = vec![g(0, 1_000)];
        let b = vec![g(1_000, 1_000)];
        assert_eq!(unshared(&[a.clone(), b.clone()]), vec![a, b]);
    }

    #[test]
    fn a_long_gap_is_shared_with_every_short_one_inside_it() {
        let a = vec![g(0, 100_000)];
        let b = vec![g(10_000, 2_000), g(50_000, 2_000), g(200_000, 2_000)];
        assert_eq!(
            unshared(&[a, b]),
            vec![vec![], vec![g(200_000, 2_000)]],
            "the gaps inside the long one are shared, the one after it is not"
        );
    }

    #[test]
    fn a_gap_shared_with_any_one_of_several_threads_is_shared() {
        let a = vec![g(0, 3_000), g(20_000, 3_000)];
        let b = vec![g(1_000, 3_000)];
        let c = vec![g(21_000, 3_000)];
        assert_eq!(unshared(&[a, b, c]), vec![vec![], vec![], vec![]]);
    }

    #[test]
    fn one_thread_has_every_gap_alone() {
        let a = vec![g(0, 3_000), g(20_000, 3_000)];
        assert_eq!(unshared(std::slice::from_ref(&a)), vec![a]);
    }

    #[test]
    fn a_short_measure_spins_for_its_time_on_every_thread() {
        let h = measure(2, Duration::from_millis(20));
        assert_eq!(h.threads, 2);
        assert!(h.seconds >= 0.02, "{h:?}");
        assert!((0.0..=1.0).contains(&h.lost_share), "{h:?}");
        let (alone, all) = (h.alone_over_2us_per_s, h.over_2us_per_s);
        assert!(alone.is_some_and(|a| a <= all), "{h:?}");
    }
}
