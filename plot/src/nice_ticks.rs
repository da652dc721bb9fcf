//! Round values for an axis: steps of 1, 2 or 5 times a power of ten.
//!
//! The usual rule of plotting libraries, for the same reason: a reader adds 1, 2 or 5 at a
//! glance, and the tick labels stay short.

/// The ticks of an axis, evenly `step` apart, and the range they span.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// The tick values, increasing; the first is the axis's low end and the last its high.
    pub values: Vec<f64>,
    /// The distance between two ticks.
    pub step: f64,
}

impl Ticks {
    /// At most `max` + 1 ticks (`max` at least 2: a range across 0 needs two intervals), the
    /// first at or below `lo` and the last at or above `hi`. A range that is empty, reversed
    /// or not finite is read as a unit one (or a billionth of its magnitude, if more) about
    /// what is finite of it, so that a run with no data yet still gets an axis.
    ///
    /// ```
    /// use vnplv_plot::nice_ticks::Ticks;
    /// let t = Ticks::covering(3.0, 97.0, 5);
    /// assert_eq!(t.values, [0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
    /// assert_eq!(t.label(40.0), "40");
    /// assert_eq!(Ticks::covering(0.0, 300_000.0, 6).label(150_000.0), "150k");
    /// assert_eq!(Ticks::covering(-0.013, 0.0, 4).values.len(), 4);
    /// ```
    pub fn covering(lo: f64, hi: f64, max: usize) -> Self {
        let (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
            (true, true) if hi >= lo => (lo, hi),
            (true, _) => (lo, lo),
            (false, true) => (hi, hi),
            (false, false) => (0.0, 1.0),
        };
        // A range too narrow for its magnitude (a point, 1e17 ± 0.5 being 1e17) or too wide
        // for an f64 is widened or narrowed about its middle, so that a step exists.
        let (lo, hi) = if (hi - lo).is_finite()
            && hi - lo >= lo.abs().max(hi.abs()) * 1e-9
            && hi - lo >= 1e-300
        {
            (lo, hi)
        } else {
            // Within half the f64 range, so that the axis's ends are finite too.
            let mid = if (hi - lo).is_finite() {
                lo / 2.0 + hi / 2.0
            } else {
                0.0
            }
            .clamp(-f64::MAX / 4.0, f64::MAX / 4.0);
            let half = (mid.abs() * 1e-9).max(0.5);
            (mid - half, mid + half)
        };
        let intervals = max.max(2) as f64;
        let fits = |s: f64| (hi / s).ceil() - (lo / s).floor() <= intervals;
        // The smallest round step that fits, from one at or below the range's share of an
        // interval: a step past the whole range spans two intervals at most, a few decades up.
        let mut power = 10f64.powf(((hi - lo) / intervals).log10().floor());
        let mut step = hi - lo;
        for _ in 0..32 {
            if let Some(s) = [1.0, 2.0, 5.0]
                .map(|m| m * power)
                .into_iter()
                .find(|&s| fits(s))
            {
                step = s;
                break;
            }
            power *= 10.0;
        }
        let (first, last) = ((lo / step).floor() as i64, (hi / step).ceil() as i64);
        // Multiples of the step, not sums of it: 0.1 + 0.2 would print 0.30000000000000004.
        let values = (first..=last).map(|k| k as f64 * step + 0.0).collect();
        Self { values, step }
    }

    /// The low and high ends of the axis.
    pub fn range(&self) -> [f64; 2] {
        [
            self.values.first().copied().unwrap_or(0.0),
            self.values.last().copied().unwrap_or(1.0),
        ]
    }

    /// `v` written with as many decimals as the step needs; thousands as `k` when the step
    /// is a thousand or more (but 0 as `0`, not `0k`).
    pub fn label(&self, v: f64) -> String {
        let (v, step, suffix) = if self.step >= 1000.0 && v != 0.0 {
            (v / 1000.0, self.step / 1000.0, "k")
        } else {
            (v, self.step, "")
        };
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        // `+ 0.0` turns a -0 into 0, so that no tick reads "-0".
        format!("{:.*}{suffix}", decimals.min(9), v + 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range_in_at_most_max_intervals() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..10_000 {
            let scale = 10f64.powf(next() * 14.0 - 7.0);
            let lo = (next() - 0.5) * scale;
            let hi = lo + next() * scale + 1e-12 * scale;
            let max = 2 + (next() * 9.0) as usize;
            let t = Ticks::covering(lo, hi, max);
            let [a, b] = t.range();
            assert!(a <= lo && b >= hi, "{lo}..{hi}: {a}..{b}");
            assert!(
                t.values.len() - 1 <= max,
                "{lo}..{hi} max {max}: {:?}",
                t.values
            );
            let mantissa = t.step / 10f64.powf(t.step.log10().floor());
            assert!(
                [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9),
                "step {}",
                t.step
            );
            assert!(t.values.windows(2).all(|w| w[1] > w[0]));
        }
    }

    #[test]
    fn labels_carry_the_decimals_the_step_needs_and_never_minus_zero() {
        let t = Ticks::covering(0.0, 1.0, 5);
        assert!((t.step - 0.2).abs() < 1e-12);
        let labels: Vec<String> = t.values.iter().map(|&v| t.label(v)).collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let t = Ticks::covering(-3.0, -0.2, 3);
        assert!(t.values.iter().all(|&v| t.label(v) != "-0"));
        let t = Ticks::covering(0.0, 25_000.0, 5);
        assert_eq!(t.label(25_000.0), "25k");
        assert_eq!(t.label(0.0), "0");
        assert_eq!(Ticks::covering(f64::NAN, f64::NAN, 4).range(), [0.0, 1.0]);
        assert_eq!(Ticks::covering(7.0, 7.0, 4).range(), [6.5, 7.5]);
    }

    #[test]
    fn ranges_too_narrow_or_too_wide_for_an_f64_still_get_an_axis() {
        // Each looped for ever: a step of 0 (1e17 ± 0.5 is 1e17; 5e-324 wide) or a range
        // past the largest f64.
        for (lo, hi) in [
            (1e17, 1e17),
            (0.0, 5e-324),
            (-1e308, 1e308),
            (f64::MAX, f64::MAX),
        ] {
            let t = Ticks::covering(lo, hi, 5);
            assert!(
                t.values.len() >= 2 && t.values.len() <= 6,
                "{lo} {hi}: {t:?}"
            );
            assert!(t.values.iter().all(|v| v.is_finite()), "{lo} {hi}: {t:?}");
        }
    }
}
