//! `litmus dump merge OUT DIR...`: the parts of a dump split with `--shard` or `--range` (on CI
//! jobs, array tasks, machines) joined into the folder one whole dump writes, byte for byte:
//! the frames, frames.csv, SHA256SUMS and dump.json. Every part must come from the same
//! fingerprint, every frame file must match its row's hash, and together the parts must hold
//! every frame of the sequence once; anything else is refused before OUT is written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::fingerprint::Fingerprint;
use super::{valid_rows, write_sums};
use crate::error::{Error, Result};
use crate::pixels::{write_atomic, write_complete};

/// What the merge wrote.
pub struct MergeReport {
    pub parts: usize,
    pub frames: u64,
}

/// One part's rows after checking its files; the header is the first part's.
fn read_part(dir: &Path, header: &mut Option<String>) -> Result<BTreeMap<u64, String>> {
    let manifest = dir.join("frames.csv");
    let text = crate::shard::read_part(dir, "frames.csv")?;
    let head = text.lines().next().unwrap_or_default().to_string();
    match header {
        Some(h) if *h != head => {
            return Err(Error::input(format!(
                "{}: its columns ({head}) differ from the first part's ({h})",
                manifest.display()
            )));
        }
        Some(_) => {}
        None => *header = Some(head.clone()),
    }
    let rows = valid_rows(dir, &head);
    let listed = text.lines().skip(1).filter(|l| !l.is_empty()).count();
    if rows.len() != listed {
        return Err(Error::runtime(format!(
            "{}: {} of its {listed} frames are missing or do not match their hash; \
             finish that part with `litmus dump --resume` first",
            dir.display(),
            listed - rows.len()
        )));
    }
    Ok(rows)
}

/// Frames 0..n missing from `rows`, described for a message (the first few).
fn missing(rows: &BTreeMap<u64, String>, n: u64) -> Option<String> {
    let gone: Vec<u64> = (0..n).filter(|i| !rows.contains_key(i)).collect();
    if gone.is_empty() {
        return None;
    }
    let shown: Vec<String> = gone.iter().take(8).map(|i| i.to_string()).collect();
    let more = if gone.len() > 8 { ", ..." } else { "" };
    Some(format!(
        "{} of {n} frames are in no part (frames {}{more})",
        gone.len(),
        shown.join(", ")
    ))
}

/// Merge the shard folders `roots` into `out`: every frame once, checked against its fingerprint.
pub fn merge(out: &Path, roots: &[PathBuf]) -> Result<MergeReport> {
    let parts = crate::shard::find_parts(roots, "frames.csv")?;
    let mut print: Option<(Fingerprint, PathBuf)> = None;
    let mut header = None;
    // index -> (row, the part it came from)
    let mut all: BTreeMap<u64, (String, PathBuf)> = BTreeMap::new();
    for dir in &parts {
        let p = Fingerprint::read(dir)?;
        if let Some((first, from)) = &print {
            let changed = p.changed(first);
            if !changed.is_empty() {
                return Err(Error::input(format!(
                    "{} and {} are parts of different dumps: {} differ",
                    from.display(),
                    dir.display(),
                    changed.join(", ")
                )));
            }
        } else {
            print = Some((p, dir.clone()));
        }
        for (i, row) in read_part(dir, &mut header)? {
            if let Some((other, from)) = all.get(&i) {
                if *other != row {
                    return Err(Error::input(format!(
                        "frame {i} differs between {} and {}",
                        from.display(),
                        dir.display()
                    )));
                }
                continue;
            }
            all.insert(i, (row, dir.clone()));
        }
    }
    let (print, _) = print.expect("find_parts returns at least one part");
    let header = header.expect("a part was read");
    let rows: BTreeMap<u64, String> = all.iter().map(|(i, (r, _))| (*i, r.clone())).collect();
    if let Some(m) = missing(&rows, print.frames) {
        return Err(Error::input(format!("dump merge: {m}")));
    }
    if out.exists() && std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_some()) {
        return Err(Error::input(format!(
            "dump merge: {} exists and is not empty; give a new folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::input(format!("{}: cannot create: {e}", out.display())))?;
    let depth = header.contains(",depth_file,");
    for (row, dir) in all.values() {
        let f: Vec<&str> = row.split(',').collect();
        let names = if depth { vec![f[1], f[3]] } else { vec![f[1]] };
        for name in names {
            let bytes = super::read_frame(&dir.join(name))?;
            write_complete(&out.join(name), &bytes)?;
        }
    }
    // The same bytes a whole dump writes: frames.csv, SHA256SUMS, then dump.json.
    let mut text = header.clone();
    text.push('\n');
    for line in rows.values() {
        text += line;
        text.push('\n');
    }
    write_atomic(&out.join("frames.csv"), text.as_bytes())?;
    write_sums(out, &header, &rows)?;
    print.write(out)?;
    Ok(MergeReport {
        parts: parts.len(),
        frames: rows.len() as u64,
    })
}
