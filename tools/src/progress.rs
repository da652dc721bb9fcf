//! Progress of the long commands (`eval`, `run`, `soak`), on a terminal or not.
//!
//! indicatif draws nothing when stderr is not a terminal, so under `nohup`, CI or `tee` a
//! ten-minute eval said nothing until its end. Then a plain line goes out instead, at most
//! every few seconds and at the end.

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often a line goes out without a terminal.
const LINE_EVERY: Duration = Duration::from_secs(5);

/// A bar of missions, or lines when nothing would draw it.
pub struct Progress {
    bar: indicatif::ProgressBar,
    what: String,
    /// When the last line went out (`None`: on a terminal, the bar is drawn instead).
    last_line: Option<Mutex<Instant>>,
}

impl Progress {
    /// A bar over missions: `template` for a terminal, with `message` as its `{msg}`; `what`
    /// starts each line.
    pub fn new(template: &str, message: String, what: &str) -> Self {
        let bar = indicatif::ProgressBar::new(0).with_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(message);
        let what = what.to_string();
        let last_line = bar.is_hidden().then(|| Mutex::new(Instant::now()));
        Self {
            bar,
            what,
            last_line,
        }
    }

    /// `done` of `total` missions (a `total` of 0: not known, as a soak of so many minutes).
    pub fn set(&self, done: usize, total: usize) {
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
        let Some(last) = &self.last_line else { return };
        let Ok(mut last) = last.lock() else { return };
        let finished = total > 0 && done >= total;
        if finished || last.elapsed() >= LINE_EVERY {
            *last = Instant::now();
            let elapsed = self.bar.elapsed().as_secs();
            if total > 0 {
                eprintln!("{}: {done}/{total} missions, {elapsed} s", self.what);
            } else {
                eprintln!("{}: {done} missions, {elapsed} s", self.what);
            }
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
