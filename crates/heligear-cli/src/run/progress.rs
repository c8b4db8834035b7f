//! Progress of a sweep on stderr: a redrawn bar on a terminal, plain lines
//! in a log file.
//!
//! The bar is indicatif's, redrawn at most a few times a second, so that a
//! 2000-case sweep prints a few kilobytes rather than one line per case.
//! Its count is one atomic counter, read under the bar's lock, so it never
//! goes backwards. Redirected to a file, a line is printed at each tenth of
//! the cases and at least every 10 s, each with the count, the elapsed time
//! and the time left; unless asked for (`--progress log`), a sweep over
//! within a second prints none.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How a sweep shows its progress (`--progress`).
#[derive(clap::ValueEnum, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar when stderr is a terminal, plain lines otherwise.
    #[default]
    Auto,
    /// The redrawn bar.
    Bar,
    /// Plain lines, every tenth of the cases and every 10 s.
    Log,
    /// Nothing.
    Off,
}

/// Redraws of the bar per second, at most.
const BAR_HZ: u8 = 4;
/// The longest time between two log lines.
const LOG_EVERY: Duration = Duration::from_secs(10);
/// No log line before this: a sweep that ends sooner needs none.
const LOG_AFTER: Duration = Duration::from_secs(1);

pub(crate) struct Progress {
    shown: Shown,
}

enum Shown {
    Nothing,
    Bar(ProgressBar),
    Log(Mutex<LogLines>),
}

struct LogLines {
    total: usize,
    done: usize,
    start: Instant,
    last_line: Instant,
    /// The tenths of the cases already announced.
    tenths: usize,
    /// No line before this time from the start.
    quiet_start: Duration,
}

impl Progress {
    /// Progress over `total` cases still to run; a single case shows none.
    pub(crate) fn new(total: usize, mode: ProgressMode) -> Self {
        let terminal = std::io::stderr().is_terminal();
        // Chosen for a log, lines wait a second; asked for, they start at once.
        let quiet_start = if mode == ProgressMode::Log {
            Duration::ZERO
        } else {
            LOG_AFTER
        };
        let mode = match mode {
            ProgressMode::Auto if terminal => ProgressMode::Bar,
            ProgressMode::Auto => ProgressMode::Log,
            m => m,
        };
        let shown = match mode {
            _ if total < 2 => Shown::Nothing,
            ProgressMode::Off | ProgressMode::Auto => Shown::Nothing,
            ProgressMode::Bar => Shown::Bar(bar(total)),
            ProgressMode::Log => {
                let now = Instant::now();
                Shown::Log(Mutex::new(LogLines {
                    total,
                    done: 0,
                    start: now,
                    last_line: now,
                    tenths: 0,
                    quiet_start,
                }))
            }
        };
        Progress { shown }
    }

    /// One more case finished.
    pub(crate) fn tick(&self) {
        match &self.shown {
            Shown::Nothing => {}
            Shown::Bar(bar) => bar.inc(1),
            Shown::Log(lines) => {
                let mut l = lines.lock().unwrap_or_else(|p| p.into_inner());
                l.done += 1;
                let now = Instant::now();
                let tenths = 10 * l.done / l.total;
                if now.duration_since(l.start) < l.quiet_start {
                    return;
                }
                if tenths > l.tenths || now.duration_since(l.last_line) >= LOG_EVERY {
                    l.tenths = tenths;
                    l.last_line = now;
                    eprintln!("{}", l.line(now));
                }
            }
        }
    }

    /// The sweep is over (finished or stopped): the bar leaves its last state.
    pub(crate) fn finish(&self) {
        if let Shown::Bar(bar) = &self.shown {
            bar.abandon();
            // The cursor sits at the end of the bar; what follows starts a line.
            eprintln!();
        }
    }
}

fn bar(total: usize) -> ProgressBar {
    let style = ProgressStyle::with_template("[{bar:30}] {pos}/{len} cases, {rate}, {eta} left")
        .expect("the progress template is valid")
        .with_key(
            "rate",
            |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.1} cases/s", state.per_sec());
            },
        )
        .progress_chars("#> ");
    ProgressBar::with_draw_target(
        Some(total as u64),
        ProgressDrawTarget::stderr_with_hz(BAR_HZ),
    )
    .with_style(style)
}

impl LogLines {
    fn line(&self, now: Instant) -> String {
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let percent = 100.0 * self.done as f64 / self.total as f64;
        let left = elapsed / self.done as f64 * (self.total - self.done) as f64;
        format!(
            "progress: {} of {} cases ({percent:.0} %) in {}, about {} left",
            self.done,
            self.total,
            seconds(elapsed),
            seconds(left)
        )
    }
}

/// A duration for a log line: seconds below two minutes, else minutes.
fn seconds(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_lines_count_up_and_name_the_time_left() {
        let start = Instant::now();
        let l = LogLines {
            total: 2000,
            done: 200,
            start,
            last_line: start,
            tenths: 1,
            quiet_start: Duration::ZERO,
        };
        let line = l.line(start + Duration::from_secs(10));
        assert_eq!(
            line,
            "progress: 200 of 2000 cases (10 %) in 10.0 s, about 90.0 s left"
        );
    }

    #[test]
    fn durations_switch_units() {
        assert_eq!(seconds(5.0), "5.0 s");
        assert_eq!(seconds(600.0), "10.0 min");
        assert_eq!(seconds(10800.0), "3.0 h");
    }
}
