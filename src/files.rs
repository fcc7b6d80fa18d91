//! Reading the files litmus is told about, by one rule (docs/security.md).
//!
//! A path a scene file or a suite names (a mesh, an OBJ's `mtllib`, a golden image, a suite's
//! case file) is read with `read_named`: resolved (symlinks followed), it must be a regular
//! file, inside the suite folder when there is one, no larger than its kind's bound; it is
//! opened without blocking (a FIFO swapped in after the check cannot hang the read) and read
//! through that bound (a file that grows while being read cannot exceed it). A path the command
//! line names is read with `read_given`: the user chose it, so a pipe is fine
//! (`litmus render <(make-scene)`), but not a device, and the read is bounded the same way.
//!
//! A golden image being blessed is written with `write_target`'s checks: inside the suite,
//! never through a symlink.

use std::fs::{File, FileType, Metadata};
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};
use crate::memory::gib;

/// What a file is read as: each kind has its own bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A scene or case file (TOML).
    Scene,
    /// An OBJ mesh.
    Mesh,
    /// An OBJ's material library.
    Mtl,
    /// A PNG or OpenEXR image (golden images, `compare`'s inputs).
    Image,
    /// A list the command line names (caselists, baselines, skips and flakes files).
    List,
    /// A frame file of a dump folder (PNG, EXR, depth), read to check its hash or to make a
    /// video: as large as the largest frame a dump writes.
    Frame,
    /// A user's GLSL (`--shader`, `litmus grade`) and the files it includes.
    Shader,
    /// An assignment's TOML (`litmus grade --assignment`).
    Assignment,
    /// A file a litmus run wrote and another reads back: a shard's results.csv, summary.json,
    /// frames.csv, dump.json or findings.json (CI artifacts, which anyone may have edited).
    Report,
}

impl Kind {
    /// The name messages give it.
    pub(crate) fn what(self) -> &'static str {
        match self {
            Kind::Scene => "scene file",
            Kind::Mesh => "mesh file",
            Kind::Mtl => "MTL file",
            Kind::Image => "image file",
            Kind::List => "list file",
            Kind::Frame => "frame file",
            Kind::Shader => "GLSL file",
            Kind::Assignment => "assignment file",
            Kind::Report => "report file",
        }
    }

    /// The name with its article, for "must be a regular file" messages.
    pub(crate) fn a_what(self) -> &'static str {
        match self {
            Kind::Scene => "a scene file",
            Kind::Mesh => "a mesh file",
            Kind::Mtl => "an MTL file",
            Kind::Image => "an image file",
            Kind::List => "a list file",
            Kind::Frame => "a frame file",
            Kind::Shader => "a GLSL file",
            Kind::Assignment => "an assignment file",
            Kind::Report => "a report file",
        }
    }

    /// The most bytes a file of this kind may have whatever the budget, and the share of the
    /// memory budget it may take: parsing holds the text and what is made from it at once
    /// (an OBJ's vertices and indices take about as much again as its text), so a file may
    /// have a fraction of the budget.
    fn cap_and_share(self) -> (u64, u64) {
        match self {
            Kind::Scene => (16 << 20, 16),
            Kind::Mesh => (1 << 30, 8),
            Kind::Mtl => (16 << 20, 16),
            Kind::Image => (512 << 20, 8),
            Kind::List => (64 << 20, 16),
            // 32768 x 32768 RGBA in 32-bit floats, held once while it is hashed or decoded.
            Kind::Frame => (16 << 30, 2),
            // A lighting function is a page or two; a megabyte is no student's.
            Kind::Shader => (1 << 20, 16),
            // A dozen keys: a megabyte is no course's.
            Kind::Assignment => (1 << 20, 16),
            // A frames.csv of a million frames is about 100 MiB.
            Kind::Report => (1 << 30, 8),
        }
    }

    /// The bound: the cap, or the share of the memory budget if smaller, with the words that
    /// explain it.
    pub(crate) fn bound(self) -> (u64, String) {
        let (cap, share) = self.cap_and_share();
        let (budget, source) = crate::memory::budget();
        let part = budget / share;
        if part < cap {
            let hint = if source == "--max-memory" {
                ""
            } else {
                "; --max-memory raises it"
            };
            (
                part,
                format!(
                    "1/{share} of the memory budget of {}, {source}{hint}",
                    size(budget)
                ),
            )
        } else {
            (cap, format!("the most litmus reads as {}", self.a_what()))
        }
    }
}

/// What a non-regular file is, for the message (`is a character device, not a file`).
fn not_a_file(t: FileType) -> Option<&'static str> {
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("is a directory, not a file")
    } else if t.is_char_device() {
        Some("is a character device, not a file")
    } else if t.is_block_device() {
        Some("is a block device, not a file")
    } else if t.is_fifo() {
        Some("is a FIFO (named pipe), not a file")
    } else if t.is_socket() {
        Some("is a socket, not a file")
    } else {
        Some("is not a regular file")
    }
}

/// A size in bytes for messages: exact under a MiB, else in MiB or GiB.
fn size(b: u64) -> String {
    if b < 1 << 20 {
        format!("{b} bytes")
    } else if b < 1 << 30 {
        format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64)
    } else {
        gib(b)
    }
}

fn too_large(shown: &str, kind: Kind, len: u64) -> Error {
    let (bound, why) = kind.bound();
    Error::input(format!(
        "{shown}: {}, over the {} {} may have ({why})",
        size(len),
        size(bound),
        kind.a_what()
    ))
}

/// `path` with `.` and `..` taken away by name, without the file system (`a/../b` is `b`);
/// None if it climbs above its start.
fn lexical(path: &Path) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            other => out.push(other),
        }
    }
    Some(out)
}

/// The folder a suite's files must stay inside, resolved once (symlinks followed).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Confine {
    /// As given to `--suite`, for messages.
    pub(crate) given: PathBuf,
    /// Canonical.
    pub(crate) root: PathBuf,
    /// What the folder is, for messages: "the suite folder".
    role: &'static str,
    /// Why its files must stay inside.
    rule: &'static str,
}

impl Confine {
    /// Confine reads to `dir` (which must be a folder).
    pub fn new(dir: &Path) -> Result<Confine> {
        let root = std::fs::canonicalize(dir).map_err(|e| {
            Error::input(format!(
                "--suite {}: cannot read the folder: {e}",
                dir.display()
            ))
        })?;
        Ok(Confine {
            given: dir.to_path_buf(),
            root,
            role: "the suite folder",
            rule: "a suite's files must stay inside the folder given to --suite",
        })
    }

    /// The folder of a user's GLSL file, which the files it includes must stay inside.
    pub fn shader_folder(dir: &Path) -> Result<Confine> {
        let root = std::fs::canonicalize(dir)
            .map_err(|e| Error::input(format!("{}: cannot read the folder: {e}", dir.display())))?;
        Ok(Confine {
            given: dir.to_path_buf(),
            root,
            role: "the shader's folder",
            rule: "a GLSL file may include files of its own folder and below only",
        })
    }

    fn outside(&self, shown: &str, real: &Path) -> Error {
        Error::input(format!(
            "{shown}: resolves to {}, outside {} {} ({})",
            real.display(),
            self.role,
            self.given.display(),
            self.rule
        ))
    }

    /// `real` (canonical) if it is inside the suite folder.
    fn check(&self, shown: &str, real: PathBuf) -> Result<PathBuf> {
        if real.starts_with(&self.root) {
            Ok(real)
        } else {
            Err(self.outside(shown, &real))
        }
    }
}

/// Read a file a scene file or a suite names: a regular file (symlinks followed), inside
/// `inside` if given, no larger than its kind's bound. Errors are input errors naming the path
/// and what is wrong; the caller adds where the path was named (`s.toml:3:8: object[0].mesh`).
pub(crate) fn read_named(path: &Path, kind: Kind, inside: Option<&Confine>) -> Result<Vec<u8>> {
    let shown = path.display().to_string();
    let doing = format!("cannot read the {}", kind.what());
    let cannot = |e: std::io::Error| Error::io_failed(&shown, &doing, e);
    let real = std::fs::canonicalize(path).map_err(cannot)?;
    let real = match inside {
        Some(c) => c.check(&shown, real)?,
        None => real,
    };
    let meta = std::fs::metadata(&real).map_err(cannot)?;
    check_regular(&shown, kind, &meta)?;
    // Without O_NONBLOCK, opening a FIFO waits for a writer: one put in place of the checked
    // file would hang here. The opened file is checked again (fstat) before reading.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(&real)
        .map_err(cannot)?;
    let meta = file.metadata().map_err(cannot)?;
    check_regular(&shown, kind, &meta)?;
    read_bounded(file, &shown, kind, meta.len())
}

fn check_regular(shown: &str, kind: Kind, meta: &Metadata) -> Result<()> {
    if let Some(what) = not_a_file(meta.file_type()) {
        return Err(Error::input(format!(
            "{shown}: {what} ({} must be a regular file)",
            kind.a_what()
        )));
    }
    if meta.len() > kind.bound().0 {
        return Err(too_large(shown, kind, meta.len()));
    }
    Ok(())
}

/// Read a file the command line names: a regular file or a pipe (process substitution), not a
/// directory or a device, through its kind's bound.
pub(crate) fn read_given(path: &Path, kind: Kind) -> Result<Vec<u8>> {
    given(path, &path.display().to_string(), kind)
}

/// The text of a file an option names (`--baseline F`), read as `read_given` reads; messages
/// start with the option and the path (`--baseline F: cannot read ...`).
pub fn read_option_text(option: &str, path: &Path, kind: Kind) -> Result<String> {
    let shown = format!("{option} {}", path.display());
    let bytes = given(path, &shown, kind)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{shown}: not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

fn given(path: &Path, shown: &str, kind: Kind) -> Result<Vec<u8>> {
    let doing = format!("cannot read the {}", kind.what());
    let cannot = |e: std::io::Error| Error::io_failed(shown, &doing, e);
    let meta = std::fs::metadata(path).map_err(cannot)?;
    let t = meta.file_type();
    if t.is_dir() {
        return Err(Error::input(format!(
            "{shown}: is a directory, expected {}",
            kind.a_what()
        )));
    }
    if !(t.is_file() || t.is_fifo()) {
        let what = not_a_file(t).unwrap_or_default();
        return Err(Error::input(format!(
            "{shown}: {what} ({} must be a file or a pipe)",
            kind.a_what()
        )));
    }
    if meta.is_file() && meta.len() > kind.bound().0 {
        return Err(too_large(shown, kind, meta.len()));
    }
    let file = File::open(path).map_err(cannot)?;
    read_bounded(
        file,
        shown,
        kind,
        if meta.is_file() { meta.len() } else { 0 },
    )
}

/// Standard input, bounded as a file of `kind` is.
pub fn read_stdin(kind: Kind) -> Result<Vec<u8>> {
    read_bounded(std::io::stdin().lock(), "<stdin>", kind, 0)
}

/// Read at most the bound (and one byte more, to tell a file that grew past it).
fn read_bounded(reader: impl Read, shown: &str, kind: Kind, expected: u64) -> Result<Vec<u8>> {
    let (bound, _) = kind.bound();
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(expected.min(bound) as usize)
        .map_err(|_| {
            Error::runtime(format!(
                "{shown}: cannot allocate {} to read it",
                size(expected)
            ))
        })?;
    reader
        .take(bound + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io_failed(shown, &format!("cannot read the {}", kind.what()), e))?;
    if bytes.len() as u64 > bound {
        return Err(Error::input(format!(
            "{shown}: more than {} (it grew while being read, or is not a plain file); {} may have {}",
            size(bound),
            kind.a_what(),
            size(bound)
        )));
    }
    Ok(bytes)
}

/// The folder of `path` (made absolute, `..` taken away by name): its nearest part that exists,
/// resolved and checked to be inside the suite, the names of the folders below it that do not
/// exist yet, and the file name.
fn folder_inside(
    path: &Path,
    inside: &Confine,
) -> Result<(PathBuf, Vec<std::ffi::OsString>, std::ffi::OsString)> {
    let shown = path.display().to_string();
    let absolute =
        std::path::absolute(path).map_err(|e| Error::runtime(format!("{shown}: {e}")))?;
    let target = lexical(&absolute).ok_or_else(|| inside.outside(&shown, &absolute))?;
    let name = target.file_name().unwrap_or_default().to_owned();
    let mut existing = target.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut missing = Vec::new();
    while std::fs::symlink_metadata(&existing).is_err() {
        let Some(n) = existing.file_name() else { break };
        missing.push(n.to_owned());
        existing.pop();
    }
    missing.reverse();
    // (The suite folder exists, so a path into it has its nearest existing part in it too.)
    let real = std::fs::canonicalize(&existing)
        .map_err(|e| Error::runtime(format!("{}: {e}", existing.display())))?;
    if !real.starts_with(&inside.root) {
        let full: PathBuf = real.join(missing.iter().collect::<PathBuf>()).join(&name);
        return Err(inside.outside(&shown, &full));
    }
    Ok((real, missing, name))
}

/// An error unless `path` stays inside the suite: by name, by every folder of it that exists,
/// and, if the file exists, where it resolves (a golden image before it is read or blessed).
pub(crate) fn check_inside(path: &Path, inside: &Confine) -> Result<()> {
    folder_inside(path, inside)?;
    if let Ok(real) = std::fs::canonicalize(path) {
        inside.check(&path.display().to_string(), real)?;
    }
    Ok(())
}

/// Where a golden image being blessed is written: inside the suite (missing folders are made
/// one by one, each a new folder, so none is reached through a link), and not a symbolic link
/// itself. Returns the path to write.
pub(crate) fn write_target(path: &Path, inside: &Confine) -> Result<PathBuf> {
    let shown = path.display().to_string();
    let (mut dir, missing, name) = folder_inside(path, inside)?;
    for part in missing {
        dir.push(part);
        std::fs::create_dir(&dir)
            .map_err(|e| Error::runtime(format!("cannot create {}: {e}", dir.display())))?;
    }
    let file = dir.join(name);
    if let Ok(m) = std::fs::symlink_metadata(&file) {
        if m.file_type().is_symlink() {
            return Err(Error::input(format!(
                "{shown}: is a symbolic link; a golden image is written only as a file of its own (remove the link)"
            )));
        }
        if let Some(what) = not_a_file(m.file_type()) {
            return Err(Error::input(format!("{shown}: {what}")));
        }
    }
    Ok(file)
}

/// A folder of this process's own under the system's temp folder, `litmus-{what}-{pid}-{n}`:
/// made empty when created, removed with everything in it when dropped (however the work that
/// used it ends, short of the process being killed). The one way litmus makes scratch space:
/// conformance workers, grades, captures, benchmarks, the library's conformance runs.
#[derive(Debug)]
pub struct Scratch {
    path: PathBuf,
}

impl Scratch {
    /// A new, empty scratch folder named for `what`.
    pub fn new(what: &str) -> Result<Scratch> {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("litmus-{what}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).map_err(|e| {
            Error::runtime(format!(
                "cannot create the scratch folder {}: {e}; set TMPDIR to a writable folder",
                path.display()
            ))
        })?;
        Ok(Scratch { path })
    }

    /// A new, empty scratch folder at `path` (a folder inside another's scratch: a conformance
    /// worker's, which its runner removes with its own even when the worker is killed).
    pub(crate) fn at(path: &Path) -> Result<Scratch> {
        let _ = std::fs::remove_dir_all(path);
        std::fs::create_dir_all(path).map_err(|e| {
            Error::runtime(format!(
                "cannot create the scratch folder {}: {e}",
                path.display()
            ))
        })?;
        Ok(Scratch {
            path: path.to_path_buf(),
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_cannot_be_read_keeps_the_system_s_error_as_its_cause() {
        use std::error::Error as _;
        let missing = read_given(Path::new("no/such/scene.toml"), Kind::Scene).unwrap_err();
        let cause = missing.source().expect("the system's error").to_string();
        assert_eq!(cause, "No such file or directory (os error 2)");
        assert!(missing.to_string().ends_with(&cause), "{missing}");
    }

    #[test]
    fn lexical_paths_drop_dots_and_refuse_climbing_out() {
        assert_eq!(
            lexical(Path::new("/a/./b/../c")),
            Some(PathBuf::from("/a/c"))
        );
        assert_eq!(lexical(Path::new("a/../../b")), None);
    }

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(size(512), "512 bytes");
        assert_eq!(size(3 << 20), "3.0 MiB");
        assert_eq!(size(3 << 30), "3.0 GiB");
    }

    #[test]
    fn a_scratch_folder_is_new_empty_and_gone_when_dropped() {
        let a = Scratch::new("test").unwrap();
        let b = Scratch::new("test").unwrap();
        assert_ne!(a.path(), b.path());
        assert!(a.path().is_dir());
        assert_eq!(std::fs::read_dir(a.path()).unwrap().count(), 0);
        std::fs::create_dir_all(a.path().join("x/y")).unwrap();
        std::fs::write(a.path().join("x/y/z"), b"z").unwrap();
        let kept = a.path().to_path_buf();
        drop(a);
        assert!(!kept.exists());
        assert!(b.path().is_dir());
    }
}
