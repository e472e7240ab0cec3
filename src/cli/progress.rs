//! Progress on standard error: a bar on a terminal; elsewhere (a log file, a CI job,
//! `2> run.log`) a plain line at every tenth of the work and at least once a minute, since a
//! bar's redraws would fill a log with control characters.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{HumanDuration, ProgressBar, ProgressStyle};

/// The longest silence between two plain lines.
const PLAIN_INTERVAL: Duration = Duration::from_secs(60);

/// Progress of `len` units of work, shown as [`bar`] chooses.
pub(crate) struct Progress {
    bar: Option<ProgressBar>,
    plain: Mutex<Plain>,
}

/// The state of plain-line progress.
struct Plain {
    prefix: &'static str,
    len: u64,
    done: u64,
    start: Instant,
    last_line: Instant,
}

/// Progress for `len` units of work, labelled `prefix`: a bar when standard error is a
/// terminal, plain lines otherwise.
pub(crate) fn bar(prefix: &'static str, len: u64) -> Progress {
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(len).with_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {elapsed} (eta {eta})")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix(prefix);
        bar
    });
    let now = Instant::now();
    Progress {
        bar,
        plain: Mutex::new(Plain {
            prefix,
            len,
            done: 0,
            start: now,
            last_line: now,
        }),
    }
}

impl Progress {
    /// Counts `n` more units done.
    pub(crate) fn inc(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
            return;
        }
        let mut p = self
            .plain
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let len = p.len.max(1);
        let tenth = |done: u64| done * 10 / len;
        let before = tenth(p.done);
        p.done = (p.done + n).min(p.len);
        let now = Instant::now();
        if tenth(p.done) > before || now - p.last_line >= PLAIN_INTERVAL {
            p.last_line = now;
            let elapsed = now - p.start;
            let eta = elapsed.mul_f64((p.len - p.done) as f64 / p.done.max(1) as f64);
            eprintln!(
                "{}: {}/{} ({} %), {} elapsed, about {} left",
                p.prefix,
                p.done,
                p.len,
                100 * p.done / p.len.max(1),
                HumanDuration(elapsed),
                HumanDuration(eta)
            );
        }
    }

    /// Removes the bar (plain lines stay, they are a log).
    pub(crate) fn finish_and_clear(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
