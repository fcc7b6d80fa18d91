//! What a fuzz run leaves beside its findings: findings.json (read back by the next run into the
//! same folder, and by `fuzz merge`) and index.html, a page with every finding's images; and
//! `fuzz merge`, which makes one such folder of the folders of a sharded run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{Class, Finding, FuzzReport};
use crate::error::{Error, Result};
use crate::pixels::write_atomic;

/// Write findings.json and index.html into `out`, each atomically.
pub(crate) fn write(out: &Path, report: &FuzzReport) -> Result<()> {
    let json = serde_json::to_string_pretty(report).expect("JSON");
    write_atomic(&out.join("findings.json"), json.as_bytes())?;
    write_atomic(&out.join("index.html"), html(report, out).as_bytes())
}

fn esc(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The page: a summary, then each finding with its case file, its three images and the
/// commands that rerun and explain it. Images are linked where they exist in `out`.
pub fn html(r: &FuzzReport, out: &Path) -> String {
    let mut s = String::from(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>litmus fuzz</title>\n<style>\n\
body{font:14px system-ui,sans-serif;margin:2em;color:#222}h1{font-size:1.4em}h2{font-size:1.15em;margin-top:1.6em}\
h3{font-size:1em;margin:1.2em 0 .3em}code,.m{font-family:monospace;font-size:12px}.bad{color:#c62828}.gap{color:#b26a00}\
figure{margin:0}.row{display:flex;gap:12px;flex-wrap:wrap}img{width:240px;image-rendering:pixelated;border:1px solid #ccc}\
figcaption{font-size:12px}\n</style></head><body>\n",
    );
    let drivers = r.of(Class::Driver).count();
    let gaps = r.of(Class::ModelGap).count();
    s += &format!(
        "<h1>litmus fuzz: {} cases of seed {}{} on {}</h1>\n<p id=\"totals\">{:.1} s, {} failed, {} flaky: \
<span class=\"bad\">{drivers} findings</span> &middot; <span class=\"gap\">{gaps} model gaps</span></p>\n",
        r.cases,
        r.seed,
        r.shard
            .as_ref()
            .map(|k| format!(" (shard {k})"))
            .unwrap_or_default(),
        esc(&r.device),
        r.seconds,
        r.failed,
        r.flaky,
    );
    let sections = [
        (
            Class::Driver,
            "Findings: outside the spec's bounds",
            "Each is a suite case: <code>litmus conform --suite findings --no-builtin</code> reruns them all. \
To report one, attach its case file and images and the explanation of a failing pixel \
(<code>litmus explain CASE --pixel X,Y</code>, a pixel the diff shows).",
        ),
        (
            Class::ModelGap,
            "Model gaps: within the spec's bounds",
            "The driver did what the spec allows and the exact model did not foresee (a depth tie decided \
by the last bit, say): no driver bug. <code>litmus conform --suite model-gaps --no-builtin --judge spec</code> passes them.",
        ),
    ];
    for (class, title, how) in sections {
        let list: Vec<&Finding> = r.of(class).collect();
        s += &format!("<h2>{title} ({})</h2>\n<p>{how}</p>\n", list.len());
        for f in list {
            s += &finding_html(f, out);
        }
    }
    s += "</body></html>\n";
    s
}

fn finding_html(f: &Finding, out: &Path) -> String {
    let dir = Path::new(&f.file).parent().unwrap_or(Path::new(""));
    let mut s = format!(
        "<section id=\"{sig}\"><h3>{sig}</h3>\n<p>met {} times, first after {:.1} s; its case is case {} of seed {} reduced \
(<code>litmus fuzz --seed {} --cases {}</code> generates it again, as the last case); \
<a href=\"{file}\">{file}</a></p>\n<p>the reduced case: {}; it needs: {} (met as {})</p>\n<p class=\"m\">{}</p>\n<div class=\"row\">",
        f.count,
        f.found_after_s,
        f.case,
        f.seed,
        f.seed,
        f.case + 1,
        esc(&f.traits),
        esc(&super::describe_factors(&f.factors)),
        esc(&f.met.join(", ")),
        esc(&f.metric),
        sig = esc(&f.signature),
        file = esc(&f.file),
    );
    for (name, caption) in [
        ("device.png", "the device"),
        ("reference.png", "the model"),
        ("diff.png", "difference"),
    ] {
        let path = dir.join(name);
        if out.join(&path).is_file() {
            s += &format!(
                "<figure><img src=\"{0}\" alt=\"{caption}\"><figcaption>{caption}</figcaption></figure>",
                esc(&path.to_string_lossy())
            );
        }
    }
    s += "</div>";
    // The bundle's other files: what a driver developer opens.
    let rest: Vec<String> = [
        ("README.txt", "how to reproduce"),
        ("explain.txt", "the worst pixel explained"),
        ("capture.rdc", "RenderDoc capture"),
    ]
    .iter()
    .filter(|(name, _)| out.join(dir.join(name)).is_file())
    .map(|(name, what)| {
        format!(
            "<a href=\"{}\">{name}</a> ({what})",
            esc(&dir.join(name).to_string_lossy())
        )
    })
    .collect();
    if !rest.is_empty() {
        s += &format!("<p>{}</p>", rest.join(", "));
    }
    s += "</section>\n";
    s
}

/// Combine the folders of a sharded fuzz run (each with findings.json) into `out`: one finding
/// per signature, its count the sum, its case the smallest (then the first met, the lowest case
/// number), the ways it was met joined; totals summed, seconds the longest shard's. The runs
/// must share the seed.
pub fn merge(out: &Path, parts: &[PathBuf]) -> Result<FuzzReport> {
    let mut reports = Vec::new();
    let parts = crate::shard::find_parts(parts, "findings.json")?;
    for p in &parts {
        if same_folder(p, out) {
            return Err(Error::input(format!(
                "{}: is the --out folder; merge into a new one",
                p.display()
            )));
        }
        let file = p.join("findings.json");
        let r: FuzzReport =
            crate::shard::read_part_json(p, "findings.json", "a litmus fuzz report")?;
        for f in &r.findings {
            finding_dir(f).map_err(|e| Error::input(format!("{}: {e}", file.display())))?;
        }
        reports.push((p, r));
    }
    let Some((_, first)) = reports.first() else {
        return Err(Error::input("give the folders of the shards to merge"));
    };
    let seed = first.seed;
    if let Some((p, r)) = reports.iter().find(|(_, r)| r.seed != seed) {
        return Err(Error::input(format!(
            "{}: seed {} where the first folder ran seed {seed}",
            p.display(),
            r.seed
        )));
    }
    let mut found: BTreeMap<String, (Finding, &Path)> = BTreeMap::new();
    for (p, r) in &reports {
        for f in &r.findings {
            match found.get_mut(&f.signature) {
                Some((kept, from)) => {
                    let count = kept.count + f.count;
                    let mut met = kept.met.clone();
                    met.extend(f.met.iter().filter(|m| !kept.met.contains(m)).cloned());
                    // The smaller case, as one run keeps it; of two the same size, the first met.
                    if (f.size, f.case) < (kept.size, kept.case) {
                        (*kept, *from) = (f.clone(), p.as_path());
                    }
                    kept.count = count;
                    kept.met = met;
                }
                None => {
                    found.insert(f.signature.clone(), (f.clone(), p.as_path()));
                }
            }
        }
    }
    // Every source checked before anything is written: a refused shard leaves no half merge.
    for (f, from) in found.values() {
        source_dir(from, f)?;
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::input(format!("--out {}: {e}", out.display())))?;
    for (f, from) in found.values() {
        copy_finding(from, out, f)?;
    }
    let report = FuzzReport {
        seed,
        cases: reports.iter().map(|(_, r)| r.cases).sum(),
        failed: reports.iter().map(|(_, r)| r.failed).sum(),
        flaky: reports.iter().map(|(_, r)| r.flaky).sum(),
        seconds: reports.iter().map(|(_, r)| r.seconds).fold(0.0, f64::max),
        device: first.device.clone(),
        shard: None,
        // The shards' times summed: the work the run did, not its wall clock.
        times: reports
            .iter()
            .fold(super::Times::default(), |t, (_, r)| super::Times {
                judging_s: t.judging_s + r.times.judging_s,
                reducing_s: t.reducing_s + r.times.reducing_s,
                bundling_s: t.bundling_s + r.times.bundling_s,
            }),
        workers_started: reports.iter().map(|(_, r)| r.workers_started).sum(),
        findings: found.into_values().map(|(f, _)| f).collect(),
    };
    write(out, &report)?;
    Ok(report)
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// The folder of a finding's case inside a run's folder: `findings/SIG` or `model-gaps/SIG`,
/// nothing else (a report from elsewhere may name any path).
fn finding_dir(f: &Finding) -> std::result::Result<&Path, String> {
    use std::path::Component::Normal;
    let rel = Path::new(&f.file).parent().unwrap_or(Path::new(""));
    let parts: Vec<_> = rel.components().collect();
    let inside = matches!(parts.as_slice(), [Normal(top), Normal(_)]
        if [Class::Driver, Class::ModelGap].iter().any(|c| *top == c.folder()));
    match inside {
        true => Ok(rel),
        false => Err(format!(
            "finding {}: its file {} is not inside findings/ or model-gaps/",
            f.signature, f.file
        )),
    }
}

/// A finding's folder in a shard's folder, read only if it is inside: neither it nor its
/// parent may be a link out of it.
fn source_dir(from: &Path, f: &Finding) -> Result<PathBuf> {
    let rel = finding_dir(f).map_err(Error::input)?;
    let src = from.join(rel);
    for d in [
        from.join(rel.parent().unwrap_or(Path::new(""))),
        src.clone(),
    ] {
        let real_dir = std::fs::symlink_metadata(&d).is_ok_and(|m| m.file_type().is_dir());
        if !real_dir {
            return Err(Error::input(format!(
                "{}: finding {}: not a folder of the shard's own (a link, or missing)",
                d.display(),
                f.signature
            )));
        }
    }
    Ok(src)
}

/// Copy a finding's folder (its case, meshes and images: regular files only, never a link)
/// from a shard's folder into `out`.
fn copy_finding(from: &Path, out: &Path, f: &Finding) -> Result<()> {
    let src = source_dir(from, f)?;
    let dst = out.join(finding_dir(f).map_err(Error::input)?);
    std::fs::create_dir_all(&dst).map_err(|e| Error::runtime(format!("{}: {e}", dst.display())))?;
    let entries =
        std::fs::read_dir(&src).map_err(|e| Error::input(format!("{}: {e}", src.display())))?;
    for e in entries.flatten() {
        let regular = e.file_type().is_ok_and(|t| t.is_file());
        if regular {
            let target = dst.join(e.file_name());
            std::fs::copy(e.path(), &target)
                .map_err(|err| Error::runtime(format!("{}: {err}", target.display())))?;
        }
    }
    Ok(())
}
