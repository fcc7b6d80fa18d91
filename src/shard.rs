//! `--shard K/N` and `--shard auto`: which slice of a run (conformance cases, dump frames) this
//! process takes. `auto` reads the slice from the engine that started the job, as Mesa's CI and
//! deqp-runner users start them: GitLab's `parallel:`, a Kubernetes Indexed Job, a Slurm job
//! array. A shard that silently ran everything would be green while proving nothing, so a
//! partial or inconsistent set of variables is refused, and so is `auto` outside any engine.

use crate::error::{Error, Result};

/// What the command line asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardArg {
    /// `K/N`, 1 <= K <= N.
    Fixed(u64, u64),
    /// `auto` or `auto/N` (N: the count, which Kubernetes does not tell its pods).
    Auto(Option<u64>),
}

/// `K/N`, `auto` or `auto/N` (clap's value parser of `--shard`).
pub fn parse(s: &str) -> std::result::Result<ShardArg, String> {
    let bad =
        || format!("expected K/N with 1 <= K <= N (such as 2/8), `auto` or `auto/N`, found `{s}`");
    let count = |n: &str| n.trim().parse::<u64>().ok().filter(|&n| n >= 1);
    match s.trim().split_once('/') {
        None if s.trim() == "auto" => Ok(ShardArg::Auto(None)),
        Some((k, n)) if k.trim() == "auto" => Ok(ShardArg::Auto(Some(count(n).ok_or_else(bad)?))),
        Some((k, n)) => {
            let n = count(n).ok_or_else(bad)?;
            let k = k.trim().parse::<u64>().map_err(|_| bad())?;
            if k < 1 || k > n {
                return Err(bad());
            }
            Ok(ShardArg::Fixed(k, n))
        }
        None => Err(bad()),
    }
}

/// One engine's reading: shard K (1-based) of N and where it came from.
#[derive(Debug, PartialEq, Eq)]
struct Reading {
    engine: &'static str,
    k: u64,
    n: u64,
    said: String,
}

type Env<'a> = &'a dyn Fn(&str) -> Option<String>;

fn number(env: Env, name: &str) -> Result<Option<u64>> {
    match env(name) {
        None => Ok(None),
        Some(v) => {
            v.trim().parse::<u64>().map(Some).map_err(|_| {
                Error::input(format!("--shard auto: {name}={v:?} is not a whole number"))
            })
        }
    }
}

fn partial(engine: &str, set: &str, missing: &str) -> Error {
    Error::input(format!(
        "--shard auto: {set} is set but {missing} is not: a partly configured {engine} job; \
         give --shard K/N or fix the job"
    ))
}

/// GitLab `parallel: N`: CI_NODE_INDEX 1..=N and CI_NODE_TOTAL N. A job without `parallel:`
/// has CI_NODE_TOTAL=1 and no index: not sharded, so not an engine reading.
fn gitlab(env: Env) -> Result<Option<Reading>> {
    let (index, total) = (number(env, "CI_NODE_INDEX")?, number(env, "CI_NODE_TOTAL")?);
    match (index, total) {
        (None, None) | (None, Some(1)) => Ok(None),
        (None, Some(_)) => Err(partial("GitLab", "CI_NODE_TOTAL", "CI_NODE_INDEX")),
        (Some(_), None) => Err(partial("GitLab", "CI_NODE_INDEX", "CI_NODE_TOTAL")),
        (Some(k), Some(n)) if k >= 1 && k <= n => Ok(Some(Reading {
            engine: "GitLab parallel",
            k,
            n,
            said: format!("CI_NODE_INDEX={k}, CI_NODE_TOTAL={n}"),
        })),
        (Some(k), Some(n)) => Err(Error::input(format!(
            "--shard auto: CI_NODE_INDEX={k} is outside 1..=CI_NODE_TOTAL ({n})"
        ))),
    }
}

/// A Kubernetes Indexed Job: JOB_COMPLETION_INDEX 0..N-1; N (the Job's `completions`) is not
/// in the pod's environment, so it comes from `--shard auto/N`.
fn kubernetes(env: Env, count: Option<u64>) -> Result<Option<Reading>> {
    let Some(i) = number(env, "JOB_COMPLETION_INDEX")? else {
        return Ok(None);
    };
    let Some(n) = count else {
        return Err(Error::input(format!(
            "--shard auto: JOB_COMPLETION_INDEX={i} (a Kubernetes Indexed Job) does not say how \
             many pods there are: give --shard auto/N with N = the Job's completions"
        )));
    };
    if i >= n {
        return Err(Error::input(format!(
            "--shard auto/{n}: JOB_COMPLETION_INDEX={i} is outside 0..{n}"
        )));
    }
    Ok(Some(Reading {
        engine: "Kubernetes Indexed Job",
        k: i + 1,
        n,
        said: format!("JOB_COMPLETION_INDEX={i} of {n}"),
    }))
}

/// A Slurm job array: task ids MIN, MIN+STEP, ..., MAX, SLURM_ARRAY_TASK_COUNT of them. Ids that
/// are not evenly spaced (`--array=1,3,7`) cannot be numbered from the variables, so are refused.
fn slurm(env: Env) -> Result<Option<Reading>> {
    let id = number(env, "SLURM_ARRAY_TASK_ID")?;
    let count = number(env, "SLURM_ARRAY_TASK_COUNT")?;
    let min = number(env, "SLURM_ARRAY_TASK_MIN")?;
    let max = number(env, "SLURM_ARRAY_TASK_MAX")?;
    let step = number(env, "SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
    let Some(id) = id else {
        return match (count, env("SLURM_ARRAY_JOB_ID")) {
            (None, None) => Ok(None),
            _ => Err(partial(
                "Slurm array",
                "SLURM_ARRAY_JOB_ID or SLURM_ARRAY_TASK_COUNT",
                "SLURM_ARRAY_TASK_ID",
            )),
        };
    };
    let (Some(n), Some(min), Some(max)) = (count, min, max) else {
        return Err(partial(
            "Slurm array",
            "SLURM_ARRAY_TASK_ID",
            "SLURM_ARRAY_TASK_COUNT, _MIN or _MAX",
        ));
    };
    let even = min <= id && id <= max && (id - min) % step == 0 && (max - min) / step + 1 == n;
    if !even || n == 0 {
        return Err(Error::input(format!(
            "--shard auto: the Slurm array's task ids are not MIN, MIN+STEP, ..., MAX \
             (SLURM_ARRAY_TASK_ID={id}, _MIN={min}, _MAX={max}, _STEP={step}, _COUNT={n}): \
             submit it as --array=A-B or --array=A-B:S"
        )));
    }
    Ok(Some(Reading {
        engine: "Slurm array",
        k: (id - min) / step + 1,
        n,
        said: format!("SLURM_ARRAY_TASK_ID={id} of {min}-{max}"),
    }))
}

/// Resolve `--shard` to (K, N), 1-based, reading `env` for `auto`. Prints where an automatic
/// shard came from.
pub fn resolve_with(arg: ShardArg, env: Env) -> Result<(u64, u64)> {
    let count = match arg {
        ShardArg::Fixed(k, n) => return Ok((k, n)),
        ShardArg::Auto(count) => count,
    };
    let readings: Vec<Reading> = [gitlab(env)?, kubernetes(env, count)?, slurm(env)?]
        .into_iter()
        .flatten()
        .collect();
    let r = match readings.as_slice() {
        [] => {
            return Err(Error::input(
                "--shard auto: no job engine's shard variables are set (GitLab parallel: \
                 CI_NODE_INDEX, CI_NODE_TOTAL; Kubernetes Indexed Job: JOB_COMPLETION_INDEX \
                 with --shard auto/N; Slurm array: SLURM_ARRAY_TASK_ID, _COUNT, _MIN, _MAX); \
                 give --shard K/N to shard by hand",
            ));
        }
        [r] => r,
        [a, b, ..] => {
            return Err(Error::input(format!(
                "--shard auto: two engines set shard variables ({}: {}; {}: {}): give --shard K/N",
                a.engine, a.said, b.engine, b.said
            )));
        }
    };
    if let Some(n) = count.filter(|&n| n != r.n) {
        return Err(Error::input(format!(
            "--shard auto/{n}: the {} has {} shards ({})",
            r.engine, r.n, r.said
        )));
    }
    crate::progress::note(&format!(
        "--shard auto: shard {}/{} from the {} ({})",
        r.k, r.n, r.engine, r.said
    ));
    Ok((r.k, r.n))
}

/// `resolve_with` on the process's environment.
pub fn resolve(arg: ShardArg) -> Result<(u64, u64)> {
    resolve_with(arg, &|name| std::env::var(name).ok())
}

/// The text of `name` in the part folder `dir` (`results.csv`, `summary.json`, `frames.csv`,
/// `dump.json`, `findings.json`): how every merge and resume reads what a run wrote. A part
/// arrives as a CI artifact anyone may have edited, so it is read as any untrusted file is
/// (files.rs: a regular file of bounded size), and must be UTF-8.
pub(crate) fn read_part(dir: &std::path::Path, name: &str) -> Result<String> {
    let path = dir.join(name);
    let bytes = crate::files::read_named(&path, crate::files::Kind::Report, None)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{}: not UTF-8 text (byte {}): not a file litmus wrote",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// `name` in the part folder `dir` read as JSON of `T`; `what` says what it should be ("a
/// litmus fuzz report").
pub(crate) fn read_part_json<T: serde::de::DeserializeOwned>(
    dir: &std::path::Path,
    name: &str,
    what: &str,
) -> Result<T> {
    let text = read_part(dir, name)?;
    serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{}: not {what} ({e})", dir.join(name).display())))
}

/// The part folders below `roots` (a part: a folder holding `marker`), as CI artifacts arrive:
/// each root is a part, or holds parts in nested folders (GitLab's `artifacts/<job>/...`, one
/// folder per Slurm task). A part's own subfolders are not searched; the list is sorted.
pub(crate) fn find_parts(
    roots: &[std::path::PathBuf],
    marker: &str,
) -> Result<Vec<std::path::PathBuf>> {
    fn walk(dir: &std::path::Path, marker: &str, found: &mut Vec<std::path::PathBuf>) {
        if dir.join(marker).is_file() {
            found.push(dir.to_path_buf());
            return;
        }
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut subdirs: Vec<_> = entries
            .flatten()
            .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
            .map(|e| e.path())
            .collect();
        subdirs.sort();
        for d in subdirs {
            walk(&d, marker, found);
        }
    }
    let mut parts = Vec::new();
    for root in roots {
        if !root.is_dir() {
            return Err(Error::input(format!("{}: not a directory", root.display())));
        }
        let before = parts.len();
        walk(root, marker, &mut parts);
        if parts.len() == before {
            return Err(Error::input(format!(
                "{}: holds no {marker}, neither itself nor in a folder below it",
                root.display()
            )));
        }
    }
    parts.sort();
    let n = parts.len();
    parts.dedup();
    if parts.len() != n {
        return Err(Error::input(
            "the same part folder is given twice (directly and through a folder above it)",
        ));
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(vars: &[(&str, &str)], arg: &str) -> std::result::Result<(u64, u64), String> {
        let env = |name: &str| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        };
        resolve_with(parse(arg)?, &env).map_err(|e| e.to_string())
    }

    #[test]
    fn parses_fixed_and_auto() {
        assert_eq!(parse("2/8"), Ok(ShardArg::Fixed(2, 8)));
        assert_eq!(parse("auto"), Ok(ShardArg::Auto(None)));
        assert_eq!(parse("auto/4"), Ok(ShardArg::Auto(Some(4))));
        for bad in ["0/3", "4/3", "auto/0", "x", "2/", "automatic", "1/0"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn gitlab_is_one_based() {
        let v = [("CI_NODE_INDEX", "3"), ("CI_NODE_TOTAL", "4")];
        assert_eq!(with(&v, "auto"), Ok((3, 4)));
        assert_eq!(with(&v, "auto/4"), Ok((3, 4)));
        assert!(with(&v, "auto/5").unwrap_err().contains("has 4 shards"));
        let e = with(&[("CI_NODE_INDEX", "0"), ("CI_NODE_TOTAL", "4")], "auto").unwrap_err();
        assert!(e.contains("outside 1..=CI_NODE_TOTAL"), "{e}");
        let e = with(&[("CI_NODE_INDEX", "2")], "auto").unwrap_err();
        assert!(e.contains("CI_NODE_TOTAL is not"), "{e}");
        let e = with(&[("CI_NODE_TOTAL", "3")], "auto").unwrap_err();
        assert!(e.contains("CI_NODE_INDEX is not"), "{e}");
        // A GitLab job without `parallel:` is not a shard.
        let e = with(&[("CI_NODE_TOTAL", "1")], "auto").unwrap_err();
        assert!(e.contains("no job engine"), "{e}");
    }

    #[test]
    fn kubernetes_is_zero_based_and_needs_the_count() {
        let v = [("JOB_COMPLETION_INDEX", "0")];
        assert_eq!(with(&v, "auto/3"), Ok((1, 3)));
        assert_eq!(with(&[("JOB_COMPLETION_INDEX", "2")], "auto/3"), Ok((3, 3)));
        assert!(with(&v, "auto").unwrap_err().contains("auto/N"));
        let e = with(&[("JOB_COMPLETION_INDEX", "3")], "auto/3").unwrap_err();
        assert!(e.contains("outside 0..3"), "{e}");
        let e = with(&[("JOB_COMPLETION_INDEX", "one")], "auto/3").unwrap_err();
        assert!(e.contains("not a whole number"), "{e}");
    }

    #[test]
    fn slurm_respects_the_minimum_and_step() {
        fn array<'a>(
            id: &'a str,
            min: &'a str,
            max: &'a str,
            step: &'a str,
            n: &'a str,
        ) -> Vec<(&'static str, &'a str)> {
            vec![
                ("SLURM_ARRAY_JOB_ID", "7"),
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", min),
                ("SLURM_ARRAY_TASK_MAX", max),
                ("SLURM_ARRAY_TASK_STEP", step),
                ("SLURM_ARRAY_TASK_COUNT", n),
            ]
        }
        assert_eq!(with(&array("0", "0", "2", "1", "3"), "auto"), Ok((1, 3)));
        assert_eq!(with(&array("2", "0", "2", "1", "3"), "auto"), Ok((3, 3)));
        // --array=5-7 and --array=2-8:3, as Slurm 22.05 sets them.
        assert_eq!(with(&array("6", "5", "7", "1", "3"), "auto"), Ok((2, 3)));
        assert_eq!(with(&array("8", "2", "8", "3", "3"), "auto"), Ok((3, 3)));
        // --array=1,3,7: count 3 but ids spread over 1..=7.
        let e = with(&array("3", "1", "7", "1", "3"), "auto").unwrap_err();
        assert!(e.contains("not MIN, MIN+STEP"), "{e}");
        let e = with(&[("SLURM_ARRAY_TASK_ID", "1")], "auto").unwrap_err();
        assert!(e.contains("partly configured Slurm"), "{e}");
        let e = with(&[("SLURM_ARRAY_JOB_ID", "7")], "auto").unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID is not"), "{e}");
    }

    #[test]
    fn refuses_none_and_two_engines() {
        assert!(with(&[], "auto").unwrap_err().contains("no job engine"));
        let v = [
            ("CI_NODE_INDEX", "1"),
            ("CI_NODE_TOTAL", "2"),
            ("JOB_COMPLETION_INDEX", "0"),
        ];
        let e = with(&v, "auto/2").unwrap_err();
        assert!(e.contains("two engines"), "{e}");
        // A fixed shard ignores the environment.
        assert_eq!(with(&v, "1/5"), Ok((1, 5)));
    }
}
