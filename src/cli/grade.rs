//! `litmus grade FILE.glsl`: a user's lighting function, term by term, and its mistake named.

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use super::GpuArgs;
use litmus::backend::GpuOptions;
use litmus::error::{Error, Result};
use litmus::grade::{Assignment, Feedback, GradeOptions, html, json, points, table};

#[derive(Args, Debug)]
#[command(after_help = "\
Your FILE defines vec4 light_and_material(vec3 p, vec3 n, vec3 v) against litmus's uniforms; it
replaces litmus's shaders/lighting.glsl in every shading mode. Start from the template:

  litmus grade --template > mine.glsl       the uniforms documented, a function returning the emission
  litmus grade mine.glsl                    the table: term, verdict, worst pixel, mistake
  litmus grade mine.glsl --html report      the pictures of each failing term, its pixel explained
  litmus grade mine.glsl --json             the same for a program (a course's autograder)
  litmus grade mine.glsl --assignment week2.toml   the points: per term and part, what must pass first
  ... --gradescope results.json             Gradescope's results (examples/gradescope/: setup.sh,
                                            run_autograder); --junit junit.xml for CI-based courses
  litmus render --shader mine.glsl          your function's picture; `litmus view --shader` live

A class at once (a NAME.glsl file or a NAME/ folder per student):

  litmus grade --assignment week2.toml --out week2 submissions/
      week2/gradebook.csv (student, score, max_score, status, mistakes, seconds, a column a
      term, flags), week2/index.html (the mistakes and failing terms, how many, a picture of
      each), week2/students/NAME/ (each student's report, as the assignment's feedback says)
  ... --resume                              continue a killed run: finished students are kept
  ... --shard 2/4 --out part2               a quarter of the class (CI jobs, a Slurm array);
  litmus grade merge week2 part1 part2 part3 part4      the parts as the class one run gives

Each term is judged on its own by input: the built-in lighting cases (or --suite's), in flat,
Gouraud and Phong shading, with every coefficient but that term's zeroed. A part that also
needs another term (attenuation needs the light's terms) is judged only through terms that pass:
a wrong diffuse term is not also reported as wrong attenuation. The device's pixels are judged
against litmus's CPU model as `litmus conform` judges (exactly on lavapipe and SwiftShader,
within the Vulkan spec's bounds elsewhere) with a tolerance of 2 levels. A failing term's pixels
are compared with those of every mistake in the catalogue (`--catalogue`; docs/mistakes.md)
that touches it: the one that reproduces 99% of them is named; when none does, none is named.

Exit codes: 0 every term passes (with --assignment: full marks), 1 a term fails (or the
function never returns), 2 bad input (a compile error or a mistake in the assignment is
FILE:LINE:COL).")]
#[command(args_conflicts_with_subcommands = true)]
pub struct GradeArgs {
    #[command(subcommand)]
    merge: Option<GradeCommand>,
    /// Your GLSL file; or a folder of submissions (with --assignment and --out): a NAME.glsl
    /// file or a NAME/ folder (its file and its includes) per student.
    #[arg(value_name = "FILE.glsl|SUBMISSIONS", required_unless_present_any = ["template", "catalogue"])]
    file: Option<PathBuf>,
    /// A class's output folder (with a folder of submissions): gradebook.csv, index.html,
    /// students/NAME/ and records/NAME/.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the class already in --out: students whose record matches their submission
    /// and the assignment are kept, the rest graded.
    #[arg(long, requires = "out", conflicts_with = "force")]
    resume: bool,
    /// Replace the class already in --out.
    #[arg(long, requires = "out")]
    force: bool,
    /// Grade the K-th of N slices of the class (students K, K+N, ... by name); `auto` takes K
    /// and N from the job engine (GitLab `parallel:`, a Slurm array, `auto/N` for Kubernetes).
    /// `litmus grade merge` joins the parts.
    #[arg(long, value_name = "K/N|auto", value_parser = litmus::shard::parse, requires = "out")]
    shard: Option<litmus::shard::ShardArg>,
    /// Print the grade as JSON on stdout: {"pass", "terms": [{"term", "pass", ...}],
    /// "diagnosis": [{"term", "mistake", ...}]}.
    #[arg(long)]
    json: bool,
    /// Write an HTML report to DIR: each failing term's images (yours, the model's, the
    /// difference, the named mistake's) and its worst pixel explained.
    #[arg(long, value_name = "DIR")]
    html: Option<PathBuf>,
    /// Worker processes (default: the number of cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256))]
    jobs: Option<u32>,
    /// Probe the cases of a suite (`litmus conform --suite`'s folders) instead of the built-in
    /// lighting cases (repeatable).
    #[arg(long, value_name = "DIR")]
    suite: Vec<PathBuf>,
    /// Seconds a probe may take: a function still running then is taken for an endless loop.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    timeout: f64,
    /// How to judge the device (as `litmus conform --judge`; default: auto, or the
    /// assignment's).
    #[arg(long, value_enum, value_name = "HOW")]
    judge: Option<litmus::judge::Judge>,
    /// Score the grade by an assignment file: the terms that count and their points, what
    /// must pass first, partial credit, the device, judge and time limit, what is shown
    /// (docs/grading.md, "For instructors"; examples/grade/week1.toml).
    #[arg(long, value_name = "FILE.toml", conflicts_with_all = ["template", "catalogue"])]
    assignment: Option<PathBuf>,
    /// With --assignment: write Gradescope's results.json to FILE (a test a counted term, its
    /// points and output; written for a compile error too). examples/gradescope/ has the
    /// scripts a course uploads.
    #[arg(long, value_name = "FILE", requires = "assignment")]
    gradescope: Option<PathBuf>,
    /// With --assignment: write JUnit XML to FILE (a test case a counted term, a failure
    /// where it earned less than its points), for CI-based courses.
    #[arg(long, value_name = "FILE", requires = "assignment")]
    junit: Option<PathBuf>,
    /// No progress on stderr.
    #[arg(long, short)]
    quiet: bool,
    /// Print a starting file: the uniforms documented and a function that returns the emission.
    #[arg(long, conflicts_with_all = ["file", "catalogue"])]
    template: bool,
    /// List the catalogue of known mistakes the diagnosis compares with.
    #[arg(long, conflicts_with = "file")]
    catalogue: bool,
    /// With --catalogue: write a picture of each mistake to DIR (the model's frame, the
    /// mistake's and their difference: docs/mistakes.md's pictures).
    #[arg(long, value_name = "DIR", requires = "catalogue")]
    pictures: Option<PathBuf>,
}

#[derive(clap::Subcommand, Debug)]
enum GradeCommand {
    /// Join the parts of a class graded with --shard into the class one run gives.
    Merge(super::MergeArgs),
}

pub fn run(a: &GradeArgs, gpu: &GpuArgs) -> Result<()> {
    if let Some(GradeCommand::Merge(m)) = &a.merge {
        let c = litmus::grade::class::merge(&m.out, &m.dirs)?;
        return class_done(&c, &m.out, a.quiet);
    }
    if a.template {
        print!("{}", litmus::grade::TEMPLATE);
        return Ok(());
    }
    if a.catalogue {
        print!("{}", litmus::grade::catalogue());
        if let Some(dir) = &a.pictures {
            let opts = GpuOptions {
                validate: GpuOptions::validate_from_env(gpu.validate),
                ..gpu.options()
            };
            let written = litmus::grade::pictures(dir, &opts)?;
            eprintln!(
                "litmus: note: {} in {}",
                litmus::progress::count(written.len(), "picture"),
                dir.display()
            );
        }
        return Ok(());
    }
    let file = a.file.clone().expect("clap requires FILE");
    let assignment = a.assignment.as_deref().map(Assignment::load).transpose()?;
    let class = file.is_dir();
    if class && (assignment.is_none() || a.out.is_none()) {
        return Err(Error::input(format!(
            "{}: a folder of submissions is graded with --assignment FILE.toml (the points) and --out DIR (the gradebook)",
            file.display()
        )));
    }
    if let Some(opt) = [(a.out.is_some(), "--out"), (a.shard.is_some(), "--shard")]
        .iter()
        .find(|(given, _)| *given && !class)
        .map(|(_, o)| o)
    {
        return Err(Error::input(format!(
            "{opt}: for a folder of submissions; {} is a file (grade it alone without {opt})",
            file.display()
        )));
    }
    if class && (a.html.is_some() || a.json || a.gradescope.is_some() || a.junit.is_some()) {
        return Err(Error::input(
            "--html, --json, --gradescope and --junit are one student's: a class's reports are DIR/students/NAME/ (index.html, grade.json), its gradebook DIR/gradebook.csv",
        ));
    }
    for (opt, path) in [("--gradescope", &a.gradescope), ("--junit", &a.junit)] {
        if let Some(p) = path.as_ref().filter(|p| p.is_dir()) {
            return Err(Error::input(format!(
                "{opt} {}: is a folder; give the file to write (results.json, junit.xml)",
                p.display()
            )));
        }
    }
    if !(a.timeout > 0.0 && a.timeout.is_finite()) {
        return Err(Error::input(format!(
            "--timeout {}: expected a positive number of seconds",
            a.timeout
        )));
    }
    if let Some(dir) = &a.html {
        if dir.is_file() {
            return Err(Error::input(format!(
                "--html {}: is a file; give a folder for index.html and its images",
                dir.display()
            )));
        }
    }
    // Removed however the grade ends.
    let scratch = litmus::files::Scratch::new("grade")?;
    // The command line's --device and --judge win over the assignment's.
    let mut gpu_options = gpu.options();
    if let (Some(d), None) = (
        assignment.as_ref().and_then(|x| x.device.as_deref()),
        gpu.device.first(),
    ) {
        gpu_options.device = litmus::gpu::DeviceChoice::parse(d);
    }
    let judge = a
        .judge
        .or(assignment.as_ref().map(|x| x.judge))
        .unwrap_or_default();
    let opts = GradeOptions {
        file,
        suites: a.suite.clone(),
        jobs: a
            .jobs
            .map(|j| j as usize)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get())),
        timeout: Duration::from_secs_f64(a.timeout),
        program: Default::default(),
        gpu: gpu_options,
        judge,
        scratch: scratch.path().to_path_buf(),
        quiet: a.quiet || a.json,
        time_limit: assignment.as_ref().map(|x| x.time_limit),
        terms: assignment.as_ref().map(|x| x.terms()),
    };
    if class {
        let out = a.out.clone().expect("checked above");
        let c = litmus::grade::class::run(&litmus::grade::class::ClassOptions {
            submissions: opts.file.clone(),
            assignment: assignment.expect("checked above"),
            out: out.clone(),
            grade: opts,
            shard: a.shard.map(litmus::shard::resolve).transpose()?,
            resume: a.resume,
            force: a.force,
        })?;
        return class_done(&c, &out, a.quiet);
    }
    let started = std::time::Instant::now();
    let mut g = match litmus::grade::run(&opts) {
        Ok(g) => g,
        Err(e) => {
            // A submission that cannot be graded (it does not compile, it cannot be read) is
            // still a result the autograder shows, with the reason; a failure of the machine
            // is not.
            if let (true, Some(x)) = (e.is_input(), &assignment) {
                let why = e.to_string();
                let o = litmus::grade::autograder::Outcome::NotGraded(&why);
                autograder_files(a, x, &o, started.elapsed().as_secs_f64())?;
            }
            return Err(e);
        }
    };
    if assignment
        .as_ref()
        .is_some_and(|x| x.feedback == Feedback::Verdicts)
    {
        g.verdicts_only();
    }
    let score = assignment.as_ref().map(|x| (x, x.score(&g)));
    if let Some((x, s)) = &score {
        let o = litmus::grade::autograder::Outcome::Graded(&g, s);
        autograder_files(a, x, &o, g.seconds)?;
    }
    if let Some(dir) = &a.html {
        html(&g, dir)?;
        if !a.json {
            eprintln!(
                "litmus: note: the report: {}",
                dir.join("index.html").display()
            );
        }
    }
    if a.json {
        let mut out = json(&g);
        if let Some((x, s)) = &score {
            out["assignment"] = s.json(x);
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&out).expect("the grade serializes")
        );
    } else {
        print!("{}", table(&g));
        if let Some((x, s)) = &score {
            print!("{}", s.text(x));
        }
    }
    if let Some((_, s)) = &score {
        // Full marks exit 0; the one line names the points (the table or the JSON said why).
        if s.score >= s.max_score {
            return Ok(());
        }
        return Err(Error::runtime(format!(
            "{}: {} of {} points",
            g.file.display(),
            points(s.score),
            points(s.max_score)
        )));
    }
    if g.pass() {
        return Ok(());
    }
    // Exit 1 with one line saying what failed (the table or the JSON said the rest).
    let failing: Vec<String> = g
        .terms
        .iter()
        .filter(|t| t.verdict == litmus::grade::Verdict::Fail)
        .map(|t| {
            match g
                .diagnosis
                .iter()
                .find(|d| d.term == t.term)
                .and_then(|d| d.mistake)
            {
                Some(m) => format!("{} ({m})", t.term),
                None => t.term.to_string(),
            }
        })
        .collect();
    Err(Error::runtime(if g.broken.is_empty() {
        format!("{}: failing: {}", g.file.display(), failing.join(", "))
    } else {
        format!(
            "{}: light_and_material did not finish on {} (an endless loop?): see the table",
            g.file.display(),
            litmus::progress::count(g.broken.len(), "probe")
        )
    }))
}

/// A class's last lines: the statuses and where the gradebook is. Exit 0: every submission has
/// its row (a student's compile error or endless loop is the student's grade, not a failure).
fn class_done(c: &litmus::grade::class::Class, out: &std::path::Path, quiet: bool) -> Result<()> {
    use litmus::grade::class::Status;
    let count = |s: Status| c.records.iter().filter(|r| r.status == s).count();
    if !quiet {
        let mean = c.records.iter().map(|r| r.score).sum::<f64>() / c.records.len().max(1) as f64;
        let max = c.records.first().map_or(0.0, |r| r.max_score);
        eprintln!(
            "litmus: {}: {} graded, {} compile_error, {} timeout, {} crash; mean {} of {} points; {} in {:.1} s{}",
            litmus::progress::count(c.records.len(), "submission"),
            count(Status::Graded),
            count(Status::CompileError),
            count(Status::Timeout),
            count(Status::Crash),
            points(mean),
            points(max),
            litmus::progress::count(c.graded, "grade"),
            c.seconds,
            if c.kept > 0 {
                format!(" ({} kept)", c.kept)
            } else {
                String::new()
            }
        );
        eprintln!(
            "litmus: note: {} and {}",
            out.join("gradebook.csv").display(),
            out.join("index.html").display()
        );
    }
    Ok(())
}

/// `--gradescope` and `--junit`: the files an autograder reads.
fn autograder_files(
    a: &GradeArgs,
    x: &Assignment,
    o: &litmus::grade::autograder::Outcome,
    seconds: f64,
) -> Result<()> {
    use litmus::grade::autograder;
    if let Some(path) = &a.gradescope {
        let json = autograder::gradescope(x, o, seconds);
        autograder::write(
            path,
            &(serde_json::to_string_pretty(&json).expect("the results serialize") + "\n"),
        )?;
    }
    if let Some(path) = &a.junit {
        let name = a
            .file
            .as_ref()
            .and_then(|f| f.file_stem())
            .map_or("submission".into(), |s| s.to_string_lossy().to_string());
        autograder::write(path, &autograder::junit(x, &[(&name, o, seconds)]))?;
    }
    Ok(())
}
