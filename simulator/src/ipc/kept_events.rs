//! [`KeptEvents`]: the first events of a run, kept for its record, and a count of the rest.
//!
//! A controller sending a bad command every tick makes an event a tick; kept without a bound,
//! a long soak's record would grow the simulator at tick rate. Every event is still told as it
//! happens (the process log has them all); the record keeps the first ones, where a run's
//! story begins (the first loss, the first rejection), and says how many it left out.

/// At most `capacity` events, the first ones, and how many more came.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptEvents<T> {
    kept: Vec<T>,
    capacity: usize,
    dropped: u64,
}

impl<T> KeptEvents<T> {
    /// An empty record keeping at most `capacity` events.
    pub fn new(capacity: usize) -> Self {
        Self {
            kept: Vec::new(),
            capacity,
            dropped: 0,
        }
    }

    /// Keeps `event` if there is room, or counts it as dropped.
    ///
    /// ```
    /// use vnplv_simulator::ipc::KeptEvents;
    ///
    /// let mut r = KeptEvents::new(2);
    /// for e in ["lost", "found", "lost again"] {
    ///     r.push(e);
    /// }
    /// assert_eq!(r.dropped(), 1);
    /// assert_eq!(r.into_vec(), ["lost", "found"]);
    /// ```
    pub fn push(&mut self, event: T) {
        if self.kept.len() < self.capacity {
            self.kept.push(event);
        } else {
            self.dropped += 1;
        }
    }

    /// Events that came after the record was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// The kept events, in the order they came.
    pub fn into_vec(self) -> Vec<T> {
        self.kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_run_keeps_its_first_events_and_counts_the_rest() {
        let mut r = KeptEvents::new(10_000);
        for i in 0..25_000u32 {
            r.push(i);
        }
        assert_eq!(r.dropped(), 15_000);
        let kept = r.into_vec();
        assert_eq!(kept.len(), 10_000);
        assert!(kept.iter().copied().eq(0..10_000));
    }

    #[test]
    fn a_record_of_no_room_keeps_nothing() {
        let mut r = KeptEvents::new(0);
        r.push(());
        assert_eq!((r.dropped(), r.into_vec().len()), (1, 0));
    }
}
