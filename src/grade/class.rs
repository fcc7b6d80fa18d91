//! A whole class graded: `litmus grade --assignment A.toml --out DIR SUBMISSIONS/`. Each
//! submission (a `.glsl` file named for its student, or a folder per student holding its file
//! and its `#include`s) is graded as `litmus grade` grades one, scored by the assignment, and
//! written down as it finishes:
//!
//! - `DIR/records/NAME/record.json`: the instructor's row (score, status, every mistake named
//!   whatever the assignment shows the student), with the pictures of each failing term;
//!   written last and whole, so a record that exists is a finished student;
//! - `DIR/students/NAME/`: the student's report (index.html, grade.json), showing what the
//!   assignment's `feedback` allows;
//! - at the end, `DIR/gradebook.csv` and `DIR/index.html` (the class: how many made each
//!   mistake, which terms fail most, a picture of each), made from the records alone.
//!
//! A submission's compile error, endless loop or crash is its own status (the probes run in
//! worker processes, stopped at their timeout and the assignment's time limit), never the
//! class's. A run killed at any moment is continued with `resume`: a record is kept when its
//! fingerprint (the submission's bytes, the assignment, the device, judge and timeout, litmus's
//! version) is the same, so the gradebook is the one an unbroken run writes. `--shard K/N`
//! grades every N-th student; [`merge`] joins the parts into the class one run gives.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::report::esc;
use super::{Assignment, Grade, GradeOptions, TERMS, Verdict, points};
use crate::error::{Error, Result};
use crate::files::Kind;
use crate::pixels::write_atomic;

/// What a class grade is asked.
pub struct ClassOptions {
    /// The folder of submissions.
    pub submissions: PathBuf,
    /// The assignment that scores them.
    pub assignment: Assignment,
    /// Where the gradebook, the records and the reports go.
    pub out: PathBuf,
    /// How each submission is graded (its `file` and `scratch` are set per student).
    pub grade: GradeOptions,
    /// `--shard K/N`: grade students K, K+N, K+2N, ... of the sorted roster.
    pub shard: Option<(u64, u64)>,
    /// Continue a class already in `out`: keep its records that still match.
    pub resume: bool,
    /// Replace a class already in `out`.
    pub force: bool,
}

/// How a submission's grade ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every probe ran (or the terms not run earned nothing by the time limit's rule).
    Graded,
    /// The file (or a file it includes) does not compile, or is not there to read.
    CompileError,
    /// A probe did not finish in its timeout, or the assignment's time limit ended the grade.
    Timeout,
    /// A probe's worker crashed, or the grade could not be made.
    Crash,
}

impl Status {
    /// The gradebook's word.
    pub fn name(self) -> &'static str {
        match self {
            Status::Graded => "graded",
            Status::CompileError => "compile_error",
            Status::Timeout => "timeout",
            Status::Crash => "crash",
        }
    }
}

/// A student's submission: its name and its file (or why there is none to grade).
#[derive(Clone, Debug, PartialEq)]
pub struct Submission {
    /// The student (the file's stem, or the folder's name).
    pub student: String,
    /// The file that defines `light_and_material`, or why none can be graded.
    pub file: std::result::Result<PathBuf, String>,
    /// The bytes that make the submission (its files, by path in its folder), for the
    /// fingerprint.
    files: Vec<(String, Vec<u8>)>,
}

/// A finished student: the gradebook's row and what the class summary shows of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The student.
    pub student: String,
    /// How the grade ended.
    pub status: Status,
    /// Points earned.
    pub score: f64,
    /// Points there are.
    pub max_score: f64,
    /// The catalogued mistakes named, in the order of the terms.
    pub mistakes: Vec<String>,
    /// The grade's wall time.
    pub seconds: f64,
    /// Each counted term's points.
    pub terms: BTreeMap<String, f64>,
    /// The terms that fail (counted or not).
    pub failing: Vec<String>,
    /// The catalogued mistake named for each failing term, when one is.
    pub named: BTreeMap<String, String>,
    /// The pictures of each failing term in the record's folder: (file, caption).
    pub pictures: BTreeMap<String, Vec<(String, String)>>,
    /// What else the instructor should know: the compile error, the crash, the time limit, a
    /// function flagged slow.
    pub notes: Vec<String>,
    /// What the gradebook's `flags` says: the function is slow (more than 10x litmus's own,
    /// with lavapipe's loop cap named when the file loops), it returns NaN or infinity.
    pub flags: Vec<String>,
    /// What the record was made from (see the module's docs).
    pub fingerprint: String,
}

/// A class graded (or merged).
pub struct Class {
    /// Every record of the roster's students this run covers, by name.
    pub records: Vec<Record>,
    /// Records kept from an earlier run (`resume`).
    pub kept: usize,
    /// Students graded by this run.
    pub graded: usize,
    /// Wall time.
    pub seconds: f64,
}

/// The class folder's marker: what the run was (its roster, its settings, its shard).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Marker {
    litmus: String,
    sheet: Sheet,
    settings: String,
    roster: Vec<String>,
    shard: Option<(u64, u64)>,
}

/// What the gradebook's columns and the summary's title need of the assignment (kept in the
/// marker, so a merge needs no assignment file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sheet {
    /// The assignment's name.
    pub name: String,
    /// The counted terms and their points, in the grade's order.
    pub points: Vec<(String, f64)>,
}

impl Sheet {
    /// The assignment's sheet.
    pub fn of(a: &Assignment) -> Sheet {
        Sheet {
            name: a.name.clone(),
            points: a.points.iter().map(|(t, p)| (t.to_string(), *p)).collect(),
        }
    }

    fn max_score(&self) -> f64 {
        self.points.iter().map(|p| p.1).sum()
    }
}

const MARKER: &str = "class.json";
/// At most this many files make one student's folder (its file and its includes).
const MAX_FILES: usize = 64;

/// The submissions in `dir`, sorted by student: `NAME.glsl` files and `NAME/` folders (hidden
/// entries and other files aside). A folder's file is its only `.glsl` file, else `NAME.glsl`
/// or `lighting.glsl` in it, else the only one that defines `light_and_material`.
pub fn submissions(dir: &Path) -> Result<Vec<Submission>> {
    let shown = dir.display();
    let entries = std::fs::read_dir(dir).map_err(|e| {
        Error::input(format!(
            "{shown}: cannot read the folder of submissions: {e}"
        ))
    })?;
    let mut out: BTreeMap<String, Submission> = BTreeMap::new();
    for e in entries {
        let e = e.map_err(|e| Error::runtime(format!("{shown}: {e}")))?;
        let Some(name) = e.file_name().to_str().map(str::to_string) else {
            return Err(Error::input(format!(
                "{shown}: a submission's name is not UTF-8 ({:?}): rename it",
                e.file_name()
            )));
        };
        if name.starts_with('.') {
            continue;
        }
        let path = e.path();
        let t = e
            .file_type()
            .map_err(|err| Error::runtime(format!("{}: {err}", path.display())))?;
        let sub = if t.is_dir() {
            folder_submission(&name, &path)
        } else if let Some(stem) = name.strip_suffix(".glsl").filter(|s| !s.is_empty()) {
            if t.is_symlink() || !t.is_file() {
                Submission {
                    student: stem.to_string(),
                    file: Err(format!(
                        "{}: not a regular file (a link or a device): submissions are read only as regular files",
                        path.display()
                    )),
                    files: Vec::new(),
                }
            } else {
                file_submission(stem, &path)
            }
        } else {
            continue;
        };
        if let Some(old) = out.get(&sub.student) {
            return Err(Error::input(format!(
                "{shown}: two submissions are named {}: {} and {}; keep one",
                sub.student,
                old.file
                    .as_ref()
                    .map_or("?".into(), |p| p.display().to_string()),
                path.display()
            )));
        }
        out.insert(sub.student.clone(), sub);
    }
    if out.is_empty() {
        return Err(Error::input(format!(
            "{shown}: no submissions: expected NAME.glsl files or NAME/ folders holding one"
        )));
    }
    Ok(out.into_values().collect())
}

fn read_bytes(path: &Path) -> std::result::Result<Vec<u8>, String> {
    crate::files::read_named(path, Kind::Shader, None).map_err(|e| e.to_string())
}

fn file_submission(student: &str, path: &Path) -> Submission {
    match read_bytes(path) {
        Ok(b) => Submission {
            student: student.to_string(),
            file: Ok(path.to_path_buf()),
            files: vec![(format!("{student}.glsl"), b)],
        },
        Err(e) => Submission {
            student: student.to_string(),
            file: Err(e),
            files: Vec::new(),
        },
    }
}

/// A student's folder: its regular files (links and deeper folders than `MAX_FILES` allows
/// aside) and the one that is the submission.
fn folder_submission(student: &str, dir: &Path) -> Submission {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    let mut problem = None;
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            problem = Some(format!("{}: cannot read the folder", d.display()));
            break;
        };
        let mut entries: Vec<_> = rd.flatten().collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let Ok(t) = e.file_type() else { continue };
            if t.is_dir() {
                stack.push(e.path());
            } else if t.is_file() {
                files.push(e.path());
            }
        }
        if files.len() > MAX_FILES {
            problem = Some(format!(
                "{}: more than {MAX_FILES} files: a submission is a GLSL file and its includes",
                dir.display()
            ));
            break;
        }
    }
    let fail = |why: String| Submission {
        student: student.to_string(),
        file: Err(why),
        files: Vec::new(),
    };
    if let Some(p) = problem {
        return fail(p);
    }
    files.sort();
    let mut read = Vec::new();
    for f in &files {
        match read_bytes(f) {
            Ok(b) => read.push((f.clone(), b)),
            Err(e) => return fail(e),
        }
    }
    let top: Vec<&(PathBuf, Vec<u8>)> = read
        .iter()
        .filter(|(p, _)| p.parent() == Some(dir) && p.extension().is_some_and(|x| x == "glsl"))
        .collect();
    let named = |n: &str| {
        top.iter()
            .find(|(p, _)| p.file_name().is_some_and(|f| f == n))
    };
    let defines = |b: &[u8]| {
        std::str::from_utf8(b).is_ok_and(|t| {
            t.lines()
                .any(|l| l.contains("light_and_material") && l.trim_start().starts_with("vec4"))
        })
    };
    let chosen = match top.as_slice() {
        [] => {
            return fail(format!(
                "{}: no .glsl file in the folder: expected the file defining light_and_material",
                dir.display()
            ));
        }
        [one] => Some(*one),
        _ => named(&format!("{student}.glsl"))
            .or_else(|| named("lighting.glsl"))
            .copied()
            .or_else(|| {
                let d: Vec<_> = top.iter().filter(|(_, b)| defines(b)).collect();
                (d.len() == 1).then(|| *d[0])
            }),
    };
    let Some((file, _)) = chosen else {
        return fail(format!(
            "{}: several .glsl files and not one that is the submission: name it {student}.glsl or lighting.glsl",
            dir.display()
        ));
    };
    Submission {
        student: student.to_string(),
        file: Ok(file.clone()),
        files: read
            .iter()
            .map(|(p, b)| {
                let rel = p.strip_prefix(dir).unwrap_or(p).display().to_string();
                (rel, b.clone())
            })
            .collect(),
    }
}

fn sha256(parts: &[&[u8]]) -> String {
    use sha2::Digest;
    let mut h = sha2::Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// What every record of a run depends on besides the submission: litmus's version, the
/// assignment, the device, judge, suites and timeout.
fn settings(o: &ClassOptions) -> String {
    let g = &o.grade;
    let text = format!(
        "{}|{:?}|{:?}|{:?}|{:?}|{:?}|{}",
        env!("CARGO_PKG_VERSION"),
        o.assignment,
        g.gpu.device,
        g.judge,
        g.suites,
        g.timeout,
        g.gpu.generic_pipelines,
    );
    sha256(&[text.as_bytes()])
}

fn fingerprint(settings: &str, s: &Submission) -> String {
    let mut parts: Vec<&[u8]> = vec![settings.as_bytes(), s.student.as_bytes()];
    for (name, bytes) in &s.files {
        parts.push(name.as_bytes());
        parts.push(bytes);
    }
    if let Err(e) = &s.file {
        parts.push(e.as_bytes());
    }
    sha256(&parts)
}

/// The folders of a class in `out` litmus writes (and `force` removes).
const OURS: [&str; 5] = [MARKER, "gradebook.csv", "index.html", "records", "students"];

/// Take `out` for a class: new or empty, or a class to continue (`resume`) or replace
/// (`force`).
fn claim(out: &Path, resume: bool, force: bool) -> Result<()> {
    if out.is_file() {
        return Err(Error::input(format!(
            "--out {}: is a file; give a folder for the gradebook",
            out.display()
        )));
    }
    let held = OURS.iter().any(|n| out.join(n).exists());
    if held && !resume {
        if !force {
            return Err(Error::input(format!(
                "--out {}: holds a class already; continue it with --resume, or replace it with --force",
                out.display()
            )));
        }
        for n in OURS {
            let p = out.join(n);
            let r = if p.is_dir() {
                std::fs::remove_dir_all(&p)
            } else {
                std::fs::remove_file(&p)
            };
            if let Err(e) = r
                && e.kind() != std::io::ErrorKind::NotFound
            {
                return Err(Error::runtime(format!(
                    "--force: cannot remove {}: {e}",
                    p.display()
                )));
            }
        }
    }
    for d in ["records", "students"] {
        std::fs::create_dir_all(out.join(d)).map_err(|e| {
            Error::runtime(format!(
                "--out {}: cannot create: {e}",
                out.join(d).display()
            ))
        })?;
    }
    Ok(())
}

/// A record read back (a part of a class, or an earlier run's); None when it is not there or
/// not whole.
fn read_record(out: &Path, student: &str) -> Option<Record> {
    let path = out.join("records").join(student).join("record.json");
    let inside = crate::files::Confine::new(out).ok()?;
    let bytes = crate::files::read_named(&path, Kind::Report, Some(&inside)).ok()?;
    serde_json::from_slice(&bytes).ok()
}

/// A name a student's folders may have: one plain path component.
fn safe_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with('.')
        && !s.contains(['/', '\\', '\0'])
        && Path::new(s).components().count() == 1
}

/// Grade the class.
pub fn run(o: &ClassOptions) -> Result<Class> {
    let start = Instant::now();
    let all = submissions(&o.submissions)?;
    let roster: Vec<String> = all.iter().map(|s| s.student.clone()).collect();
    let mine: Vec<&Submission> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| o.shard.is_none_or(|(k, n)| *i as u64 % n == k - 1))
        .map(|(_, s)| s)
        .collect();
    claim(&o.out, o.resume, o.force)?;
    let settings = settings(o);
    let marker = Marker {
        litmus: env!("CARGO_PKG_VERSION").to_string(),
        sheet: Sheet::of(&o.assignment),
        settings: settings.clone(),
        roster: roster.clone(),
        shard: o.shard,
    };
    write_atomic(
        &o.out.join(MARKER),
        serde_json::to_string_pretty(&marker)
            .expect("the marker serializes")
            .as_bytes(),
    )?;
    // Kept: a finished record whose fingerprint is this submission's under these settings.
    let mut records: BTreeMap<String, Record> = BTreeMap::new();
    let mut todo = Vec::new();
    for s in &mine {
        let fp = fingerprint(&settings, s);
        match read_record(&o.out, &s.student).filter(|r| o.resume && r.fingerprint == fp) {
            Some(r) => {
                records.insert(s.student.clone(), r);
            }
            None => todo.push((*s, fp)),
        }
    }
    let kept = records.len();
    let mut bar = crate::progress::Bar::new(
        todo.len() as u64,
        "grade class",
        "submission",
        !o.grade.quiet,
        !o.grade.quiet,
    );
    if kept > 0 && !o.grade.quiet {
        bar.println(&format!(
            "litmus: note: {} kept from the earlier run in {}",
            crate::progress::count(kept, "record"),
            o.out.display()
        ));
    }
    // One student at a time, on all the workers: a student's time limit and the cost measured
    // against litmus's own function are then the student's alone, whatever else is graded.
    // The workers go from one student to the next (each told the student's function), their
    // device and the catalogue's mistakes' pipelines kept: a worker's start and the mistakes'
    // compiles once a class, not once a student.
    let graded = todo.len();
    let scratch = crate::files::Scratch::new("class")?;
    let mut workers = None;
    for (s, fp) in todo {
        let rec = grade_student(o, s, fp, (&scratch, &mut workers))?;
        bar.inc(&format!("{}: {}", rec.student, row_summary(&rec)));
        records.insert(rec.student.clone(), rec);
    }
    if let Some(w) = workers {
        w.finish()
            .map_err(|e| Error::runtime(format!("grade: {e}")))?;
    }
    bar.finish();
    let records: Vec<Record> = records.into_values().collect();
    write_class(&o.out, &Sheet::of(&o.assignment), &records)?;
    Ok(Class {
        records,
        kept,
        graded,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The class's gradebook and summary page from its records.
fn write_class(out: &Path, a: &Sheet, records: &[Record]) -> Result<()> {
    write_atomic(&out.join("gradebook.csv"), gradebook(a, records).as_bytes())?;
    write_atomic(&out.join("index.html"), summary_html(a, records).as_bytes())
}

fn row_summary(r: &Record) -> String {
    match r.status {
        Status::Graded => format!("{} of {}", points(r.score), points(r.max_score)),
        s => s.name().to_string(),
    }
}

/// One student graded on the class's workers (started by the first student graded, in the
/// class's scratch folder): the grade, its record and pictures, the student's report. Only a
/// failure to write (the disk, not the student) is an error.
fn grade_student(
    o: &ClassOptions,
    s: &Submission,
    fp: String,
    (class_scratch, workers): (
        &crate::files::Scratch,
        &mut Option<crate::conform::pool::Pool>,
    ),
) -> Result<Record> {
    let rec_dir = o.out.join("records").join(&s.student);
    let stu_dir = o.out.join("students").join(&s.student);
    for d in [&rec_dir, &stu_dir] {
        let _ = std::fs::remove_dir_all(d);
        std::fs::create_dir_all(d)
            .map_err(|e| Error::runtime(format!("{}: cannot create: {e}", d.display())))?;
    }
    let a = &o.assignment;
    let start = Instant::now();
    let mut record = Record {
        student: s.student.clone(),
        status: Status::Graded,
        score: 0.0,
        max_score: a.max_score(),
        mistakes: Vec::new(),
        seconds: 0.0,
        terms: a.points.iter().map(|(t, _)| (t.to_string(), 0.0)).collect(),
        failing: Vec::new(),
        named: BTreeMap::new(),
        pictures: BTreeMap::new(),
        notes: Vec::new(),
        flags: Vec::new(),
        fingerprint: fp,
    };
    let graded = match &s.file {
        Err(why) => Err((Status::CompileError, why.clone())),
        Ok(file) => {
            let scratch = crate::files::Scratch::new("grade")?;
            let opts = GradeOptions {
                file: file.clone(),
                suites: o.grade.suites.clone(),
                jobs: o.grade.jobs,
                timeout: o.grade.timeout,
                program: o.grade.program.clone(),
                gpu: o.grade.gpu.clone(),
                judge: o.grade.judge,
                scratch: scratch.path().to_path_buf(),
                quiet: true,
                time_limit: Some(a.time_limit),
                terms: Some(a.terms()),
            };
            if workers.is_none() {
                let dir = class_scratch.path();
                let (out, dir) = (dir.join("run"), dir.join("workers"));
                *workers = Some(super::workers(&opts, &out, &dir)?);
            }
            match super::run_on(&opts, workers.as_ref()) {
                Ok(mut g) => {
                    fill(&mut record, &mut g, a, &rec_dir)?;
                    if a.feedback == super::Feedback::Verdicts {
                        g.verdicts_only();
                    }
                    super::html(&g, &stu_dir)?;
                    let mut j = super::json(&g);
                    j["assignment"] = a.score(&g).json(a);
                    j["student"] = serde_json::json!(s.student);
                    j["status"] = serde_json::json!(record.status.name());
                    write_json(&stu_dir.join("grade.json"), &j)?;
                    Ok(())
                }
                Err(e) if e.is_input() => Err((Status::CompileError, e.to_string())),
                Err(e) => Err((Status::Crash, e.to_string())),
            }
        }
    };
    if let Err((status, why)) = graded {
        record.status = status;
        record.notes.push(why.clone());
        write_json(
            &stu_dir.join("grade.json"),
            &serde_json::json!({
                "student": s.student,
                "status": status.name(),
                "error": why,
                "assignment": {"assignment": a.name, "score": 0.0, "max_score": a.max_score()},
            }),
        )?;
        write_atomic(
            &stu_dir.join("index.html"),
            page(
                &format!("{}: {}", s.student, status.name()),
                &format!(
                    "<h1>{}</h1>\n<p><b>{}</b>: 0 of {} points</p>\n<pre>{}</pre>\n",
                    esc(&s.student),
                    status.name(),
                    points(a.max_score()),
                    esc(&why)
                ),
            )
            .as_bytes(),
        )?;
    }
    record.seconds = (start.elapsed().as_secs_f64() * 10.0).round() / 10.0;
    write_json(&rec_dir.join("record.json"), &record)?;
    Ok(record)
}

/// A graded submission's record from its grade: status, points, mistakes, pictures (copied
/// into `dir` before the student's view of the grade drops them).
fn fill(r: &mut Record, g: &mut Grade, a: &Assignment, dir: &Path) -> Result<()> {
    let score = a.score(g);
    r.score = score.score;
    r.terms = score
        .terms
        .iter()
        .map(|t| (t.term.to_string(), t.points))
        .collect();
    r.status = if g
        .broken
        .iter()
        .any(|(_, s, _)| *s == crate::conform::Status::Timeout)
        || g.stopped.is_some()
    {
        Status::Timeout
    } else if !g.broken.is_empty() {
        Status::Crash
    } else {
        Status::Graded
    };
    if let Some(s) = &g.stopped {
        r.notes.push(s.clone());
    }
    if let Some(s) = &g.undiagnosed {
        r.notes.push(s.clone());
        r.flags
            .push("the time limit ended the diagnosis".to_string());
    }
    for (probe, status, metric) in g.broken.iter().take(1) {
        r.notes
            .push(format!("{probe}: {} ({metric})", status.name()));
    }
    for t in &g.terms {
        if t.verdict == Verdict::Fail {
            r.failing.push(t.term.to_string());
            if let Some(probe) = t.worst_probe.clone() {
                let cells = super::report::figures(g, t, &probe, dir)?;
                r.pictures.insert(t.term.to_string(), cells);
            }
        }
    }
    for d in &g.diagnosis {
        if let Some(m) = d.mistake {
            r.named.insert(d.term.to_string(), m.to_string());
            if !r.mistakes.iter().any(|x| x == m) {
                r.mistakes.push(m.to_string());
            }
        }
    }
    if let Some(c) = g.cost.as_ref().filter(|c| c.slow()) {
        let mut s = format!("{:.0}x litmus's own function", c.ratio());
        if c.capped() {
            s += "; its loops ran into lavapipe's limit (65,535 turns): stopped as a timeout";
        } else if c.loop_cap && c.limited.is_none() {
            s += "; lavapipe's loop cap (65,535 iterations) may have ended an endless loop";
        }
        r.notes.push(c.text());
        r.flags.push(format!("slow: {s}"));
    }
    let nonfinite = |pick: fn(&(u64, u64)) -> u64| {
        g.diagnosis
            .iter()
            .filter_map(|d| d.nonfinite.as_ref())
            .any(|n| pick(n) > 0)
    };
    if nonfinite(|n| n.0) {
        r.flags.push("returns NaN".into());
    }
    if nonfinite(|n| n.1) {
        r.flags.push("returns infinity".into());
    }
    Ok(())
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v).expect("a record serializes") + "\n";
    write_atomic(path, text.as_bytes())
}

/// `gradebook.csv`: a row a student, by name: student, score, max_score, status, mistakes
/// (`;`-separated), seconds, each counted term's points, and flags (`; `-separated: a function
/// flagged slow, one that returns NaN or infinity).
pub fn gradebook(a: &Sheet, records: &[Record]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head: Vec<String> = [
        "student",
        "score",
        "max_score",
        "status",
        "mistakes",
        "seconds",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    head.extend(a.points.iter().map(|(t, _)| t.to_string()));
    head.push("flags".into());
    let _ = w.write_record(&head);
    for r in records {
        let mut row = vec![
            r.student.clone(),
            points(r.score),
            points(r.max_score),
            r.status.name().to_string(),
            r.mistakes.join(";"),
            format!("{:.1}", r.seconds),
        ];
        for (t, _) in &a.points {
            let p = r.terms.get(t).copied().unwrap_or(0.0);
            row.push(points(p));
        }
        row.push(r.flags.join("; "));
        let _ = w.write_record(&row);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

fn page(title: &str, body: &str) -> String {
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;margin:2em;max-width:80em}} table{{border-collapse:collapse}} td,th{{padding:.2em .8em;border-bottom:1px solid #ccc;text-align:left}} td.n{{text-align:right}} .row{{display:flex;gap:1em;flex-wrap:wrap}} figure{{margin:0}} img{{image-rendering:pixelated;border:1px solid #999}} .bar{{background:#c33;height:.8em;display:inline-block}} pre{{background:#f4f4f4;padding:.6em;white-space:pre-wrap}}</style></head>\n<body>\n{body}</body></html>\n",
        esc(title)
    )
}

/// Pictures of a term (or a mistake) from the first student, by name, who has them.
fn pictures_of(records: &[Record], term: &str, mistake: Option<&str>) -> String {
    let Some(r) = records.iter().find(|r| {
        r.pictures.contains_key(term)
            && mistake.is_none_or(|m| r.named.get(term).is_some_and(|n| n == m))
    }) else {
        return String::new();
    };
    let mut s = String::from("<div class=\"row\">");
    for (file, caption) in &r.pictures[term] {
        s += &format!(
            "<figure><img src=\"records/{}/{}\" width=\"192\"><figcaption>{} ({})</figcaption></figure>",
            esc(&r.student),
            esc(file),
            esc(caption),
            esc(&r.student)
        );
    }
    s + "</div>"
}

/// `index.html`: the class at a glance.
fn summary_html(a: &Sheet, records: &[Record]) -> String {
    use std::fmt::Write as _;
    let n = records.len();
    let mut body = format!("<h1>{}: {} students</h1>\n", esc(&a.name), n);
    let mut statuses: BTreeMap<&str, usize> = BTreeMap::new();
    for r in records {
        *statuses.entry(r.status.name()).or_default() += 1;
    }
    let graded: Vec<&Record> = records
        .iter()
        .filter(|r| r.status == Status::Graded)
        .collect();
    let mean = records.iter().map(|r| r.score).sum::<f64>() / n.max(1) as f64;
    let full = records.iter().filter(|r| r.score >= r.max_score).count();
    let _ = writeln!(
        body,
        "<p>{} &middot; mean score {} of {} &middot; {} with full marks &middot; {} graded in full</p>",
        statuses
            .iter()
            .map(|(k, v)| format!("{v} {k}"))
            .collect::<Vec<_>>()
            .join(", "),
        points(mean),
        points(a.max_score()),
        full,
        graded.len()
    );
    // Which terms fail most.
    body += "<h2>Terms that fail</h2>\n<table><tr><th>term</th><th>students</th><th></th><th>an example</th></tr>\n";
    let mut terms: Vec<(&str, usize)> = TERMS
        .iter()
        .map(|&t| {
            (
                t,
                records
                    .iter()
                    .filter(|r| r.failing.iter().any(|f| f == t))
                    .count(),
            )
        })
        .filter(|(_, c)| *c > 0)
        .collect();
    terms.sort_by_key(|(t, c)| (std::cmp::Reverse(*c), TERMS.iter().position(|x| x == t)));
    for (t, c) in &terms {
        let _ = writeln!(
            body,
            "<tr><td>{t}</td><td class=\"n\">{c}</td><td><span class=\"bar\" style=\"width:{}em\"></span></td><td>{}</td></tr>",
            (*c * 20).div_ceil(n.max(1)),
            pictures_of(records, t, None)
        );
    }
    body += "</table>\n";
    // How many made each mistake.
    let mut mistakes: BTreeMap<&str, (usize, &str)> = BTreeMap::new();
    for r in records {
        for (term, m) in &r.named {
            let e = mistakes.entry(m.as_str()).or_insert((0, term.as_str()));
            e.0 += 1;
        }
    }
    let mut mistakes: Vec<(&str, (usize, &str))> = mistakes.into_iter().collect();
    mistakes.sort_by_key(|(m, (c, _))| (std::cmp::Reverse(*c), *m));
    body += "<h2>Mistakes named</h2>\n<table><tr><th>mistake</th><th>students</th><th>what it is</th><th>an example</th></tr>\n";
    for (m, (c, term)) in &mistakes {
        let what = crate::gpu::mutant::SHADER_MUTANTS
            .iter()
            .find(|x| x.name == *m)
            .map_or("", |x| x.summary);
        let _ = writeln!(
            body,
            "<tr><td><code>{m}</code></td><td class=\"n\">{c}</td><td>{}</td><td>{}</td></tr>",
            esc(what),
            pictures_of(records, term, Some(m))
        );
    }
    body += "</table>\n";
    // Every student.
    body += "<h2>Students</h2>\n<table><tr><th>student</th><th>score</th><th>status</th><th>failing</th><th>mistakes</th><th>notes</th></tr>\n";
    for r in records {
        let _ = writeln!(
            body,
            "<tr><td><a href=\"students/{0}/index.html\">{0}</a></td><td class=\"n\">{1} / {2}</td><td>{3}</td><td>{4}</td><td>{5}</td><td>{6}</td></tr>",
            esc(&r.student),
            points(r.score),
            points(r.max_score),
            r.status.name(),
            esc(&r.failing.join(", ")),
            esc(&r.mistakes.join(", ")),
            esc(&r
                .flags
                .iter()
                .cloned()
                .chain(
                    r.notes
                        .iter()
                        .filter(|_| r.status != Status::Graded)
                        .cloned()
                )
                .collect::<Vec<_>>()
                .join("; "))
        );
    }
    body += "</table>\n";
    page(&format!("{}: the class", a.name), &body)
}

/// `litmus grade merge OUT DIR...`: the parts of a class graded with `--shard` joined into the
/// class one run gives (records and reports copied, the gradebook and summary made again).
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<Class> {
    let start = Instant::now();
    let parts = crate::shard::find_parts(dirs, MARKER)?;
    claim(out, false, false)?;
    let mut first: Option<Marker> = None;
    let mut records: BTreeMap<String, Record> = BTreeMap::new();
    let mut seen_shards = BTreeSet::new();
    for p in &parts {
        let m: Marker = crate::shard::read_part_json(p, MARKER, "a litmus class marker")?;
        match &first {
            None => first = Some(m.clone()),
            Some(f) if f.settings != m.settings || f.roster != m.roster => {
                return Err(Error::input(format!(
                    "{}: graded with other settings or another roster than {}: merge the parts of one class",
                    p.display(),
                    parts[0].display()
                )));
            }
            Some(_) => {}
        }
        if let Some(s) = m.shard
            && !seen_shards.insert(s)
        {
            return Err(Error::input(format!(
                "{}: shard {}/{} is given twice",
                p.display(),
                s.0,
                s.1
            )));
        }
        if let Some(bad) = m.roster.iter().find(|s| !safe_name(s)) {
            return Err(Error::input(format!(
                "{}: the roster names {bad:?}, not a student's name: not a class litmus wrote",
                p.join(MARKER).display()
            )));
        }
        for student in &m.roster {
            if let Some(r) = read_record(p, student) {
                if records.contains_key(student) {
                    return Err(Error::input(format!(
                        "{}: {student} is graded in two parts",
                        p.display()
                    )));
                }
                let inside = crate::files::Confine::new(p)?;
                for d in ["records", "students"] {
                    copy_tree(
                        &p.join(d).join(student),
                        &out.join(d).join(student),
                        &inside,
                    )?;
                }
                records.insert(student.clone(), r);
            }
        }
    }
    let m = first.expect("find_parts finds one at least");
    let missing: Vec<&String> = m
        .roster
        .iter()
        .filter(|s| !records.contains_key(*s))
        .collect();
    if !missing.is_empty() {
        return Err(Error::input(format!(
            "the parts grade {} of the class's {} students; missing: {} (finish that part with --resume)",
            records.len(),
            m.roster.len(),
            missing
                .iter()
                .take(5)
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let records: Vec<Record> = records.into_values().collect();
    let marker = Marker { shard: None, ..m };
    write_atomic(
        &out.join(MARKER),
        serde_json::to_string_pretty(&marker)
            .expect("the marker serializes")
            .as_bytes(),
    )?;
    write_class(out, &marker.sheet, &records)?;
    Ok(Class {
        kept: records.len(),
        graded: 0,
        records,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Copy a part's folder of one student (regular files, one level deep: a record's pictures, a
/// report's images).
fn copy_tree(from: &Path, to: &Path, inside: &crate::files::Confine) -> Result<()> {
    std::fs::create_dir_all(to)
        .map_err(|e| Error::runtime(format!("{}: cannot create: {e}", to.display())))?;
    let Ok(rd) = std::fs::read_dir(from) else {
        return Ok(());
    };
    for e in rd.flatten() {
        if e.file_type().is_ok_and(|t| t.is_file()) {
            let bytes = crate::files::read_named(&e.path(), Kind::Frame, Some(inside))?;
            write_atomic(&to.join(e.file_name()), &bytes)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(student: &str, score: f64, status: Status, mistakes: &[&str]) -> Record {
        Record {
            student: student.into(),
            status,
            score,
            max_score: 3.0,
            mistakes: mistakes.iter().map(|m| m.to_string()).collect(),
            seconds: 2.25,
            terms: [
                ("diffuse".to_string(), score.min(2.0)),
                ("spot".to_string(), 0.5),
            ]
            .into_iter()
            .collect(),
            failing: Vec::new(),
            named: BTreeMap::new(),
            pictures: BTreeMap::new(),
            notes: Vec::new(),
            flags: Vec::new(),
            fingerprint: String::new(),
        }
    }

    #[test]
    fn the_gradebook_has_a_row_a_student_and_a_column_a_counted_term() {
        let sheet = Sheet {
            name: "w".into(),
            points: vec![("diffuse".into(), 2.0), ("spot".into(), 1.0)],
        };
        let mut slow = record(
            "ann, \"the\" first",
            2.5,
            Status::Graded,
            &["no_spot", "no_quadratic"],
        );
        slow.flags = vec![
            "slow: 36x litmus's own function".into(),
            "returns NaN".into(),
        ];
        let csv = gradebook(
            &sheet,
            &[slow, record("bob", 0.0, Status::CompileError, &[])],
        );
        assert_eq!(
            csv,
            "student,score,max_score,status,mistakes,seconds,diffuse,spot,flags\n\
             \"ann, \"\"the\"\" first\",2.5,3,graded,no_spot;no_quadratic,2.2,2,0.5,slow: 36x litmus's own function; returns NaN\n\
             bob,0,3,compile_error,,2.2,0,0.5,\n"
        );
    }

    #[test]
    fn a_student_s_name_is_one_plain_path_component() {
        for ok in ["ann", "Bob Smith", "x.y", "é"] {
            assert!(safe_name(ok), "{ok}");
        }
        for bad in [
            "", ".", "..", ".hidden", "a/b", "../x", "a\\b", "/abs", "a\0b",
        ] {
            assert!(!safe_name(bad), "{bad}");
        }
    }

    fn tree(files: &[(&str, &str)]) -> PathBuf {
        let dir = crate::files::Scratch::new("class-test").unwrap();
        let path = dir.path().to_path_buf();
        std::mem::forget(dir);
        for (name, text) in files {
            let p = path.join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
        path
    }

    #[test]
    fn submissions_are_files_and_folders_by_student() {
        let d = tree(&[
            ("bob.glsl", "vec4 light_and_material"),
            ("ann/ann.glsl", "#include \"h.glsl\""),
            ("ann/h.glsl", "vec4 light_and_material(...)"),
            ("cy/only.glsl", "vec4 light_and_material"),
            ("dee/a.glsl", "float helper"),
            ("dee/b.glsl", "vec4 light_and_material(vec3 p)"),
            ("eve/a.glsl", "x"),
            ("eve/b.glsl", "y"),
            ("fay/notes.txt", "no glsl"),
            (".git/config", "x"),
            ("README.md", "not a submission"),
        ]);
        std::os::unix::fs::symlink("/etc/passwd", d.join("gus.glsl")).unwrap();
        let s = submissions(&d).unwrap();
        let names: Vec<&str> = s.iter().map(|s| s.student.as_str()).collect();
        assert_eq!(names, ["ann", "bob", "cy", "dee", "eve", "fay", "gus"]);
        let file = |i: usize| {
            s[i].file
                .as_ref()
                .map(|p| p.strip_prefix(&d).unwrap().to_path_buf())
        };
        assert_eq!(file(0), Ok(PathBuf::from("ann/ann.glsl")));
        assert_eq!(s[0].files.len(), 2, "both of ann's files are fingerprinted");
        assert_eq!(file(1), Ok(PathBuf::from("bob.glsl")));
        assert_eq!(file(2), Ok(PathBuf::from("cy/only.glsl")));
        assert_eq!(
            file(3),
            Ok(PathBuf::from("dee/b.glsl")),
            "the one that defines it"
        );
        assert!(
            file(4).unwrap_err().contains("several .glsl files"),
            "{:?}",
            file(4)
        );
        assert!(
            file(5).unwrap_err().contains("no .glsl file"),
            "{:?}",
            file(5)
        );
        assert!(
            file(6).unwrap_err().contains("not a regular file"),
            "{:?}",
            file(6)
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_empty_folder_and_two_submissions_of_one_name_are_refused() {
        let d = tree(&[("README.md", "x")]);
        let e = submissions(&d).unwrap_err().to_string();
        assert!(
            e.contains("no submissions: expected NAME.glsl files"),
            "{e}"
        );
        std::fs::write(d.join("ann.glsl"), "x").unwrap();
        std::fs::create_dir(d.join("ann")).unwrap();
        std::fs::write(d.join("ann/ann.glsl"), "x").unwrap();
        let e = submissions(&d).unwrap_err();
        assert!(e.is_input());
        assert!(
            e.to_string().contains("two submissions are named ann"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}
