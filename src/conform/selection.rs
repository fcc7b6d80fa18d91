//! Which cases a run covers: `--filter` globs, and the case-list files deqp-runner and Mesa's CI
//! take: a caselist (`--caselist`, one case name a line), and lists of regexes (`--skips`, and
//! `--flakes` for the judging): blank lines and `#` comments skipped, a regex matching anywhere
//! in the name (unanchored, as deqp-runner's). Errors name the option or file:line.

use std::path::{Path, PathBuf};

use super::cases::{self, Case};
use crate::error::{Error, Result};

/// Every built-in case, with the runner's self-test cases when LITMUS_CONFORM_SELFTEST=1,
/// sorted by name.
pub(crate) fn all() -> Vec<Case> {
    let mut out = cases::builtin();
    if super::selftest::enabled() {
        out.extend(super::selftest::cases(&cases::selftest_base()));
        out.sort_by(|a, b| a.name.cmp(&b.name));
    }
    out
}

/// The built-in cases and those of the user's suites (`--suite`), sorted by name; without
/// `builtin`, the suites' alone. `blessing`: references may be missing (about to be written).
pub(crate) fn collect(
    suites: &[std::path::PathBuf],
    builtin: bool,
    blessing: bool,
) -> crate::error::Result<Vec<Case>> {
    let mut out = if builtin { all() } else { Vec::new() };
    out.extend(super::suite::load(suites, blessing)?);
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// What the command line selects, before the shard.
#[derive(Clone, Debug, Default)]
pub struct Selection {
    /// Globs (`*`, `?`, `[...]`); a case matching any is in (all without filters).
    pub filters: Vec<String>,
    /// Caselist files: only the cases they name (all without caselists).
    pub caselists: Vec<PathBuf>,
    /// Regex files: cases matching any are left out, not run and not reported.
    pub skips: Vec<PathBuf>,
    /// User suites (`--suite DIR`): their case files join the built-in cases.
    pub suites: Vec<PathBuf>,
    /// `--no-builtin`: the suites' cases alone.
    pub no_builtin: bool,
    /// `--update-references`: the suites' reference images may be missing (they are about to
    /// be written).
    pub blessing: bool,
    /// `--fraction N` and `--fraction-start K` (deqp-runner's): every N-th case from the K-th
    /// (1-based) of the selection, before sharding.
    pub fraction: Option<(usize, usize)>,
}

impl Selection {
    /// Every case there is to select from.
    pub fn cases(&self) -> Result<Vec<Case>> {
        if self.no_builtin && self.suites.is_empty() {
            return Err(Error::input(
                "--no-builtin: give the cases to run with --suite DIR",
            ));
        }
        collect(&self.suites, !self.no_builtin, self.blessing)
    }
}

/// Each filter compiled (globset), or the option's error.
fn globs(filters: &[String]) -> Result<Vec<globset::GlobMatcher>> {
    filters
        .iter()
        .map(|f| {
            globset::Glob::new(f)
                .map(|g| g.compile_matcher())
                .map_err(|e| Error::input(format!("--filter {f}: not a glob: {}", e.kind())))
        })
        .collect()
}

/// The cases a run covers: those the caselists name and any filter matches, less the skips,
/// then the shard (K of N, 1-based: every N-th from the K-th). Also returns how many the skips
/// left out.
pub fn select(sel: &Selection, shard: Option<(usize, usize)>) -> Result<(Vec<Case>, usize)> {
    let all = sel.cases()?;
    let matchers = globs(&sel.filters)?;
    for (f, m) in sel.filters.iter().zip(&matchers) {
        if !all.iter().any(|c| m.is_match(&c.name)) {
            return Err(Error::input(format!(
                "--filter {f}: matches no case (see `litmus conform --list`)"
            )));
        }
    }
    let names: Vec<&str> = all.iter().map(|c| c.name.as_str()).collect();
    let listed = read_caselists(&sel.caselists, &names)?;
    let skips = RegexList::read(&sel.skips, "--skips")?;
    let mut skipped = 0;
    let picked: Vec<Case> = all
        .into_iter()
        .filter(|c| sel.caselists.is_empty() || listed.contains(&c.name))
        .filter(|c| matchers.is_empty() || matchers.iter().any(|m| m.is_match(&c.name)))
        .filter(|c| {
            let skip = skips.matching(&c.name).is_some();
            skipped += usize::from(skip);
            !skip
        })
        .collect();
    let picked: Vec<Case> = match sel.fraction {
        None => picked,
        Some((n, start)) => picked.into_iter().skip(start - 1).step_by(n).collect(),
    };
    let picked = match shard {
        None => picked,
        Some((k, n)) => picked
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % n == k - 1)
            .map(|(_, c)| c)
            .collect(),
    };
    Ok((picked, skipped))
}

/// Each non-blank, non-comment line of `path` with its 1-based line number.
fn lines(path: &Path, option: &str) -> Result<Vec<(usize, String)>> {
    let text = crate::files::read_option_text(option, path, crate::files::Kind::List)?;
    Ok(text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim().to_string()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .collect())
}

/// The case names of caselist files, each checked against `known` (a name litmus does not have
/// is a mistake in the file, reported with its line).
pub fn read_caselists(files: &[PathBuf], known: &[&str]) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for f in files {
        for (line, name) in lines(f, "--caselist")? {
            if !known.contains(&name.as_str()) {
                return Err(Error::input(format!(
                    "{}:{line}: no case named `{name}` (see `litmus conform --list`)",
                    f.display()
                )));
            }
            names.push(name);
        }
    }
    Ok(names)
}

/// Regexes from files, each remembered with where it came from.
#[derive(Debug, Default)]
pub struct RegexList {
    set: Option<regex::RegexSet>,
    sources: Vec<String>,
}

impl RegexList {
    /// The patterns of these files, one per line (`#` comments), naming `option` in errors.
    pub fn read(files: &[PathBuf], option: &str) -> Result<RegexList> {
        let mut patterns = Vec::new();
        let mut sources = Vec::new();
        for f in files {
            for (line, pattern) in lines(f, option)? {
                regex::Regex::new(&pattern).map_err(|e| {
                    let why = e.to_string();
                    let why = why.lines().last().unwrap_or("invalid").trim();
                    let why = why.trim_start_matches("error: ");
                    Error::input(format!(
                        "{}:{line}: `{pattern}` is not a regular expression: {why}",
                        f.display()
                    ))
                })?;
                sources.push(format!("{}:{line}", f.display()));
                patterns.push(pattern);
            }
        }
        let set = match patterns.is_empty() {
            true => None,
            false => Some(regex::RegexSet::new(&patterns).map_err(|e| {
                Error::input(format!(
                    "{option}: the regular expressions are too large: {e}"
                ))
            })?),
        };
        Ok(RegexList { set, sources })
    }

    /// Where the first regex matching `name` came from (FILE:LINE).
    pub fn matching(&self, name: &str) -> Option<&str> {
        let set = self.set.as_ref()?;
        set.matches(name)
            .iter()
            .next()
            .map(|i| self.sources[i].as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_are_globs() {
        let m = |f: &str, name: &str| globs(&[f.to_string()]).unwrap()[0].is_match(name);
        let name = "litmus.lighting.spot.cutoff_30.gouraud";
        assert!(m("litmus.lighting.*", name));
        assert!(m("*.gouraud", name));
        assert!(m("litmus.*.cutoff_?0.*", name));
        assert!(m("litmus.*.cutoff_[23]0.*", name));
        assert!(!m("litmus.raster.*", name));
        assert!(m("litmus.raster.size.1x1", "litmus.raster.size.1x1"));
        assert!(!m("litmus.raster.size.1x1", "litmus.raster.size.1x17"));
        let e = globs(&["litmus.[oops".into()]).unwrap_err().to_string();
        assert!(
            e.starts_with("--filter litmus.[oops: not a glob: unclosed character class"),
            "{e}"
        );
    }

    /// A list file in a scratch folder of its own (kept while the folder is).
    fn file(tag: &str, text: &str) -> (crate::files::Scratch, PathBuf) {
        let dir = crate::files::Scratch::new(&format!("lists-{tag}")).unwrap();
        let p = dir.path().join("list.txt");
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    #[test]
    fn regexes_match_anywhere_and_say_where_they_came_from() {
        let (_dir, f) = file(
            "skips",
            "# slow\n\nraster\\.size\\.16384\n^litmus\\.lighting\\.spot\\.\n",
        );
        let l = RegexList::read(std::slice::from_ref(&f), "--skips").unwrap();
        let at = |line: usize| format!("{}:{line}", f.display());
        assert_eq!(
            l.matching("litmus.raster.size.16384x1"),
            Some(at(3).as_str())
        );
        assert_eq!(
            l.matching("litmus.lighting.spot.edge"),
            Some(at(4).as_str())
        );
        assert_eq!(l.matching("x.litmus.lighting.spot.edge"), None);
        assert_eq!(l.matching("litmus.raster.size.1x1"), None);
        assert_eq!(RegexList::default().matching("anything"), None);
        let (_dir, bad) = file("bad", "ok\n[unclosed\n");
        let e = RegexList::read(std::slice::from_ref(&bad), "--flakes")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!(
                "{}:2: `[unclosed` is not a regular expression",
                bad.display()
            )),
            "{e}"
        );
    }

    #[test]
    fn caselists_name_known_cases_only() {
        let (_dir, f) = file("cases", "a.one\n# comment\n  a.two  \n");
        assert_eq!(
            read_caselists(std::slice::from_ref(&f), &["a.one", "a.two"]).unwrap(),
            ["a.one", "a.two"]
        );
        let e = read_caselists(std::slice::from_ref(&f), &["a.one"])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "{}:3: no case named `a.two` (see `litmus conform --list`)",
                f.display()
            )
        );
    }
}
