//! An assignment: which terms of the equation count and what each is worth, which must pass
//! before the others are judged, how partial credit is given, the device and judge, a time limit
//! a submission, and what a student is shown. `litmus grade --assignment FILE` scores a grade
//! by it; docs/grading.md ("For instructors") has the format, examples/grade/ a commented file
//! a week.
//!
//! ```
//! use litmus::grade::{Assignment, Credit};
//!
//! let a = Assignment::from_toml(
//!     "required = [\"diffuse\"]\ncredit = \"parts\"\n[points]\nspecular = 6\nviewer = 4\n",
//!     "week2.toml",
//! )?;
//! assert_eq!(a.max_score(), 10.0);
//! assert_eq!(a.credit, Credit::Parts);
//! # Ok::<(), litmus::Error>(())
//! ```

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use serde::Deserialize;
use toml::Spanned;

use super::{Grade, TERMS, TermResult, Verdict};
use crate::error::{Place, Result};
use crate::judge::Judge;

/// How a failing term earns points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Credit {
    /// A term's points are shared equally over its parts (specular: directional and point
    /// lights; attenuation: constant, linear, quadratic, mixed): each part that passes earns
    /// its share.
    Parts,
    /// A term earns its points only when every part passes.
    AllOrNothing,
}

/// What a student is shown of a grade.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// Each term's verdict and points.
    Verdicts,
    /// Also the worst pixel of a failing term and the catalogued mistake that reproduces it.
    Mistakes,
}

/// When Gradescope shows a student the results (its `visibility`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visibility {
    /// At once.
    Visible,
    /// Never (the instructor only).
    Hidden,
    /// After the assignment's due date.
    AfterDueDate,
    /// After the grades are published.
    AfterPublished,
}

/// The words `visibility` takes, Gradescope's.
const VISIBILITIES: [&str; 4] = ["visible", "hidden", "after_due_date", "after_published"];

impl Visibility {
    /// Gradescope's word.
    pub fn name(self) -> &'static str {
        VISIBILITIES[self as usize]
    }
}

/// An assignment, read from its file.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// Its name, as reports title it (the file's name when it gives none).
    pub name: String,
    /// The terms that count and their points, in the grade's order of terms.
    pub points: Vec<(&'static str, f64)>,
    /// Terms that must pass before the others are judged: while one fails, every other term
    /// earns nothing.
    pub required: Vec<&'static str>,
    /// How a failing term earns points.
    pub credit: Credit,
    /// What a student is shown.
    pub feedback: Feedback,
    /// When Gradescope shows it (`--gradescope`'s results.json).
    pub visibility: Visibility,
    /// The seconds a submission may take, the probes' own timeout included.
    pub time_limit: Duration,
    /// The device to grade on (as `--device` takes it), when the assignment names one.
    pub device: Option<String>,
    /// How the device's images are judged.
    pub judge: Judge,
}

/// The most a term may be worth, and a submission's time limit's bounds (seconds).
const MAX_POINTS: f64 = 1e6;
const TIME_LIMIT: (f64, f64) = (1.0, 3600.0);

/// The file's keys, as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileAssignment {
    name: Option<String>,
    required: Option<Vec<Spanned<String>>>,
    credit: Option<Spanned<String>>,
    feedback: Option<Spanned<String>>,
    visibility: Option<Spanned<String>>,
    time_limit: Option<Spanned<f64>>,
    device: Option<String>,
    judge: Option<Spanned<String>>,
    points: Option<Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>>,
}

impl Assignment {
    /// Read an assignment file (bounded, as a scene file is).
    pub fn load(path: &Path) -> Result<Assignment> {
        let bytes = crate::files::read_given(path, crate::files::Kind::Assignment)?;
        let shown = path.display().to_string();
        let text = String::from_utf8(bytes).map_err(|_| {
            Place::file(&shown).error(None, "not UTF-8 text: expected a TOML assignment")
        })?;
        Assignment::from_toml(&text, &shown)
    }

    /// An assignment from its text; `file` names it in errors (`FILE:LINE:COL: key: ...`).
    pub fn from_toml(text: &str, file: &str) -> Result<Assignment> {
        let at = |span: std::ops::Range<usize>| Place::in_text(file, text, span.start);
        let raw: FileAssignment = toml::from_str(text).map_err(|e| {
            let place = match e.span() {
                Some(s) => at(s),
                None => Place::file(file),
            };
            place
                .error(None, e.message().trim_end())
                .caused_by(e.clone())
        })?;
        let term = |s: &Spanned<String>, key: &str| -> Result<&'static str> {
            TERMS
                .iter()
                .copied()
                .find(|t| *t == s.get_ref())
                .ok_or_else(|| {
                    at(s.span()).error(
                        Some(key),
                        format!(
                            "`{}` is not a term: expected one of {}",
                            s.get_ref(),
                            TERMS.join(", ")
                        ),
                    )
                })
        };
        let Some(table) = raw.points else {
            return Err(Place::file(file).error(
                Some("points"),
                "missing: the [points] table gives each term that counts its points (specular = 6)",
            ));
        };
        let mut points = Vec::new();
        for (name, value) in table.get_ref() {
            let t = term(name, "points")?;
            let v = *value.get_ref();
            if !(v.is_finite() && v > 0.0 && v <= MAX_POINTS) {
                return Err(at(value.span()).error(
                    Some(&format!("points.{t}")),
                    format!("expected a number of points in (0, {MAX_POINTS}], found {v}"),
                ));
            }
            points.push((t, v));
        }
        if points.is_empty() {
            return Err(at(table.span()).error(
                Some("points"),
                "no term counts: give at least one (specular = 6)",
            ));
        }
        points.sort_by_key(|(t, _)| TERMS.iter().position(|x| x == t));
        let mut required = Vec::new();
        for r in raw.required.iter().flatten() {
            let t = term(r, "required")?;
            if !required.contains(&t) {
                required.push(t);
            }
        }
        required.sort_by_key(|t| TERMS.iter().position(|x| x == t));
        // A key that names one of a few words.
        let choice = |s: &Option<Spanned<String>>, key: &str, words: &[&str]| -> Result<usize> {
            let Some(s) = s else { return Ok(0) };
            words.iter().position(|w| w == s.get_ref()).ok_or_else(|| {
                let quoted: Vec<String> = words.iter().map(|w| format!("\"{w}\"")).collect();
                at(s.span()).error(
                    Some(key),
                    format!("`{}`: expected {}", s.get_ref(), or_list(&quoted)),
                )
            })
        };
        let credit = [Credit::Parts, Credit::AllOrNothing]
            [choice(&raw.credit, "credit", &["parts", "all_or_nothing"])?];
        let feedback = [Feedback::Mistakes, Feedback::Verdicts]
            [choice(&raw.feedback, "feedback", &["mistakes", "verdicts"])?];
        let visibility = [
            Visibility::Visible,
            Visibility::Hidden,
            Visibility::AfterDueDate,
            Visibility::AfterPublished,
        ][choice(&raw.visibility, "visibility", &VISIBILITIES)?];
        let time_limit = match &raw.time_limit {
            None => Duration::from_secs(120),
            Some(s) => {
                let v = *s.get_ref();
                if !(v.is_finite() && (TIME_LIMIT.0..=TIME_LIMIT.1).contains(&v)) {
                    return Err(at(s.span()).error(
                        Some("time_limit"),
                        format!(
                            "expected seconds in {}..={}, found {v}",
                            TIME_LIMIT.0, TIME_LIMIT.1
                        ),
                    ));
                }
                Duration::from_secs_f64(v)
            }
        };
        let judge = [Judge::Auto, Judge::Exact, Judge::Spec]
            [choice(&raw.judge, "judge", &["auto", "exact", "spec"])?];
        let name = raw.name.unwrap_or_else(|| {
            Path::new(file)
                .file_stem()
                .map_or_else(|| file.to_string(), |s| s.to_string_lossy().to_string())
        });
        Ok(Assignment {
            name,
            points,
            required,
            credit,
            feedback,
            visibility,
            time_limit,
            device: raw.device,
            judge,
        })
    }

    /// The points a submission can earn.
    pub fn max_score(&self) -> f64 {
        self.points.iter().map(|(_, p)| p).sum()
    }

    /// The terms a grade for this assignment probes: those with points and those required.
    pub fn terms(&self) -> Vec<&'static str> {
        let mut t: Vec<&'static str> = self.points.iter().map(|p| p.0).collect();
        t.extend(
            self.required
                .iter()
                .filter(|r| !t.contains(r))
                .copied()
                .collect::<Vec<_>>(),
        );
        t
    }

    /// `grade` scored: each counted term's points, the total, and why a term earned less.
    pub fn score(&self, grade: &Grade) -> Score {
        let verdict = |t: &str| grade.terms.iter().find(|r| r.term == t);
        let blocked: Vec<&'static str> = self
            .required
            .iter()
            .copied()
            .filter(|t| verdict(t).is_none_or(|r| r.verdict != Verdict::Pass))
            .collect();
        let terms: Vec<TermScore> = self
            .points
            .iter()
            .map(|&(term, max)| match verdict(term) {
                Some(r) if !blocked.is_empty() && !self.required.contains(&term) => TermScore {
                    term,
                    points: 0.0,
                    max_points: max,
                    verdict: r.verdict,
                    why: format!("not judged: {} must pass first", blocked.join(", ")),
                },
                Some(r) => self.term_score(r, max),
                None => TermScore {
                    term,
                    points: 0.0,
                    max_points: max,
                    verdict: Verdict::NotRun,
                    why: "not run".into(),
                },
            })
            .collect();
        let total = terms.iter().map(|t| t.points).sum::<f64>();
        Score {
            score: round(total),
            max_score: self.max_score(),
            blocked_by: blocked,
            terms,
        }
    }

    fn term_score(&self, r: &TermResult, max: f64) -> TermScore {
        let judged = r
            .parts
            .iter()
            .filter(|p| matches!(p.verdict, Verdict::Pass | Verdict::Fail))
            .count();
        let passed = r
            .parts
            .iter()
            .filter(|p| p.verdict == Verdict::Pass)
            .count();
        let (points, why) = match r.verdict {
            Verdict::Pass => (max, String::new()),
            Verdict::Fail if self.credit == Credit::Parts && judged > 0 => (
                max * passed as f64 / judged as f64,
                format!("{passed} of {judged} parts pass"),
            ),
            Verdict::Fail => (0.0, "fails".into()),
            Verdict::NotJudged => (
                0.0,
                format!("not judged: needs {}", r.set_aside_by.join(", ")),
            ),
            Verdict::Untested => (0.0, "untested: no base case has what it probes".into()),
            Verdict::NotRun => (0.0, "not run: the grade stopped first".into()),
        };
        TermScore {
            term: r.term,
            points: round(points),
            max_points: max,
            verdict: r.verdict,
            why,
        }
    }
}

/// `"a" or "b"`, `"a", "b" or "c"`.
fn or_list(words: &[String]) -> String {
    match words.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// Points to two decimals, so a score reads and sums the same everywhere (CSV, JSON, tables).
fn round(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// One counted term's points.
#[derive(Clone, Debug, PartialEq)]
pub struct TermScore {
    /// The term.
    pub term: &'static str,
    /// What it earned.
    pub points: f64,
    /// What it is worth.
    pub max_points: f64,
    /// Its verdict in the grade.
    pub verdict: Verdict,
    /// Why it earned less than its worth (empty when it earned all).
    pub why: String,
}

/// A grade scored by an assignment.
#[derive(Clone, Debug, PartialEq)]
pub struct Score {
    /// The points earned.
    pub score: f64,
    /// The points there are.
    pub max_score: f64,
    /// The required terms that fail (every other term then earns nothing).
    pub blocked_by: Vec<&'static str>,
    /// Each counted term, in the grade's order.
    pub terms: Vec<TermScore>,
}

impl Score {
    /// The score as the table's last lines.
    pub fn text(&self, a: &Assignment) -> String {
        use std::fmt::Write as _;
        let mut s = format!(
            "\n{}: {} of {} points\n",
            a.name,
            points(self.score),
            points(self.max_score)
        );
        for t in &self.terms {
            let _ = write!(
                s,
                "  {:<12} {:>7} / {:<7}",
                t.term,
                points(t.points),
                points(t.max_points)
            );
            let _ = writeln!(
                s,
                "{}",
                if t.why.is_empty() { "" } else { &t.why }.trim_end()
            );
        }
        if !a.required.is_empty() {
            let _ = writeln!(s, "  required first: {}", a.required.join(", "));
        }
        s.lines().map(str::trim_end).collect::<Vec<_>>().join("\n") + "\n"
    }

    /// The score as JSON: `{"score", "max_score", "blocked_by", "terms": [{"term", "points",
    /// "max_points", "verdict", "why"}]}`.
    pub fn json(&self, a: &Assignment) -> serde_json::Value {
        serde_json::json!({
            "assignment": a.name,
            "score": self.score,
            "max_score": self.max_score,
            "blocked_by": self.blocked_by,
            "terms": self.terms.iter().map(|t| serde_json::json!({
                "term": t.term,
                "points": t.points,
                "max_points": t.max_points,
                "verdict": t.verdict.name(),
                "why": t.why,
            })).collect::<Vec<_>>(),
        })
    }
}

/// Points as people write them: `6`, `1.5`, `0.33`.
pub fn points(x: f64) -> String {
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Assignment> {
        Assignment::from_toml(text, "a.toml")
    }

    #[test]
    fn a_full_file_reads_with_every_key() {
        let a = read(
            "name = \"Week 3\"\nrequired = [\"diffuse\", \"ambient\"]\ncredit = \"all_or_nothing\"\nfeedback = \"verdicts\"\nvisibility = \"after_due_date\"\ntime_limit = 30\ndevice = \"llvmpipe\"\njudge = \"spec\"\n\n[points]\nspot = 2\nattenuation = 3.5\ntwo_sided = 1\n",
        )
        .unwrap();
        assert_eq!(a.name, "Week 3");
        // In the grade's order of terms, whatever the file's.
        assert_eq!(
            a.points,
            vec![("attenuation", 3.5), ("spot", 2.0), ("two_sided", 1.0)]
        );
        assert_eq!(a.required, vec!["ambient", "diffuse"]);
        assert_eq!(
            (a.credit, a.feedback, a.judge),
            (Credit::AllOrNothing, Feedback::Verdicts, Judge::Spec)
        );
        assert_eq!(a.time_limit, Duration::from_secs(30));
        assert_eq!(a.visibility.name(), "after_due_date");
        assert_eq!(a.device.as_deref(), Some("llvmpipe"));
        assert_eq!(a.max_score(), 6.5);
    }

    #[test]
    fn defaults_and_the_name_from_the_file() {
        let a = Assignment::from_toml("[points]\ndiffuse = 1\n", "course/week1.toml").unwrap();
        assert_eq!(a.name, "week1");
        assert_eq!(
            (a.credit, a.feedback, a.judge, a.time_limit),
            (
                Credit::Parts,
                Feedback::Mistakes,
                Judge::Auto,
                Duration::from_secs(120)
            )
        );
        assert!(a.required.is_empty() && a.device.is_none());
        assert_eq!(a.visibility, Visibility::Visible);
    }

    /// A grade whose terms have these part verdicts (`P` pass, `F` fail, `N` not judged).
    fn grade(terms: &[(&'static str, &str)]) -> Grade {
        let verdict = |c: char| match c {
            'P' => Verdict::Pass,
            'F' => Verdict::Fail,
            _ => Verdict::NotJudged,
        };
        Grade {
            file: "s.glsl".into(),
            device: "d".into(),
            profile: "p".into(),
            probes: 0,
            seconds: 0.0,
            terms: terms
                .iter()
                .map(|&(term, parts)| {
                    let parts: Vec<super::super::PartResult> = parts
                        .chars()
                        .map(|c| super::super::PartResult {
                            part: "part",
                            verdict: verdict(c),
                            probes: 1,
                            failing_probes: 0,
                            set_aside: 0,
                            failing_pixels: 0,
                        })
                        .collect();
                    let all = |v| parts.iter().all(|p| p.verdict == v);
                    TermResult {
                        term,
                        verdict: if all(Verdict::Pass) {
                            Verdict::Pass
                        } else if all(Verdict::NotJudged) {
                            Verdict::NotJudged
                        } else {
                            Verdict::Fail
                        },
                        set_aside_by: if all(Verdict::NotJudged) {
                            vec!["spot"]
                        } else {
                            vec![]
                        },
                        parts,
                        worst: None,
                        worst_probe: None,
                    }
                })
                .collect(),
            diagnosis: Vec::new(),
            broken: Vec::new(),
            runs: Vec::new(),
            stopped: None,
            undiagnosed: None,
            cost: None,
        }
    }

    #[test]
    fn points_follow_the_parts_the_credit_and_what_is_required() {
        let g = grade(&[
            ("diffuse", "PP"),
            ("specular", "PF"),
            ("attenuation", "PPFF"),
            ("spot", "FF"),
            ("sum", "N"),
        ]);
        let a = read("[points]\nspecular = 6\nattenuation = 3\nspot = 1\nsum = 2\n").unwrap();
        let s = a.score(&g);
        let got: Vec<(&str, f64, &str)> = s
            .terms
            .iter()
            .map(|t| (t.term, t.points, t.why.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                ("specular", 3.0, "1 of 2 parts pass"),
                ("attenuation", 1.5, "2 of 4 parts pass"),
                ("spot", 0.0, "0 of 2 parts pass"),
                ("sum", 0.0, "not judged: needs spot"),
            ]
        );
        assert_eq!((s.score, s.max_score), (4.5, 12.0));
        // All or nothing: a term earns only when it passes whole.
        let a = read("credit = \"all_or_nothing\"\n[points]\nspecular = 6\ndiffuse = 1\n").unwrap();
        assert_eq!(a.score(&g).score, 1.0);
        // A required term that fails: the others earn nothing, itself what it earns.
        let a = read("required = [\"specular\"]\n[points]\nspecular = 6\ndiffuse = 1\n").unwrap();
        let s = a.score(&g);
        assert_eq!(s.blocked_by, ["specular"]);
        assert_eq!((s.terms[0].term, s.terms[0].points), ("diffuse", 0.0));
        assert_eq!(s.terms[0].why, "not judged: specular must pass first");
        assert_eq!((s.terms[1].term, s.terms[1].points), ("specular", 3.0));
        // Thirds round to two decimals, and read as people write them.
        let a = read("[points]\nattenuation = 1\n").unwrap();
        let g = grade(&[("attenuation", "PFF")]);
        assert_eq!(a.score(&g).score, 0.33);
        assert_eq!(points(0.33), "0.33");
        assert_eq!(points(6.0), "6");
        assert_eq!(points(1.5), "1.5");
        let text = a.score(&g).text(&a);
        assert_eq!(
            text,
            "\na: 0.33 of 1 points\n  attenuation     0.33 / 1      1 of 3 parts pass\n"
        );
    }

    #[test]
    fn a_mistake_is_one_line_naming_its_place_and_key() {
        for (text, want) in [
            (
                "[points]\nspecular = 6\nspecularity = 2\n",
                "a.toml:3:1: points: `specularity` is not a term: expected one of emissive, ambient, diffuse, specular, attenuation, spot, viewer, two_sided, sum",
            ),
            (
                "[points]\ndiffuse = -1\n",
                "a.toml:2:11: points.diffuse: expected a number of points in (0, 1000000], found -1",
            ),
            (
                "required = [\"diffuse\", \"shine\"]\n[points]\ndiffuse = 1\n",
                "a.toml:1:24: required: `shine` is not a term",
            ),
            (
                "credit = \"half\"\n[points]\ndiffuse = 1\n",
                "a.toml:1:10: credit: `half`: expected \"parts\" or \"all_or_nothing\"",
            ),
            (
                "judge = \"strict\"\n[points]\ndiffuse = 1\n",
                "a.toml:1:9: judge: `strict`: expected \"auto\", \"exact\" or \"spec\"",
            ),
            (
                "visibility = \"soon\"\n[points]\ndiffuse = 1\n",
                "a.toml:1:14: visibility: `soon`: expected \"visible\", \"hidden\", \"after_due_date\" or \"after_published\"",
            ),
            (
                "time_limit = 0\n[points]\ndiffuse = 1\n",
                "a.toml:1:14: time_limit: expected seconds in 1..=3600, found 0",
            ),
            (
                "name = \"x\"\n",
                "a.toml: points: missing: the [points] table",
            ),
            ("[points]\n", "a.toml:1:1: points: no term counts"),
            ("pionts = 1\n", "a.toml:1:1: unknown field `pionts`"),
            ("[points\n", "a.toml:1:8: "),
        ] {
            let e = read(text).unwrap_err();
            assert!(e.to_string().starts_with(want), "{text:?}: {e}");
            assert_eq!(e.exit_code(), 2, "{e}");
            assert!(!e.to_string().contains('\n'), "one line: {e}");
        }
    }
}
