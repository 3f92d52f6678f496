//! Progress of a long run on stderr: indicatif's bar on a terminal, and where stderr is not
//! one (a script, a scheduler's log) a line from the first second on and every few seconds
//! after, with the simulated time, the steps and the time left, so that a run started by a
//! batch system shows that it is alive and how long it will take.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The first line where stderr is not a terminal, after the run's start.
pub const FIRST_LINE: Duration = Duration::from_secs(1);
/// The lines after the first.
pub const EVERY: Duration = Duration::from_secs(5);

/// One run's progress.
pub struct RunProgress {
    label: String,
    end_time: f64,
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
    /// When the last line was written (None: none yet), and the last report.
    last: Mutex<(Option<Instant>, Option<At>)>,
}

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct At {
    /// Fraction done (0..1).
    pub fraction: f64,
    /// Simulated time (s).
    pub time: f64,
    /// Time steps taken.
    pub steps: u64,
}

impl RunProgress {
    /// The progress of a run labelled `label` (`breakage mill`, a sweep's run) that ends at
    /// `end_time` (s) of simulated time at the latest: a bar in `multi` (or on its own) on a
    /// terminal, lines otherwise.
    pub fn new(label: &str, end_time: f64, multi: Option<&indicatif::MultiProgress>) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let pb = indicatif::ProgressBar::new(1000);
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} (eta {eta})",
                )
                .expect("valid template"),
            );
            pb.set_prefix(label.to_string());
            match multi {
                Some(m) => m.add(pb),
                None => pb,
            }
        });
        RunProgress {
            label: label.to_string(),
            end_time,
            bar,
            start: Instant::now(),
            last: Mutex::new((None, None)),
        }
    }

    /// Reports `at`: the bar moves, or a line is written if one is due.
    pub fn update(&self, at: At) {
        if let Some(pb) = &self.bar {
            pb.set_position((at.fraction.clamp(0.0, 1.0) * 1000.0) as u64);
            pb.set_message(format!("t = {:.2} ms", at.time * 1e3));
            return;
        }
        let now = Instant::now();
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        last.1 = Some(at);
        let due = match last.0 {
            None => now.duration_since(self.start) >= FIRST_LINE,
            Some(t) => now.duration_since(t) >= EVERY,
        };
        if due {
            last.0 = Some(now);
            eprintln!("{}", self.line(at, now.duration_since(self.start)));
        }
    }

    /// The line for `at` after `elapsed` of wall time.
    pub fn line(&self, at: At, elapsed: Duration) -> String {
        let s = elapsed.as_secs_f64();
        let left = if at.fraction > 0.0 && at.fraction < 1.0 {
            format!(
                ", about {} left",
                duration(s * (1.0 - at.fraction) / at.fraction)
            )
        } else {
            String::new()
        };
        format!(
            "{}: t = {:.2} ms of at most {:.1} ms ({:.1} %), {} steps, {} elapsed{left}",
            self.label,
            at.time * 1e3,
            self.end_time * 1e3,
            100.0 * at.fraction,
            at.steps,
            duration(s)
        )
    }

    /// Ends the bar, or writes the last report's line where lines are written (a log ends
    /// with where the run stopped and what it took).
    pub fn finish(&self) {
        if let Some(pb) = &self.bar {
            pb.finish_and_clear();
        } else if let Ok(last) = self.last.lock() {
            if let Some(at) = last.1 {
                eprintln!("{} (done)", self.line(at, self.start.elapsed()));
            }
        }
    }
}

/// A wall time as people read it: seconds, minutes, hours or days.
pub fn duration(s: f64) -> String {
    if !s.is_finite() {
        "?".into()
    } else if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86_400.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_says_where_the_run_is_and_how_long_it_has_left() {
        let p = RunProgress {
            label: "breakage mill".into(),
            end_time: 0.3,
            bar: None,
            start: Instant::now(),
            last: Mutex::new((None, None)),
        };
        let at = At {
            fraction: 0.25,
            time: 0.075,
            steps: 12_000,
        };
        assert_eq!(
            p.line(at, Duration::from_secs(60)),
            "breakage mill: t = 75.00 ms of at most 300.0 ms (25.0 %), 12000 steps, 60 s elapsed, about 3.0 min left"
        );
        assert_eq!(duration(7200.0), "2.0 h");
        assert_eq!(duration(3.0 * 86_400.0), "3.0 days");
    }
}
