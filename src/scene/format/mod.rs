//! The TOML scene format (docs/scene-format.md): reading a file into a `Scene`.
//!
//! serde reads the file into `File*` structs whose leaves are `toml::Spanned`, so every value
//! keeps its place in the file; the `Cx` methods then check ranges and fill defaults from the
//! `Default` impls in `scene/mod.rs`. Every error names the file, the line and column, and the
//! key. This file owns the schema, the reading, the error messages (with suggestions for
//! misspelled keys), the number, color and vector checks, and the image, camera, lighting and
//! material tables; `format/lights.rs`, `format/objects.rs` and `format/animation.rs` the
//! tables their names say.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;

use super::limits;
use super::mesh::{MAX_TRIANGLES, MeshSource};
use super::{
    Camera, Color, ImageDesc, Interpolation, Light, LightKind, Lighting, MAX_LIGHTS, Material,
    Object, Projection, Scene, Shading,
};
use crate::error::{Error, Place, Result};
use crate::scene::animate::{Animation, Orbit, Sweep};

mod animation;
mod expect;
mod lights;
mod objects;

/// The largest image side the format accepts; the device's maxImageDimension2D is checked too.
pub const MAX_IMAGE_SIDE: i64 = 32768;

/// The most frames one animation may have.
pub(crate) const MAX_FRAMES: i64 = 100_000_000;

type S<T> = Option<Spanned<T>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScene {
    image: Option<FileImage>,
    camera: Option<FileCamera>,
    lighting: Option<FileLighting>,
    light: Option<Vec<Spanned<FileLight>>>,
    material: Option<BTreeMap<Spanned<String>, FileMaterial>>,
    object: Option<Vec<Spanned<FileObject>>>,
    animation: Option<FileAnimation>,
    expect: Option<expect::FileExpect>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileAnimation {
    frames: S<i64>,
    fps: S<f64>,
    camera_orbit: S<f64>,
    camera_orbit_axis: S<Vec<f64>>,
    light_orbit: Option<Vec<Spanned<FileLightOrbit>>>,
    sweep: Option<Vec<Spanned<FileSweep>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLightOrbit {
    light: S<i64>,
    degrees: S<f64>,
    axis: S<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSweep {
    path: S<String>,
    from: S<f64>,
    to: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileImage {
    width: S<i64>,
    height: S<i64>,
    background: S<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileCamera {
    eye: S<Vec<f64>>,
    target: S<Vec<f64>>,
    up: S<Vec<f64>>,
    fov_y: S<f64>,
    ortho_height: S<f64>,
    near: S<f64>,
    far: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLighting {
    shading: S<String>,
    interpolation: S<String>,
    global_ambient: S<Vec<f64>>,
    local_viewer: S<bool>,
    two_sided: S<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLight {
    #[serde(rename = "type")]
    kind: S<String>,
    direction: S<Vec<f64>>,
    position: S<Vec<f64>>,
    ambient: S<Vec<f64>>,
    diffuse: S<Vec<f64>>,
    specular: S<Vec<f64>>,
    attenuation: S<Vec<f64>>,
    cutoff: S<f64>,
    exponent: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileMaterial {
    ambient: S<Vec<f64>>,
    diffuse: S<Vec<f64>>,
    specular: S<Vec<f64>>,
    emission: S<Vec<f64>>,
    shininess: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileObject {
    mesh: S<toml::Value>,
    material: S<String>,
    translate: S<Vec<f64>>,
    rotate: S<Vec<f64>>,
    scale: S<toml::Value>,
}

/// Read and parse a scene file; relative mesh paths resolve against its directory.
pub fn load(path: &Path) -> Result<Scene> {
    let shown = path.display().to_string();
    // The command line named it: a pipe is fine (`litmus render <(make-scene)`), the read is
    // bounded all the same.
    let bytes = crate::files::read_given(path, crate::files::Kind::Scene)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{shown}: not UTF-8 text (byte {}): expected a TOML scene file",
            e.utf8_error().valid_up_to()
        ))
    })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let scene = parse_str(
        &text,
        &shown,
        if base.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            base
        },
    )?;
    warn_about(&scene, &shown);
    Ok(scene)
}

/// A scene file's text read from standard input (`-`), with the warnings `load` gives.
pub fn load_text(text: &str, file: &str, base_dir: PathBuf) -> Result<Scene> {
    let scene = parse_str(text, file, base_dir)?;
    warn_about(&scene, file);
    Ok(scene)
}

/// serde's "unknown field `cuttoff`, expected one of `a`, `b`, ..." with the nearest valid key
/// named when one is within two edits: "...; did you mean `cutoff`?".
fn with_suggestion(msg: &str) -> String {
    let Some(rest) = msg.strip_prefix("unknown field `") else {
        return msg.to_string();
    };
    let Some((unknown, valid)) = rest.split_once('`') else {
        return msg.to_string();
    };
    let valid: Vec<&str> = valid.split('`').skip(1).step_by(2).collect();
    match nearest(unknown, &valid) {
        Some(k) => format!("{msg}; did you mean `{k}`?"),
        None => msg.to_string(),
    }
}

/// The valid name nearest to `unknown`, when it is within two edits (a likely misspelling).
pub(super) fn nearest<'a>(unknown: &str, valid: &[&'a str]) -> Option<&'a str> {
    valid
        .iter()
        .map(|k| (edit_distance(unknown, k), *k))
        .min()
        .filter(|(d, _)| *d <= 2 && *d < unknown.len())
        .map(|(_, k)| k)
}

/// Levenshtein distance (insertions, deletions, substitutions), for key suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (diag + usize::from(ca != cb)).min(up + 1).min(row[j] + 1);
            diag = up;
        }
    }
    row[b.len()]
}

/// A linter's warnings for a scene that loads but may not be what was meant.
fn warn_about(scene: &Scene, file: &str) {
    if scene.objects.is_empty() {
        log::warn!("{file}: no [[object]]: the image is the background alone");
    }
    if scene.lights.is_empty() && scene.lighting.shading != crate::scene::Shading::Unlit {
        log::warn!("{file}: no [[light]]: only emission and the global ambient light the objects");
    }
}

/// Parse scene text; `file` is the name used in messages.
pub fn parse_str(text: &str, file: &str, base_dir: PathBuf) -> Result<Scene> {
    let cx = Cx { src: text, file };
    let parsed: FileScene = toml::from_str(text).map_err(|e| cx.toml_error(&e))?;
    let mut scene = Scene {
        base_dir,
        ..Scene::default()
    };
    if let Some(img) = &parsed.image {
        scene.image = cx.image(img)?;
        scene.provenance.width = cx.origin(img.width.as_ref().map(|v| v.span()));
        scene.provenance.height = cx.origin(img.height.as_ref().map(|v| v.span()));
    }
    if let Some(cam) = &parsed.camera {
        scene.camera = cx.camera(cam)?;
    }
    if let Some(l) = &parsed.lighting {
        scene.lighting = cx.lighting(l)?;
    }
    for (i, light) in parsed.light.iter().flatten().enumerate() {
        if i >= MAX_LIGHTS {
            return Err(cx.err(
                light.span(),
                "light",
                format!(
                    "too many lights: at most {MAX_LIGHTS} are supported, this is light {}",
                    i + 1
                ),
            ));
        }
        scene
            .lights
            .push(cx.light(light.get_ref(), &format!("light[{i}]"))?);
    }
    for (name, m) in parsed.material.iter().flatten() {
        let key = format!("material.{}", name.get_ref());
        scene
            .materials
            .push((name.get_ref().clone(), cx.material(m, &key)?));
        let diffuse = m.diffuse.as_ref().map(|d| d.span());
        scene
            .provenance
            .materials
            .push(cx.origin(diffuse.or(Some(name.span()))));
    }
    for (i, object) in parsed.object.iter().flatten().enumerate() {
        let o = cx.object(object, &format!("object[{i}]"))?;
        if let Some(name) = &o.material {
            if scene.material_index(name).is_none() {
                let span = object
                    .get_ref()
                    .material
                    .as_ref()
                    .map_or(object.span(), |m| m.span());
                let known: Vec<&str> = scene.materials.iter().map(|(n, _)| n.as_str()).collect();
                let known = if known.is_empty() {
                    "none are defined".to_string()
                } else {
                    format!("defined: {}", known.join(", "))
                };
                return Err(cx.err(
                    span,
                    &format!("object[{i}].material"),
                    format!("no material named `{name}` ({known})"),
                ));
            }
        }
        scene.objects.push(o);
        let mesh = object.get_ref().mesh.as_ref().map(|m| m.span());
        scene
            .provenance
            .objects
            .push(cx.origin(mesh.or(Some(object.span()))));
    }
    if let Some(a) = &parsed.animation {
        scene.animation = cx.animation(a, &scene)?;
    }
    if let Some(e) = &parsed.expect {
        scene.expect = Some(cx.expect(e, &scene.base_dir)?);
    }
    Ok(scene)
}

/// Parsing context: the source text and its name, to turn byte spans into `file:line:col`.
pub(super) struct Cx<'a> {
    src: &'a str,
    file: &'a str,
}

impl Cx<'_> {
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let p = Place::in_text(self.file, self.src, offset);
        (p.line.unwrap_or(1) as usize, p.column.unwrap_or(1) as usize)
    }

    /// The origin of a value at `span` (none: the default).
    fn origin(&self, span: Option<Range<usize>>) -> crate::scene::Origin {
        match span {
            Some(span) => {
                let (line, col) = self.line_col(span.start);
                crate::scene::Origin::File(Place::at(self.file, line as u32, col as u32))
            }
            None => crate::scene::Origin::Default,
        }
    }

    pub(super) fn err(&self, span: Range<usize>, key: &str, msg: impl std::fmt::Display) -> Error {
        let (line, col) = self.line_col(span.start);
        Error::input_at(self.file, line as u32, col as u32, key, msg.to_string())
    }

    /// Where the value at `span` is.
    pub(super) fn place(&self, span: Range<usize>) -> Place {
        let (line, col) = self.line_col(span.start);
        Place::at(self.file, line as u32, col as u32)
    }

    /// A serde/TOML error, with the key taken from the offending line where there is one.
    fn toml_error(&self, e: &toml::de::Error) -> Error {
        // serde names Rust types; say what the file should hold instead.
        let msg = e
            .message()
            .trim_end()
            .replace("expected i64", "expected an integer")
            .replace("expected f64", "expected a number")
            .replace("expected bool", "expected true or false")
            .replace(
                "expected a sequence",
                "expected an array such as [1.0, 0.5, 0.0]",
            )
            .replace("expected a string", "expected a string in quotes");
        let msg = with_suggestion(&msg);
        let msg = msg.as_str();
        let Some(span) = e.span() else {
            return Place::file(self.file).error(None, msg).caused_by(e.clone());
        };
        let (line, col) = self.line_col(span.start);
        let text = self.src.lines().nth(line - 1).unwrap_or("");
        let table = self.src.lines().take(line).filter_map(|l| {
            let t = l.trim();
            (t.starts_with('[') && !t.contains('=')).then(|| t.to_string())
        });
        let table = table.last();
        let key = text
            .split_once('=')
            .map(|(k, _)| k.trim())
            .filter(|k| !k.is_empty() && !k.starts_with('['));
        let place = match (table, key) {
            (Some(t), Some(k)) => format!("{t} {k}: "),
            (None, Some(k)) => format!("{k}: "),
            (Some(t), None) => format!("{t}: "),
            (None, None) => String::new(),
        };
        Place::at(self.file, line as u32, col as u32)
            .error(None, format!("{place}{msg}"))
            .caused_by(e.clone())
    }

    fn num(
        &self,
        v: &S<f64>,
        key: &str,
        default: f32,
        ok: impl Fn(f64) -> bool,
        expected: &str,
    ) -> Result<f32> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if !x.is_finite() || !ok(x) {
            return Err(self.err(v.span(), key, format!("expected {expected}, found {x}")));
        }
        Ok(x as f32)
    }

    /// A number in one of the ranges of `limits.rs`.
    fn ranged(&self, v: &S<f64>, key: &str, default: f32, limit: limits::Limit) -> Result<f32> {
        self.num(v, key, default, |x| limit.contains(x), limit.expected)
    }

    pub(super) fn int(&self, v: &S<i64>, key: &str, default: u32, lo: i64, hi: i64) -> Result<u32> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if !(lo..=hi).contains(&x) {
            return Err(self.err(
                v.span(),
                key,
                format!("expected an integer in {lo}..={hi}, found {x}"),
            ));
        }
        Ok(x as u32)
    }

    fn color(&self, v: &S<Vec<f64>>, key: &str, default: Color) -> Result<Color> {
        let Some(v) = v else { return Ok(default) };
        let c = v.get_ref();
        let bad = |what: String| {
            self.err(
                v.span(),
                key,
                format!("expected a color [r, g, b] or [r, g, b, a] with each in 0..=1, {what}"),
            )
        };
        if c.len() != 3 && c.len() != 4 {
            return Err(bad(format!("found {} numbers", c.len())));
        }
        if let Some(x) = c.iter().find(|x| !limits::COLOR.contains(**x)) {
            return Err(bad(format!("found {x}")));
        }
        Ok([
            c[0] as f32,
            c[1] as f32,
            c[2] as f32,
            c.get(3).copied().unwrap_or(1.0) as f32,
        ])
    }

    fn vec3(&self, v: &S<Vec<f64>>, key: &str, default: Vec3) -> Result<Vec3> {
        let Some(v) = v else { return Ok(default) };
        self.vec3_of(v.get_ref(), v.span(), key)
    }

    fn vec3_of(&self, c: &[f64], span: Range<usize>, key: &str) -> Result<Vec3> {
        if c.len() != 3 {
            return Err(self.err(
                span,
                key,
                format!("expected 3 numbers [x, y, z], found {}", c.len()),
            ));
        }
        if let Some(x) = c.iter().find(|x| !x.is_finite() || x.abs() > 1e30) {
            return Err(self.err(span, key, format!("expected finite numbers, found {x}")));
        }
        Ok(Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
    }

    fn image(&self, f: &FileImage) -> Result<ImageDesc> {
        let d = ImageDesc::default();
        Ok(ImageDesc {
            width: self.int(&f.width, "image.width", d.width, 1, MAX_IMAGE_SIDE)?,
            height: self.int(&f.height, "image.height", d.height, 1, MAX_IMAGE_SIDE)?,
            background: self.color(&f.background, "image.background", d.background)?,
        })
    }

    /// Perspective (`fov_y`, the default) or orthographic (`ortho_height`), not both.
    fn projection(&self, f: &FileCamera, default: Projection) -> Result<Projection> {
        Ok(match (&f.fov_y, &f.ortho_height) {
            (Some(_), Some(o)) => {
                return Err(self.err(
                    o.span(),
                    "camera.ortho_height",
                    "give either fov_y (perspective) or ortho_height (orthographic), not both",
                ));
            }
            (_, Some(_)) => Projection::Orthographic {
                height: self.ranged(
                    &f.ortho_height,
                    "camera.ortho_height",
                    0.0,
                    limits::ORTHO_HEIGHT,
                )?,
            },
            (fov, None) => {
                let Projection::Perspective { fov_y } = default else {
                    unreachable!()
                };
                Projection::Perspective {
                    fov_y: self.ranged(fov, "camera.fov_y", fov_y, limits::FOV_Y)?,
                }
            }
        })
    }

    fn camera(&self, f: &FileCamera) -> Result<Camera> {
        let d = Camera::default();
        let eye = self.vec3(&f.eye, "camera.eye", d.eye)?;
        let target = self.vec3(&f.target, "camera.target", d.target)?;
        let up = self.vec3(&f.up, "camera.up", d.up)?;
        let whole = |v: &S<Vec<f64>>| v.as_ref().map_or(0..0, |v| v.span());
        if (eye - target).length() < 1e-6 {
            return Err(self.err(
                whole(&f.target),
                "camera.target",
                "must differ from camera.eye",
            ));
        }
        if up.cross(target - eye).length() < 1e-6 * up.length() * (target - eye).length()
            || up == Vec3::ZERO
        {
            return Err(self.err(
                whole(&f.up),
                "camera.up",
                "must be non-zero and not parallel to the view direction",
            ));
        }
        let projection = self.projection(f, d.projection)?;
        let perspective = matches!(projection, Projection::Perspective { .. });
        let near = self.num(
            &f.near,
            "camera.near",
            d.near,
            |x| (!perspective || x > 0.0) && x.abs() < 1e30,
            if perspective {
                "a positive number"
            } else {
                "a number"
            },
        )?;
        let far = self.num(&f.far, "camera.far", d.far, |x| x.abs() < 1e30, "a number")?;
        if far <= near {
            let span = f
                .far
                .as_ref()
                .or(f.near.as_ref())
                .map_or(0..0, |v| v.span());
            return Err(self.err(
                span,
                "camera.far",
                format!("must be greater than camera.near ({near}), found {far}"),
            ));
        }
        Ok(Camera {
            eye,
            target,
            up,
            projection,
            near,
            far,
        })
    }

    fn lighting(&self, f: &FileLighting) -> Result<Lighting> {
        let d = Lighting::default();
        let shading = match &f.shading {
            None => d.shading,
            Some(s) => Shading::parse(s.get_ref()).ok_or_else(|| {
                self.err(
                    s.span(),
                    "lighting.shading",
                    format!(
                        "expected one of flat, gouraud, phong, unlit, found \"{}\"",
                        s.get_ref()
                    ),
                )
            })?,
        };
        let interpolation = match &f.interpolation {
            None => d.interpolation,
            Some(s) => Interpolation::parse(s.get_ref()).ok_or_else(|| {
                self.err(
                    s.span(),
                    "lighting.interpolation",
                    format!("expected perspective or screen, found \"{}\"", s.get_ref()),
                )
            })?,
        };
        Ok(Lighting {
            shading,
            interpolation,
            global_ambient: self.color(
                &f.global_ambient,
                "lighting.global_ambient",
                d.global_ambient,
            )?,
            local_viewer: f
                .local_viewer
                .as_ref()
                .map_or(d.local_viewer, |v| *v.get_ref()),
            two_sided: f.two_sided.as_ref().map_or(d.two_sided, |v| *v.get_ref()),
            term: d.term,
        })
    }

    fn material(&self, f: &FileMaterial, key: &str) -> Result<Material> {
        let d = Material::default();
        Ok(Material {
            ambient: self.color(&f.ambient, &format!("{key}.ambient"), d.ambient)?,
            diffuse: self.color(&f.diffuse, &format!("{key}.diffuse"), d.diffuse)?,
            specular: self.color(&f.specular, &format!("{key}.specular"), d.specular)?,
            emission: self.color(&f.emission, &format!("{key}.emission"), d.emission)?,
            shininess: self.ranged(
                &f.shininess,
                &format!("{key}.shininess"),
                d.shininess,
                limits::SHININESS,
            )?,
        })
    }
}

#[cfg(test)]
mod suggestion_tests {
    #[test]
    fn a_misspelled_key_gets_the_nearest_valid_one() {
        let m = "unknown field `cuttoff`, expected one of `type`, `cutoff`, `exponent`";
        assert_eq!(
            super::with_suggestion(m),
            format!("{m}; did you mean `cutoff`?")
        );
        let far = "unknown field `zzz`, expected one of `type`, `cutoff`";
        assert_eq!(super::with_suggestion(far), far, "nothing near: no guess");
        assert_eq!(super::edit_distance("widht", "width"), 2);
        assert_eq!(super::edit_distance("", "ab"), 2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scene> {
        parse_str(text, "t.toml", PathBuf::from("."))
    }

    #[test]
    fn a_toml_error_is_placed_in_fields_and_keeps_toml_s_error_as_its_cause() {
        use std::error::Error as _;
        let e = parse("[image]\nwidth = \"wide\"\n").unwrap_err();
        let Error::Input {
            file, line, column, ..
        } = &e
        else {
            panic!("{e:?}")
        };
        assert_eq!(
            (file.as_deref(), *line, *column),
            (Some("t.toml"), Some(2), Some(9))
        );
        assert!(
            e.to_string().starts_with("t.toml:2:9: [image] width: "),
            "{e}"
        );
        let cause = e.source().expect("toml's error");
        // TOML's own words (serde's Rust type names, which the message rewrites), kept whole.
        assert!(cause.to_string().contains("\"wide\""), "{cause}");
    }

    fn err(text: &str) -> String {
        match parse(text) {
            Err(e @ Error::Input { .. }) => e.to_string(),
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn empty_file_is_all_defaults() {
        let s = parse("").unwrap();
        assert_eq!(s.image, ImageDesc::default());
        assert_eq!(s.camera, Camera::default());
        assert_eq!(s.lighting, Lighting::default());
        assert!(s.lights.is_empty() && s.objects.is_empty());
    }

    #[test]
    fn errors_name_file_line_and_key() {
        assert_eq!(
            err("[image]\nwidth = 0\n"),
            "t.toml:2:9: image.width: expected an integer in 1..=32768, found 0"
        );
        assert_eq!(
            err("[material.m]\nshininess = -1.0\n"),
            "t.toml:2:13: material.m.shininess: expected a number in 0..=128, found -1"
        );
        assert!(
            err("[image]\nwidht = 3\n")
                .starts_with("t.toml:2:1: [image] widht: unknown field `widht`")
        );
        assert!(
            err("[lighting]\nshading = 3\n")
                .starts_with("t.toml:2:11: [lighting] shading: invalid type: integer `3`")
        );
        assert!(
            err("[material.m]\ndiffuse = [nan, 0, 0]\n")
                .contains("material.m.diffuse: expected a color")
        );
        assert!(
            err("[[light]]\ntype = \"point\"\ncutoff = 3\n")
                .contains("light[0].cutoff: applies to spot lights only")
        );
        assert!(
            err("[[object]]\nmesh = { sphere = { stacks = 1000000000 } }\n")
                .contains("expected an integer in 2..=65536")
        );
        assert!(
            err("[[object]]\nmesh = { cube = {} }\nmaterial = \"x\"\n")
                .contains("t.toml:3:12: object[0].material: no material named `x`")
        );
        assert!(err("x = [\n").starts_with("t.toml:1:"));
    }

    #[test]
    fn seventeen_lights_is_an_error_naming_the_limit() {
        let text = "[[light]]\n".repeat(17);
        assert_eq!(
            err(&text),
            "t.toml:17:1: light: too many lights: at most 16 are supported, this is light 17"
        );
        assert_eq!(parse(&"[[light]]\n".repeat(16)).unwrap().lights.len(), 16);
    }

    #[test]
    fn three_numbers_mean_opaque() {
        let s = parse("[image]\nbackground = [0.5, 0.25, 1]\n").unwrap();
        assert_eq!(s.image.background, [0.5, 0.25, 1.0, 1.0]);
    }

    #[test]
    fn the_default_scene_parses() {
        let s = Scene::builtin_default();
        assert!(!s.objects.is_empty() && !s.lights.is_empty());
    }
}
