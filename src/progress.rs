//! Progress of long work (conformance runs, dumps) on stderr: indicatif's bar on a terminal (rate,
//! ETA, redrawn at most 10 times a second), and where stderr is not a terminal (CI logs) either
//! nothing or, for a `logged` bar, one plain line at each tenth of the way.

use std::io::IsTerminal;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Bar {
    bar: ProgressBar,
    logged: bool,
    phase: String,
    total: u64,
    last_tenth: u64,
    start: Instant,
}

impl Bar {
    /// A bar of `total` steps counting `unit`s; `shown: false` draws and logs nothing (--quiet).
    pub fn new(total: u64, phase: &str, unit: &str, shown: bool, logged: bool) -> Bar {
        let tty = shown && std::io::stderr().is_terminal();
        let target = match tty {
            true => ProgressDrawTarget::stderr_with_hz(10),
            false => ProgressDrawTarget::hidden(),
        };
        // A total of 0: the length is not known (work until a deadline).
        let bar = ProgressBar::with_draw_target((total > 0).then_some(total), target);
        let template = match total {
            0 => format!("{{prefix}} {{pos}} {unit}  {{msg}}  {{elapsed}}"),
            _ => format!(
                "{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit}  {{msg}}  {{per_sec}}  ETA {{eta}}"
            ),
        };
        bar.set_style(
            ProgressStyle::with_template(&template)
                .expect("a valid template")
                .progress_chars("#>."),
        );
        bar.set_prefix(phase.to_string());
        Bar {
            bar,
            logged: shown && logged && !tty,
            phase: phase.to_string(),
            total,
            last_tenth: 0,
            start: Instant::now(),
        }
    }

    /// One more step done; `msg` is shown beside the bar (and in the logged lines).
    pub fn inc(&mut self, msg: &str) {
        self.bar.inc(1);
        self.bar.set_message(msg.to_string());
        let done = self.bar.position();
        let tenth = 10 * done / self.total.max(1);
        if self.logged && (tenth > self.last_tenth || done == self.total) {
            self.last_tenth = tenth;
            let sep = if msg.is_empty() { "" } else { ", " };
            eprintln!(
                "{}: {done}/{} done{sep}{msg}, {:.1} s",
                self.phase,
                self.total,
                self.start.elapsed().as_secs_f64()
            );
        }
    }

    /// `n` more steps done at once.
    pub fn inc_by(&mut self, n: u64, msg: &str) {
        self.bar.inc(n);
        self.bar.set_message(msg.to_string());
    }

    /// Whether the bar is drawn (a terminal, not --quiet): otherwise a caller logs by lines.
    pub fn drawn(&self) -> bool {
        !self.bar.is_hidden()
    }

    /// A line on stderr above the bar (the bar is hidden while it is written).
    pub fn println(&self, line: &str) {
        self.bar.suspend(|| eprintln!("{line}"));
    }

    /// Leave the finished bar on the terminal.
    pub fn finish(&self) {
        if !self.bar.is_finished() {
            self.bar.abandon();
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.finish();
    }
}

/// "1 object", "5 objects": a count in a message.
pub fn count(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}
