//! What the library says while it works (notes, warnings, a validation message, the progress of
//! long work), and never prints itself: it hands each to the process's [`Reporter`], which the
//! program installs once with [`set_reporter`]. The `litmus` binary's prints to stderr, with
//! indicatif's bars on a terminal (src/cli/progress.rs); without one installed, lines go to the
//! `log` crate (notes at info, everything else at warn) and progress is counted, not shown.

use std::sync::OnceLock;

/// Where the library's lines and progress go.
pub trait Reporter: Send + Sync {
    /// A line for the user, as the library words it (`litmus: note: ...`, a validation message).
    fn line(&self, line: &str);
    /// A progress display of `total` steps (0: not known) counting `unit`s, named `phase`;
    /// `shown: false` shows and logs nothing (--quiet); `logged`: where no bar can be drawn (not
    /// a terminal), a plain line at each tenth of the way.
    fn progress(
        &self,
        total: u64,
        phase: &str,
        unit: &str,
        shown: bool,
        logged: bool,
    ) -> Box<dyn Progress>;
}

/// One progress display, advanced by the library as work finishes.
pub trait Progress: Send {
    /// `n` more steps done; `msg` is shown beside the count.
    fn advance(&mut self, n: u64, msg: &str);
    /// Whether it is drawn (otherwise a caller says its news by lines).
    fn drawn(&self) -> bool;
    /// A line above the display.
    fn line(&self, line: &str);
    /// The work is over: leave the display as it is.
    fn finish(&mut self);
}

static REPORTER: OnceLock<Box<dyn Reporter>> = OnceLock::new();

/// Install the process's reporter; false if one was installed already (the first stays).
pub fn set_reporter(reporter: Box<dyn Reporter>) -> bool {
    REPORTER.set(reporter).is_ok()
}

/// The process's reporter: the installed one, else the `log` crate.
pub(crate) fn reporter() -> &'static dyn Reporter {
    REPORTER.get_or_init(|| Box::new(ToLog)).as_ref()
}

/// A line for the user (see [`Reporter::line`]).
pub(crate) fn line(line: &str) {
    reporter().line(line);
}

/// `litmus: note: TEXT`.
pub(crate) fn note(text: &str) {
    line(&format!("litmus: note: {text}"));
}

/// The reporter of a program that installed none.
struct ToLog;

impl Reporter for ToLog {
    fn line(&self, line: &str) {
        match line.strip_prefix("litmus: note: ") {
            Some(note) => log::info!("{note}"),
            None => log::warn!("{line}"),
        }
    }

    fn progress(&self, _: u64, _: &str, _: &str, _: bool, _: bool) -> Box<dyn Progress> {
        Box::new(Hidden)
    }
}

/// Progress shown nowhere.
struct Hidden;

impl Progress for Hidden {
    fn advance(&mut self, _: u64, _: &str) {}
    fn drawn(&self) -> bool {
        false
    }
    fn line(&self, line: &str) {
        reporter().line(line);
    }
    fn finish(&mut self) {}
}

/// The progress of one piece of work, on the process's reporter; finished when dropped.
pub struct Bar(Box<dyn Progress>);

impl Bar {
    /// A bar of `total` steps counting `unit`s (see [`Reporter::progress`]).
    pub fn new(total: u64, phase: &str, unit: &str, shown: bool, logged: bool) -> Bar {
        Bar(reporter().progress(total, phase, unit, shown, logged))
    }

    /// One more step done; `msg` is shown beside the bar (and in the logged lines).
    pub fn inc(&mut self, msg: &str) {
        self.0.advance(1, msg);
    }

    /// `n` more steps done at once.
    pub fn inc_by(&mut self, n: u64, msg: &str) {
        self.0.advance(n, msg);
    }

    /// Whether the bar is drawn (a terminal, not --quiet): otherwise a caller logs by lines.
    pub fn drawn(&self) -> bool {
        self.0.drawn()
    }

    /// A line above the bar.
    pub fn println(&self, line: &str) {
        self.0.line(line);
    }

    /// Leave the finished bar as it is.
    pub fn finish(&mut self) {
        self.0.finish();
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.0.finish();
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
