//! A case's status, as deqp-runner names them, and how a baseline (failures.csv) maps the status
//! a case came out with to the one the run reports. Owns the status rules only: no I/O.

use std::collections::BTreeMap;

use crate::error::{Error, Result};

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
/// A case's verdict, named as deqp-runner names them.
pub enum Status {
    /// The image agrees with the model.
    Pass,
    /// The image does not agree.
    Fail,
    /// The worker died in the case.
    Crash,
    /// The case ran past its deadline and its worker was killed.
    Timeout,
    /// Not supported on this device.
    Skip,
    /// Failed the way the baseline expects.
    ExpectedFail,
    /// Passed, but the baseline expects it to fail.
    UnexpectedPass,
    /// Better than the baseline expects, but not a pass: a Fail where a Crash or Timeout is
    /// listed, a Skip where a failure is listed. The baseline wants updating.
    UnexpectedImprovement,
    /// Failed, then passed when rerun once.
    Flake,
}

impl Status {
    /// Every status, in the order reports list them.
    pub const ALL: [Status; 9] = [
        Status::Pass,
        Status::Fail,
        Status::Crash,
        Status::Timeout,
        Status::Skip,
        Status::ExpectedFail,
        Status::UnexpectedPass,
        Status::UnexpectedImprovement,
        Status::Flake,
    ];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Status::Pass => "Pass",
            Status::Fail => "Fail",
            Status::Crash => "Crash",
            Status::Timeout => "Timeout",
            Status::Skip => "Skip",
            Status::ExpectedFail => "ExpectedFail",
            Status::UnexpectedPass => "UnexpectedPass",
            Status::UnexpectedImprovement => "UnexpectedImprovement",
            Status::Flake => "Flake",
        }
    }

    /// The status named `s` (`Pass`, `Fail`, ...), as results.csv writes it.
    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|t| t.name() == s)
    }

    /// A failure of the case itself (before any baseline).
    pub fn is_failure(self) -> bool {
        matches!(self, Status::Fail | Status::Crash | Status::Timeout)
    }

    /// Makes the run's exit code non-zero.
    pub fn is_unexpected(self) -> bool {
        matches!(
            self,
            Status::Fail
                | Status::Crash
                | Status::Timeout
                | Status::UnexpectedPass
                | Status::UnexpectedImprovement
        )
    }

    /// The status the run reports for a case that came out as `self` when the baseline lists it
    /// as `expected` (None: not listed). deqp-runner's rules: a listed failure of the same kind
    /// is an ExpectedFail (a Crash also where ExpectedFail is listed, as a reused results.csv
    /// says); anything worse than listed keeps its own status (listed Fail, came out Crash:
    /// Crash); better than listed is an UnexpectedPass or UnexpectedImprovement; a Flake stays
    /// a Flake.
    pub fn with_baseline(self, expected: Option<Status>) -> Status {
        use Status::*;
        let Some(expected) = expected else {
            return self;
        };
        match (self, expected) {
            (Fail, Fail | ExpectedFail) => ExpectedFail,
            (Fail, Crash | Timeout) => UnexpectedImprovement,
            (Crash, Crash | ExpectedFail) => ExpectedFail,
            (Timeout, Timeout) => ExpectedFail,
            (Pass, Fail | Crash | Timeout) => UnexpectedPass,
            (Skip, Fail | Crash | Timeout) => UnexpectedImprovement,
            (s, _) => s,
        }
    }
}

/// A baseline: each listed case's expected status.
pub type Baseline = BTreeMap<String, Status>;

/// Read a baseline in deqp-runner's failures.csv format: `case,Status` a line (a bare case name
/// means Fail); blank lines and `#` comments are skipped. Errors name the file and line.
pub fn parse_baseline(text: &str, file: &str) -> Result<Baseline> {
    let mut out = Baseline::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = |why: &str| {
            Error::input(format!(
                "{file}:{}: {why} (deqp-runner failures.csv: `case,Status`), found `{line}`",
                i + 1
            ))
        };
        let status = match fields.as_slice() {
            [case] if !case.is_empty() => Status::Fail,
            [case, s] if !case.is_empty() => {
                Status::parse(s).ok_or_else(|| bad("expected a status such as Fail or Crash"))?
            }
            _ => return Err(bad("expected `case,Status`")),
        };
        if out.insert(fields[0].to_string(), status).is_some() {
            return Err(bad("the case is listed twice"));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::Status::*;
    use super::*;

    #[test]
    fn without_a_baseline_every_status_is_itself() {
        for s in Status::ALL {
            assert_eq!(s.with_baseline(None), s);
        }
    }

    #[test]
    fn baseline_mapping_follows_deqp_runner() {
        let cases = [
            // (came out, listed as, reported)
            (Fail, Fail, ExpectedFail),
            (Fail, ExpectedFail, ExpectedFail),
            (Fail, Crash, UnexpectedImprovement),
            (Fail, Timeout, UnexpectedImprovement),
            (Crash, Fail, Crash),
            (Crash, Crash, ExpectedFail),
            (Crash, ExpectedFail, ExpectedFail),
            (Crash, Timeout, Crash),
            (Timeout, Fail, Timeout),
            (Timeout, Timeout, ExpectedFail),
            (Pass, Fail, UnexpectedPass),
            (Pass, Crash, UnexpectedPass),
            (Pass, Timeout, UnexpectedPass),
            (Pass, Flake, Pass),
            (Skip, Fail, UnexpectedImprovement),
            (Skip, Flake, Skip),
            (Flake, Fail, Flake),
            (Flake, Crash, Flake),
        ];
        for (got, listed, reported) in cases {
            assert_eq!(
                got.with_baseline(Some(listed)),
                reported,
                "{got:?} listed as {listed:?}"
            );
        }
    }

    #[test]
    fn unexpected_statuses_fail_the_run() {
        let unexpected: Vec<Status> = Status::ALL
            .into_iter()
            .filter(|s| s.is_unexpected())
            .collect();
        assert_eq!(
            unexpected,
            [Fail, Crash, Timeout, UnexpectedPass, UnexpectedImprovement]
        );
        for s in Status::ALL {
            assert_eq!(Status::parse(s.name()), Some(s));
        }
    }

    #[test]
    fn baselines_parse_with_located_errors() {
        let b = parse_baseline("# known\na.b,Crash\n\nc.d\ne.f,Fail\n", "f.csv").unwrap();
        assert_eq!(
            b.into_iter().collect::<Vec<_>>(),
            [
                ("a.b".to_string(), Crash),
                ("c.d".to_string(), Fail),
                ("e.f".to_string(), Fail)
            ]
        );
        let e = parse_baseline("a,Fail\nb,Broken\n", "f.csv").unwrap_err();
        assert!(
            e.to_string().starts_with("f.csv:2: expected a status"),
            "{e}"
        );
        let e = parse_baseline("a,Fail\na,Crash\n", "f.csv").unwrap_err();
        assert!(
            e.to_string().contains("f.csv:2: the case is listed twice"),
            "{e}"
        );
        let e = parse_baseline("a,Fail,3\n", "f.csv").unwrap_err();
        assert!(
            e.to_string().starts_with("f.csv:1: expected `case,Status`"),
            "{e}"
        );
    }
}
