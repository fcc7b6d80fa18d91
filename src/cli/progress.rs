//! The binary's reporter (litmus::progress::Reporter): the library's lines on stderr, and its
//! progress as indicatif's bar on a terminal (rate, ETA, redrawn at most 10 times a second) or,
//! where stderr is not a terminal (CI logs), either nothing or, for a `logged` bar, one plain
//! line at each tenth of the way.

use std::io::IsTerminal;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use litmus::progress::{Progress, Reporter};

/// Lines and bars on stderr.
pub struct Stderr;

impl Reporter for Stderr {
    fn line(&self, line: &str) {
        eprintln!("{line}");
    }

    fn progress(
        &self,
        total: u64,
        phase: &str,
        unit: &str,
        shown: bool,
        logged: bool,
    ) -> Box<dyn Progress> {
        Box::new(Bar::new(total, phase, unit, shown, logged))
    }
}

struct Bar {
    bar: ProgressBar,
    logged: bool,
    phase: String,
    total: u64,
    last_tenth: u64,
    start: Instant,
}

impl Bar {
    fn new(total: u64, phase: &str, unit: &str, shown: bool, logged: bool) -> Bar {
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
}

impl Progress for Bar {
    fn advance(&mut self, n: u64, msg: &str) {
        self.bar.inc(n);
        self.bar.set_message(msg.to_string());
        // The logged lines are for one step at a time (a case, a frame).
        if n != 1 {
            return;
        }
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

    fn drawn(&self) -> bool {
        !self.bar.is_hidden()
    }

    fn line(&self, line: &str) {
        self.bar.suspend(|| eprintln!("{line}"));
    }

    fn finish(&mut self) {
        if !self.bar.is_finished() {
            self.bar.abandon();
        }
    }
}
