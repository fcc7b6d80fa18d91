//! `litmus conform diff OLD NEW`: what moved between two runs, as piglit's summaries show it:
//! regressions (a case that now fails the run, or a new case that does), fixes, other changes
//! (Pass -> Skip, Fail -> ExpectedFail, ...), new and removed cases, each with both metrics.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::Status;
use super::report::{Row, parse_results};
use crate::error::{Error, Result};

/// How a case moved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Passed in the baseline, fails now.
    Regression,
    /// Failed in the baseline, passes now.
    Fix,
    /// Another status than the baseline's, neither better nor worse.
    Change,
    /// Not in the baseline.
    New,
    /// In the baseline, not in this run.
    Removed,
}

impl Kind {
    /// "1 regression", "2 fixes", ...
    fn counted(self, n: usize) -> String {
        let one = match self {
            Kind::Regression => "regression",
            Kind::Fix => "fix",
            Kind::Change => "other change",
            Kind::New => "new case",
            Kind::Removed => "removed case",
        };
        match (n, self) {
            (1, _) => format!("1 {one}"),
            (_, Kind::Fix) => format!("{n} fixes"),
            _ => format!("{n} {one}s"),
        }
    }

    fn heading(self) -> &'static str {
        match self {
            Kind::Regression => "regressions",
            Kind::Fix => "fixes",
            Kind::Change => "other changes",
            Kind::New => "new cases",
            Kind::Removed => "removed cases",
        }
    }
}

/// A case whose status moved between the baseline and this run.
#[derive(Debug, serde::Serialize)]
pub struct Moved {
    /// The case's name.
    pub case: String,
    /// Which way it moved.
    pub kind: Kind,
    pub(crate) old: Option<Status>,
    pub(crate) new: Option<Status>,
    pub(crate) old_metric: Option<String>,
    pub(crate) new_metric: Option<String>,
}

/// A run's results.csv: DIR/results.csv for a folder, else the file itself.
fn read(path: &Path) -> Result<BTreeMap<String, Row>> {
    let file: PathBuf = if path.is_dir() {
        path.join("results.csv")
    } else {
        path.to_path_buf()
    };
    // A run's results come from CI artifacts: read as any file the command line names.
    let bytes = crate::files::read_given(&file, crate::files::Kind::Report)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{}: not UTF-8 text (byte {}): not a results.csv litmus wrote",
            file.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    let rows = parse_results(&text, &file.display().to_string())?;
    Ok(rows.into_iter().map(|r| (r.case.clone(), r)).collect())
}

fn classify(old: Option<&Row>, new: Option<&Row>) -> Option<Kind> {
    Some(match (old, new) {
        (None, Some(n)) if n.status.is_unexpected() => Kind::Regression,
        (None, Some(_)) => Kind::New,
        (Some(_), None) => Kind::Removed,
        (Some(o), Some(n)) if o.status == n.status => return None,
        (Some(o), Some(n)) => match (o.status.is_unexpected(), n.status.is_unexpected()) {
            (false, true) => Kind::Regression,
            (true, false) => Kind::Fix,
            _ => Kind::Change,
        },
        (None, None) => return None,
    })
}

/// Every case whose status moved, regressions first, by case within a kind.
pub fn diff(old: &Path, new: &Path) -> Result<Vec<Moved>> {
    let (a, b) = (read(old)?, read(new)?);
    let mut names: Vec<&String> = a.keys().chain(b.keys()).collect();
    names.sort();
    names.dedup();
    let mut moved: Vec<Moved> = names
        .into_iter()
        .filter_map(|case| {
            let (o, n) = (a.get(case), b.get(case));
            Some(Moved {
                case: case.clone(),
                kind: classify(o, n)?,
                old: o.map(|r| r.status),
                new: n.map(|r| r.status),
                old_metric: o.map(|r| r.metric.clone()),
                new_metric: n.map(|r| r.metric.clone()),
            })
        })
        .collect();
    moved.sort_by(|x, y| (x.kind, &x.case).cmp(&(y.kind, &y.case)));
    Ok(moved)
}

/// The text form: a count line, then each kind's cases with both statuses and metrics.
pub fn text(moved: &[Moved], cases: (usize, usize)) -> String {
    let name = |s: Option<Status>| s.map_or("(none)", Status::name);
    let n = |k: Kind| moved.iter().filter(|m| m.kind == k).count();
    let kinds = [
        Kind::Regression,
        Kind::Fix,
        Kind::Change,
        Kind::New,
        Kind::Removed,
    ];
    let parts: Vec<String> = kinds.iter().map(|&k| k.counted(n(k))).collect();
    let mut s = format!(
        "{} before, {} after: {}\n",
        crate::progress::count(cases.0, "case"),
        cases.1,
        parts.join(", ")
    );
    for k in kinds.into_iter().filter(|&k| n(k) > 0) {
        s += &format!("\n{}:\n", k.heading());
        for m in moved.iter().filter(|m| m.kind == k) {
            s += &format!("  {:>13} -> {:<13} {}\n", name(m.old), name(m.new), m.case);
            if let Some(metric) = m.old_metric.as_ref().filter(|x| !x.is_empty()) {
                s += &format!("      before: {metric}\n");
            }
            if let Some(metric) = m.new_metric.as_ref().filter(|x| !x.is_empty()) {
                s += &format!("      after:  {metric}\n");
            }
        }
    }
    s
}

/// The number of cases in each run (for the count line).
pub fn sizes(old: &Path, new: &Path) -> Result<(usize, usize)> {
    Ok((read(old)?.len(), read(new)?.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(status: Status) -> Row {
        Row {
            case: "c".into(),
            status,
            raw: status,
            seconds: 0.0,
            gpu_seconds: None,
            metric: String::new(),
        }
    }

    #[test]
    fn moves_are_classified_by_what_fails_the_run() {
        use Status::*;
        let c = |o: Option<Status>, n: Option<Status>| {
            classify(o.map(row).as_ref(), n.map(row).as_ref())
        };
        assert_eq!(c(Some(Pass), Some(Fail)), Some(Kind::Regression));
        assert_eq!(c(Some(ExpectedFail), Some(Crash)), Some(Kind::Regression));
        assert_eq!(c(Some(Fail), Some(Pass)), Some(Kind::Fix));
        assert_eq!(c(Some(Timeout), Some(Flake)), Some(Kind::Fix));
        assert_eq!(c(Some(Pass), Some(Skip)), Some(Kind::Change));
        assert_eq!(c(Some(Fail), Some(Crash)), Some(Kind::Change));
        assert_eq!(c(Some(Pass), Some(Pass)), None);
        assert_eq!(c(None, Some(Pass)), Some(Kind::New));
        assert_eq!(c(None, Some(Fail)), Some(Kind::Regression));
        assert_eq!(c(Some(Fail), None), Some(Kind::Removed));
    }
}
