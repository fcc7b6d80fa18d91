//! The files the autograders courses already run read: Gradescope's `results.json` (its
//! harness runs `/autograder/run_autograder` in a container and shows the student the file's
//! tests; examples/gradescope/ holds the two scripts a course uploads) and JUnit XML (CI-based
//! courses: GitLab, Jenkins, GitHub's test reporters). One test a counted term, with its points,
//! and what the assignment's `feedback` lets the student see.

use std::fmt::Write as _;

use serde_json::json;

use super::report::{diagnosis_text, esc, px_pair, table};
use super::{Assignment, Grade, Score, Verdict, points};

/// A submission's outcome as the autograder files tell it: a grade and its score, or the
/// reason there is none (a compile error, a file that cannot be read).
pub enum Outcome<'a> {
    /// Graded (the grade is already what the student may see).
    Graded(&'a Grade, &'a Score),
    /// Not graded: why, in the message's own words (FILE:LINE for a compile error).
    NotGraded(&'a str),
}

/// What one counted term's test says: pass or fail, why it earned less, and (feedback
/// allowing) the mistake named and its worst pixel.
fn term_output(o: &Outcome, term: &str) -> (bool, f64, String) {
    match o {
        Outcome::NotGraded(why) => (false, 0.0, format!("not graded: {why}")),
        Outcome::Graded(g, s) => {
            let t = s.terms.iter().find(|t| t.term == term);
            let earned = t.map_or(0.0, |t| t.points);
            let pass = t.is_some_and(|t| t.why.is_empty() && t.verdict == Verdict::Pass);
            let mut out = match t {
                Some(t) if t.why.is_empty() => format!("{term}: {}", t.verdict.name()),
                Some(t) => format!("{term}: {} ({})", t.verdict.name(), t.why),
                None => format!("{term}: not run"),
            };
            if let Some(r) = g.terms.iter().find(|r| r.term == term)
                && let Some(w) = &r.worst
            {
                let (yours, model) = px_pair(w.yours, w.model);
                let _ = write!(
                    out,
                    "\nworst pixel ({}, {}) of {}: yours {yours}, the model's {model}",
                    w.x, w.y, w.case
                );
            }
            if let Some(d) = g.diagnosis.iter().find(|d| d.term == term) {
                let _ = write!(out, "\n{}", diagnosis_text(d));
            }
            (pass, earned, out)
        }
    }
}

/// Gradescope's results.json for one submission (gradescope-autograders.readthedocs.io,
/// "Autograder Specifications"): the score, the execution time, the whole table as the output,
/// and a test a counted term (`name`, `number`, `score`, `max_score`, `status`, `output`,
/// `visibility`). `visibility` is the assignment's.
pub fn gradescope(a: &Assignment, o: &Outcome, seconds: f64) -> serde_json::Value {
    let tests: Vec<serde_json::Value> = a
        .points
        .iter()
        .enumerate()
        .map(|(i, (term, max))| {
            let (pass, earned, output) = term_output(o, term);
            json!({
                "name": term,
                "number": (i + 1).to_string(),
                "score": earned,
                "max_score": max,
                "status": if pass { "passed" } else { "failed" },
                "output": output,
                "output_format": "text",
                "visibility": a.visibility.name(),
            })
        })
        .collect();
    let (score, output) = match o {
        Outcome::Graded(g, s) => (s.score, format!("{}{}", table(g), s.text(a))),
        Outcome::NotGraded(why) => (
            0.0,
            format!(
                "{}: not graded: {why}\n{}: 0 of {} points\n",
                a.name,
                a.name,
                points(a.max_score())
            ),
        ),
    };
    json!({
        "score": score,
        "execution_time": seconds.round() as u64,
        "output": output,
        "output_format": "text",
        "test_output_format": "text",
        "visibility": a.visibility.name(),
        "stdout_visibility": "hidden",
        "tests": tests,
    })
}

/// JUnit XML: a `<testsuite>` a submission (named `student`), a `<testcase>` a counted term
/// (`<failure>` when it earned less than its points, with what the student may see), the
/// points in each case's `<properties>`.
pub fn junit(a: &Assignment, submissions: &[(&str, &Outcome, f64)]) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let cases = submissions.len() * a.points.len();
    let failures: usize = submissions
        .iter()
        .map(|(_, o, _)| {
            a.points
                .iter()
                .filter(|(t, _)| !term_output(o, t).0)
                .count()
        })
        .sum();
    let _ = writeln!(
        s,
        "<testsuites name=\"{}\" tests=\"{cases}\" failures=\"{failures}\">",
        esc(&a.name)
    );
    for (student, o, seconds) in submissions {
        let fails = a
            .points
            .iter()
            .filter(|(t, _)| !term_output(o, t).0)
            .count();
        let _ = writeln!(
            s,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{fails}\" time=\"{seconds:.3}\">",
            esc(student),
            a.points.len()
        );
        for (term, max) in &a.points {
            let (pass, earned, output) = term_output(o, term);
            let _ = writeln!(
                s,
                "    <testcase classname=\"{}\" name=\"{term}\">",
                esc(student)
            );
            let _ = writeln!(
                s,
                "      <properties><property name=\"score\" value=\"{}\"/><property name=\"max_score\" value=\"{}\"/></properties>",
                points(earned),
                points(*max)
            );
            if !pass {
                let first = output.lines().next().unwrap_or_default();
                let _ = writeln!(
                    s,
                    "      <failure message=\"{}\">{}</failure>",
                    esc(first),
                    esc(&output)
                );
            }
            s += "    </testcase>\n";
        }
        s += "  </testsuite>\n";
    }
    s += "</testsuites>\n";
    s
}

/// Write `text` to `path` whole (complete or absent after a kill): `--gradescope`'s and
/// `--junit`'s files.
pub fn write(path: &std::path::Path, text: &str) -> crate::error::Result<()> {
    crate::pixels::write_atomic(path, text.as_bytes())
}
