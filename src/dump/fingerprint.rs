//! What a folder of frames was made from: a fingerprint of everything that decides the pixels
//! (the scene as loaded, its meshes and OBJ/MTL materials, the animation, the options, the litmus
//! version, the device and driver), kept in DIR/dump.json. `--resume` continues a dump only when
//! the fingerprint is the same, and says which part changed when it is not; a new dump into a
//! folder that holds one is refused unless `--force` replaces it.

use std::path::Path;

use super::{DumpOptions, fnv1a};
use crate::backend::Session;
use crate::error::{Error, Result};
use crate::pixels::write_atomic;
use crate::scene::animate::Animation;
use crate::scene::{Prepared, Scene};

pub(crate) const FILE: &str = "dump.json";

/// The parts, each a hash or a name; compared part by part so a refusal can say what changed.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Fingerprint {
    pub(crate) litmus: String,
    /// The whole sequence's frame count (also in `options`): what a merge must cover.
    pub frames: u64,
    pub scene: String,
    pub(crate) meshes: String,
    pub materials: String,
    pub animation: String,
    pub(crate) options: String,
    pub device: String,
    /// The animation's frames per second (`animation.fps`), if the scene gives one: the rate
    /// `litmus dump video` uses without `--fps`. Part of the scene's hash already.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fps: Option<String>,
}

fn hex(bytes: &[u8]) -> String {
    format!("{:016x}", fnv1a(bytes))
}

impl Fingerprint {
    pub fn of(
        scene: &Scene,
        anim: &Animation,
        base: &Prepared,
        opts: &DumpOptions,
        session: &Session,
    ) -> Fingerprint {
        // The folder the scene was read from decides nothing the meshes do not show.
        let scene = Scene {
            base_dir: Default::default(),
            provenance: Default::default(),
            confine: None,
            ..scene.clone()
        };
        let mut meshes = Vec::new();
        for d in &base.draws {
            meshes.extend_from_slice(bytemuck::cast_slice(&d.mesh.vertices));
            meshes.extend_from_slice(bytemuck::cast_slice(&d.mesh.triangles));
        }

        let device = match session.context() {
            Some(c) => format!("{} ({})", c.device_name(), c.report.driver),
            None => session.device_name(),
        };
        Fingerprint {
            litmus: env!("CARGO_PKG_VERSION").to_string(),
            frames: opts.frames,
            scene: hex(format!("{scene:?}").as_bytes()),
            meshes: hex(&meshes),
            materials: hex(format!("{:?}", base.materials).as_bytes()),
            animation: hex(format!("{anim:?}").as_bytes()),
            options: format!(
                "{} frames, {}{}, {:?}{}",
                opts.frames,
                opts.format.ext(),
                if opts.depth { " with depth" } else { "" },
                opts.backend,
                // A user's function or a mistake draws other frames (`--shader`, `--mistake`):
                // its id, with a hash of the user's text, so an edited file is not resumed.
                match session.function() {
                    f if f.is_builtin() => String::new(),
                    f => format!(", lighting {}", f.id()),
                }
            ),
            device,
            fps: anim.fps.map(|f| f.to_string()),
        }
    }

    /// The parts that differ from `old`, by name.
    pub(crate) fn changed(&self, old: &Fingerprint) -> Vec<String> {
        // (what, now, then, shown): hashes are named alone, names and versions shown.
        let parts = [
            ("the litmus version", &self.litmus, &old.litmus, true),
            ("the scene", &self.scene, &old.scene, false),
            ("the meshes", &self.meshes, &old.meshes, false),
            (
                "the materials (the scene's and the MTL files')",
                &self.materials,
                &old.materials,
                false,
            ),
            (
                "the animation (orbits, sweeps)",
                &self.animation,
                &old.animation,
                false,
            ),
            ("the options", &self.options, &old.options, true),
            ("the device", &self.device, &old.device, true),
        ];
        parts
            .iter()
            .filter(|(_, now, then, _)| now != then)
            .map(|(what, now, then, shown)| match shown {
                true => format!("{what} ({then} then, {now} now)"),
                false => what.to_string(),
            })
            .collect()
    }

    /// With `resume`: refuse unless the folder's fingerprint is this one. Then (re)write it.
    pub fn check_and_write(&self, out: &Path, resume: bool) -> Result<()> {
        let file = out.join(FILE);
        if resume && out.join("frames.csv").exists() {
            let old = Fingerprint::read(out).ok();
            let changed = match &old {
                Some(old) => self.changed(old),
                None => vec![format!(
                    "unknown: {} is missing or unreadable",
                    file.display()
                )],
            };
            if !changed.is_empty() {
                return Err(Error::input(format!(
                    "--resume: the frames in {} were made from something else: {} changed; render them again with --force",
                    out.display(),
                    changed.join(", ")
                )));
            }
        }
        self.write(out)
    }

    pub(crate) fn write(&self, out: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("JSON") + "\n";
        write_atomic(&out.join(FILE), text.as_bytes())
    }

    /// The fingerprint a folder holds.
    pub(crate) fn read(dir: &Path) -> Result<Fingerprint> {
        crate::shard::read_part_json(dir, FILE, "a litmus dump fingerprint")
    }
}

/// Is `name` one of the files a dump writes?
fn is_dump_file(name: &str) -> bool {
    let frame = |prefix: &str| {
        name.strip_prefix(prefix).is_some_and(|rest| {
            rest.strip_suffix(".png")
                .or_else(|| rest.strip_suffix(".exr"))
                .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
        })
    };
    name == "frames.csv"
        || name == FILE
        || name == super::SUMS
        || frame("frame_")
        || frame("depth_")
}

/// Make `out` this run's: a folder holding another dump is refused unless the run resumes it or
/// `force` removes that dump's files (litmus's own: frames, depth, frames.csv, dump.json).
pub fn claim_folder(out: &Path, resume: bool, force: bool) -> Result<()> {
    let ours: Vec<std::path::PathBuf> = std::fs::read_dir(out)
        .map(|d| {
            d.flatten()
                .filter(|e| e.file_name().to_str().is_some_and(is_dump_file))
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default();
    // frames.csv and dump.json without a frame: a run that stopped before its first frame,
    // nothing to protect.
    let frames = ours
        .iter()
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("frame_") || n.starts_with("depth_"))
        })
        .count();
    if ours.is_empty() || resume {
        return Ok(());
    }
    if !force && frames > 0 {
        return Err(Error::input(format!(
            "--out {}: holds another dump ({frames} frame files); continue it with --resume, or replace it with --force",
            out.display()
        )));
    }
    for p in ours {
        std::fs::remove_file(&p)
            .map_err(|e| Error::runtime(format!("--force: cannot remove {}: {e}", p.display())))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn only_litmus_names_are_dump_files() {
        for n in [
            "frames.csv",
            "dump.json",
            "frame_007.png",
            "depth_12.exr",
            "frame_0.exr",
        ] {
            assert!(super::is_dump_file(n), "{n}");
        }
        for n in [
            "frame_.png",
            "frame_01.jpg",
            "notes.txt",
            "frame_1a.png",
            "my_frame_1.png",
        ] {
            assert!(!super::is_dump_file(n), "{n}");
        }
    }
}
