//! Hot reload's ears: the folders of the scene file, its meshes and their MTL files are watched
//! (inotify, through the notify crate), and a change to one of those files, however it is made
//! (written in place, or written elsewhere and renamed over it as editors save), wakes the
//! viewer's event loop. Folders rather than files are watched so that a file replaced by a
//! rename is still seen: the watch on a file would follow the old inode.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use notify::{EventKind, RecursiveMode, Watcher};

use crate::error::{Error, Result};

/// The files being watched, each as its folder (resolved) joined with its name.
pub struct Watch {
    watcher: notify::RecommendedWatcher,
    files: Arc<Mutex<BTreeSet<PathBuf>>>,
    folders: BTreeSet<PathBuf>,
}

/// `path` as the watcher reports it: the resolved folder and the name.
fn key(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(dir).ok()?.join(name))
}

impl Watch {
    /// A watcher that calls `changed` (on its own thread) with the time of any change to a
    /// watched file.
    pub fn new(changed: impl Fn(Instant) + Send + 'static) -> Result<Watch> {
        let files: Arc<Mutex<BTreeSet<PathBuf>>> = Arc::default();
        let seen = files.clone();
        let watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
            let Ok(event) = event else { return };
            if matches!(event.kind, EventKind::Access(_)) {
                return;
            }
            let watched = seen.lock().unwrap_or_else(|p| p.into_inner());
            if event.paths.iter().any(|p| watched.contains(p)) {
                log::debug!("changed: {:?} {:?}", event.kind, event.paths);
                changed(Instant::now());
            }
        })
        .map_err(|e| Error::runtime(format!("cannot watch files for changes: {e}")))?;
        Ok(Watch {
            watcher,
            files,
            folders: BTreeSet::new(),
        })
    }

    /// Watch exactly `paths` from now on (the scene's files change with its meshes).
    pub fn set(&mut self, paths: &[PathBuf]) -> Result<()> {
        let keys: BTreeSet<PathBuf> = paths.iter().filter_map(|p| key(p)).collect();
        let folders: BTreeSet<PathBuf> = keys
            .iter()
            .filter_map(|k| k.parent().map(Path::to_path_buf))
            .collect();
        for gone in self.folders.difference(&folders) {
            let _ = self.watcher.unwatch(gone);
        }
        for new in folders.difference(&self.folders) {
            self.watcher
                .watch(new, RecursiveMode::NonRecursive)
                .map_err(|e| {
                    Error::runtime(format!("cannot watch {} for changes: {e}", new.display()))
                })?;
        }
        self.folders = folders;
        *self.files.lock().unwrap_or_else(|p| p.into_inner()) = keys;
        Ok(())
    }
}
