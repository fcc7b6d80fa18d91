//! A user's suite (`litmus conform --suite DIR`): every `*.toml` scene file below DIR is a case,
//! named by its path (`lighting/my_spot.toml` is `user.lighting.my_spot`), judged as its
//! `[expect]` table says (scene/expect.rs). The files are read and checked here, before a
//! worker starts, so a mistake in one is a located error (exit 2), not a failing case.

use std::path::{Path, PathBuf};

use super::cases::{Case, UserCase, read_case_file};
use crate::error::{Error, Result};
use crate::files::{self, Confine, Kind};
use crate::pixels::{Rgba8, unorm8};
use crate::scene;

/// The first part of every user case's name (built-in cases start `litmus.`).
pub(crate) const PREFIX: &str = "user";

/// Every case of the suites below `dirs`, checked (scene, meshes, reference images unless
/// `blessing`), sorted by name. Two files of one name (in two suites) are an error.
pub(crate) fn load(dirs: &[PathBuf], blessing: bool) -> Result<Vec<Case>> {
    let mut cases: Vec<Case> = Vec::new();
    for dir in dirs {
        let meta = std::fs::metadata(dir).map_err(|e| {
            Error::input(format!(
                "--suite {}: cannot read the folder: {e}",
                dir.display()
            ))
        })?;
        if !meta.is_dir() {
            return Err(Error::input(format!(
                "--suite {}: not a folder (give the folder holding the case files)",
                dir.display()
            )));
        }
        let suite = Confine::new(dir)?;
        let mut files = Vec::new();
        walk(dir, &mut files)?;
        if files.is_empty() {
            return Err(Error::input(format!(
                "--suite {}: no *.toml case files below it",
                dir.display()
            )));
        }
        files.sort();
        for file in files {
            let case = user_case(&suite, &file, blessing)?;
            if let Some(other) = cases.iter().find(|c| c.name == case.name) {
                let first = other.user.as_ref().map(|u| u.file.display().to_string());
                return Err(Error::input(format!(
                    "{}: names the case {}, as {} does (give the suites different folder names)",
                    file.display(),
                    case.name,
                    first.unwrap_or_default()
                )));
            }
            cases.push(case);
        }
    }
    cases.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(cases)
}

/// The `*.toml` files below `dir`, leaving out hidden entries and not following links to
/// folders (a link loop would never end).
fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::input(format!("{}: cannot read the folder: {e}", dir.display())))?;
    for entry in entries {
        let entry =
            entry.map_err(|e| Error::input(format!("{}: cannot read: {e}", dir.display())))?;
        let path = entry.path();
        if entry.file_name().to_string_lossy().starts_with('.') {
            continue;
        }
        let link = entry.file_type().map(|t| t.is_symlink()).unwrap_or(false);
        if path.is_dir() {
            if !link {
                walk(&path, out)?;
            }
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
    Ok(())
}

/// The case name of `file` below `dir`: `user.` and its path's parts, dot-separated.
pub(crate) fn case_name(dir: &Path, file: &Path) -> Result<String> {
    let rel = file.strip_prefix(dir).unwrap_or(file).with_extension("");
    let mut name = String::from(PREFIX);
    for part in rel.components() {
        let part = part.as_os_str().to_string_lossy();
        let ok = !part.is_empty()
            && part
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(Error::input(format!(
                "{}: a case's file and folder names may hold only letters, digits, _ and - (they make its dot-separated name), found \"{part}\"",
                file.display()
            )));
        }
        name.push('.');
        name.push_str(&part);
    }
    Ok(name)
}

/// The case of a suite's scene file `file`, read inside `suite` (its blessed reference if `blessing`).
pub fn user_case(suite: &Confine, file: &Path, blessing: bool) -> Result<Case> {
    let name = case_name(&suite.given, file)?;
    let (text, scene) = read_case_file(file, suite)?;
    // The meshes and MTL files are read now, so a missing one (or one outside the suite) is a
    // located error too.
    let prepared = scene::prepare(&scene)?;
    // A case is judged by coverage: its materials must leave an alpha free (check.rs).
    prepared.check_alphas()?;
    let expect = scene.expect.clone().unwrap_or_default();
    if let Some(r) = &expect.reference {
        // Where every driver's image would be: a per-driver name's folders are the same.
        files::check_inside(&r.path_for("driver"), suite)
            .map_err(|e| e.within(Some(&r.place), &r.key))?;
        if !blessing {
            r.check_present()?;
        }
    }
    let image = &prepared.scene.image;
    Ok(Case {
        name,
        scene: scene.clone(),
        files: Vec::new(),
        method: expect.method(),
        needs_image_side: image
            .width
            .max(image.height)
            .max(expect.requires.image_side),
        selftest: None,
        timeout: None,
        user: Some(UserCase {
            file: file.to_path_buf(),
            suite: suite.clone(),
            expect,
            text,
        }),
        probe: None,
    })
}

/// Whether a reference path is an OpenEXR file (else PNG: the scene format allows no other).
fn is_exr(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// A golden image as 8-bit RGBA: a PNG as it is, an EXR's floats converted as the device
/// converts its colors (clamp, times 255, round to nearest even), so either bless format holds
/// the same 8-bit values.
pub(crate) fn read_reference(path: &Path, suite: &Confine) -> Result<Rgba8> {
    let shown = path.display();
    let bytes = files::read_named(path, Kind::Image, Some(suite))?;
    if !is_exr(path) {
        return crate::pixels::decode_png(&bytes)
            .map_err(|e| Error::input(format!("{shown}: not a readable PNG: {e}")));
    }
    let (width, height, floats) = crate::dump::decode_exr_rgba(&bytes)
        .map_err(|e| Error::input(format!("{shown}: not a readable OpenEXR image: {e}")))?;
    Ok(Rgba8 {
        width,
        height,
        pixels: floats.into_iter().map(unorm8).collect(),
    })
}

/// A device image encoded as the reference file `path` wants it: PNG, or EXR holding each
/// 8-bit value as value / 255 (read back exactly by `read_reference`).
pub(crate) fn encode_reference(image: &Rgba8, path: &Path) -> Result<Vec<u8>> {
    if !is_exr(path) {
        return image.encode_png();
    }
    let floats: Vec<f32> = image.pixels.iter().map(|&v| v as f32 / 255.0).collect();
    crate::dump::encode_exr(&floats, image.width, image.height, 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_path() {
        let d = Path::new("suite");
        let n = |f: &str| case_name(d, &d.join(f));
        assert_eq!(n("lighting/my_spot.toml").unwrap(), "user.lighting.my_spot");
        assert_eq!(n("a-b/c_d/e.toml").unwrap(), "user.a-b.c_d.e");
        let e = n("lighting/my.spot.toml").unwrap_err().to_string();
        assert!(e.contains("found \"my.spot\""), "{e}");
        assert!(n("my spot.toml").is_err());
    }

    #[test]
    fn an_exr_reference_reads_back_the_8_bit_values_it_was_blessed_with() {
        let mut img = Rgba8::new(16, 16);
        for (i, v) in img.pixels.iter_mut().enumerate() {
            *v = (i % 256) as u8;
        }
        let scratch = crate::files::Scratch::new("suite-exr").unwrap();
        let dir = scratch.path();
        let suite = Confine::new(dir).unwrap();
        for name in ["golden.exr", "golden.png"] {
            let path = dir.join(name);
            std::fs::write(&path, encode_reference(&img, &path).unwrap()).unwrap();
            assert_eq!(read_reference(&path, &suite).unwrap(), img, "{name}");
        }
    }
}
