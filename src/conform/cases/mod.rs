//! The conformance suite, generated from the tables below: each group is a loop over a few
//! parameters, and each case is a complete scene file (print one with `litmus conform --show`),
//! a compare method, and what it needs of the device. What a case is (`Case`, a user suite's
//! `UserCase`, the runner's `SelfTest`) is defined here for every source of cases.

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::Method;
use crate::error::{Error, Result};
use crate::files::{self, Confine, Kind};
use crate::scene::expect::Expect;
use crate::scene::{
    Camera, Color, ImageDesc, Interpolation, Light, LightKind, Lighting, Material, MeshSource,
    Object, Projection, Scene, Shading,
};

mod lighting;
mod raster;
use lighting::lighting_cases;
use raster::raster_cases;

/// A case that tests the runner itself: what it makes the worker do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SelfTest {
    /// Compares against the reference of a different scene: fails on every device.
    Fail,
    /// The worker aborts in the middle of the case.
    Crash,
    /// The worker hangs; the case's own 1 s deadline stops it.
    Sleep,
    /// Fails the first time it runs in an output directory, passes when rerun.
    Flaky,
}

/// What a user case adds to a built-in one.
#[derive(Clone, Debug)]
pub struct UserCase {
    /// The scene file: messages name it, meshes are found beside it.
    pub file: PathBuf,
    /// The suite's folder, which every file the case names must resolve inside.
    pub(crate) suite: Confine,
    /// What the case's `[expect]` table asks for (a reference image, a tolerance, features).
    pub expect: Expect,
    /// The file's text, as `conform --show` and the dEQP log quote it.
    pub text: String,
}

/// Read a case's scene file (no linter warnings: the suite's loading gave them).
pub(crate) fn read_scene(file: &Path, suite: &Confine) -> Result<Scene> {
    Ok(read_case_file(file, suite)?.1)
}

/// A case file's text and the scene it holds, which may name files inside the suite only.
pub(super) fn read_case_file(file: &Path, suite: &Confine) -> Result<(String, Scene)> {
    let shown = file.display().to_string();
    let text = files::read_named(file, Kind::Scene, Some(suite))?;
    let text = String::from_utf8(text).map_err(|_| {
        Error::input(format!(
            "{shown}: not UTF-8 text: expected a TOML scene file"
        ))
    })?;
    let dir = match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut scene = crate::scene::format::parse_str(&text, &shown, dir)?;
    scene.confine = Some(suite.clone());
    Ok((text, scene))
}

/// One conformance case: a scene, what it needs, and how its image is judged.
#[derive(Clone, Debug)]
pub struct Case {
    /// Hierarchical, dot-separated, e.g. `litmus.lighting.spot.cutoff_30.gouraud`.
    pub name: String,
    /// The scene: for a built-in case, as the tables below build it (written as a scene file by
    /// scene/write.rs and read back by the worker, as a user's file is); for a user's case, as
    /// its file reads.
    pub scene: Scene,
    /// Files the scene refers to (OBJ, MTL), written next to it: (file name, contents).
    pub files: Vec<(&'static str, String)>,
    /// How the image is judged (against the model, a term probe, a reference, a self-test).
    pub method: Method,
    /// The largest image side the case needs (checked against maxImageDimension2D: Skip).
    pub(crate) needs_image_side: u32,
    pub(crate) selftest: Option<SelfTest>,
    /// A deadline of the case's own, when shorter than `--timeout`: only the self-test hang has
    /// one, so the runner's timeout is tested without a short limit on real cases.
    pub timeout: Option<std::time::Duration>,
    /// A user suite's case (conform --suite): its scene file and what its `[expect]` says.
    pub user: Option<UserCase>,
    /// A probe of another case (`litmus grade`): that case's scene with its inputs changed.
    pub(crate) probe: Option<super::probe::Probe>,
}

const MODES: [Shading; 3] = [Shading::Flat, Shading::Gouraud, Shading::Phong];

/// RGB as the scene's RGBA (alpha 1, the reader's default).
fn rgb(r: f32, g: f32, b: f32) -> Color {
    [r, g, b, 1.0]
}

fn gray(v: f32) -> Color {
    rgb(v, v, v)
}

/// `x` to `places` decimals: the values the suite's tables have always had (they were once
/// written as text that way), so its images stay the same.
fn decimals(x: f32, places: usize) -> f32 {
    crate::scene::write::rounded(x as f64, places)
}

/// The image, camera and lighting most cases share, lit in `shading`.
fn base(shading: Shading) -> Scene {
    Scene {
        image: ImageDesc {
            width: 96,
            height: 72,
            background: rgb(0.05, 0.05, 0.1),
        },
        camera: Camera {
            eye: Vec3::new(0.0, 0.8, 4.5),
            target: Vec3::ZERO,
            ..Camera::default()
        },
        lighting: Lighting {
            shading,
            global_ambient: gray(0.15),
            ..Lighting::default()
        },
        // The built-in cases name their files relative to the folder they are written to.
        base_dir: std::path::PathBuf::new(),
        ..Scene::default()
    }
}

fn object(mesh: MeshSource, material: &str) -> Object {
    Object {
        material: Some(material.into()),
        ..Object::new(mesh)
    }
}

fn sphere() -> Object {
    object(
        MeshSource::Sphere {
            stacks: 16,
            slices: 32,
        },
        "m",
    )
}

/// The suite's usual material, `m`.
fn material() -> Material {
    Material {
        ambient: rgb(0.2, 0.15, 0.1),
        diffuse: rgb(0.7, 0.45, 0.3),
        specular: gray(0.8),
        shininess: 24.0,
        ..Material::default()
    }
}

fn light(kind: LightKind) -> Light {
    Light {
        kind,
        ..Light::default()
    }
}

fn key_light() -> Light {
    Light {
        direction: Vec3::new(-0.4, -0.5, -0.77),
        ..light(LightKind::Directional)
    }
}

fn case(name: String, scene: Scene, method: Method) -> Case {
    Case {
        name,
        scene,
        files: Vec::new(),
        method,
        needs_image_side: 0,
        selftest: None,
        timeout: None,
        user: None,
        probe: None,
    }
}

/// A lit case: the shared base in `shading`, changed by `with`, judged by threshold 2.
fn lit(name: String, shading: Shading, with: impl FnOnce(&mut Scene)) -> Case {
    let mut scene = base(shading);
    with(&mut scene);
    case(name, scene, Method::Threshold(2))
}

/// The usual scene of one light: material `m` on the sphere.
fn sphere_lit_by(scene: &mut Scene, light: Light) {
    scene.lights.push(light);
    scene.materials.push(("m".into(), material()));
    scene.objects.push(sphere());
}

/// A spot light, a point light and a directional light, by kind.
fn light_of(kind: LightKind) -> Light {
    match kind {
        LightKind::Directional => key_light(),
        LightKind::Point => Light {
            position: Vec3::new(1.5, 2.0, 2.5),
            attenuation: [1.0, 0.05, 0.01],
            ..light(LightKind::Point)
        },
        LightKind::Spot => Light {
            position: Vec3::new(0.5, 3.0, 3.0),
            direction: Vec3::new(-0.12, -0.7, -0.7),
            cutoff: 25.0,
            exponent: 8.0,
            ..light(LightKind::Spot)
        },
    }
}

const KINDS: [LightKind; 3] = [LightKind::Directional, LightKind::Point, LightKind::Spot];

fn shading_cases(out: &mut Vec<Case>) {
    let meshes = [
        (
            "sphere",
            MeshSource::Sphere {
                stacks: 10,
                slices: 20,
            },
            Vec3::ZERO,
            1.0,
        ),
        (
            "torus",
            MeshSource::Torus {
                rings: 24,
                sides: 12,
                minor_radius: 0.35,
            },
            Vec3::new(60.0, 0.0, 0.0),
            1.0,
        ),
        ("cube", MeshSource::Cube, Vec3::new(25.0, 35.0, 0.0), 0.8),
        (
            "plane",
            MeshSource::Plane { divisions: 5 },
            Vec3::new(60.0, 20.0, 0.0),
            1.3,
        ),
    ];
    for mode in Shading::ALL {
        for interp in [Interpolation::Perspective, Interpolation::Screen] {
            for (mesh, source, rotate, scale) in &meshes {
                out.push(lit(
                    format!("litmus.shading.{}.{}.{mesh}", mode.name(), interp.name()),
                    mode,
                    |s| {
                        s.lighting.interpolation = interp;
                        s.lights.push(light_of(LightKind::Point));
                        s.materials.push(("m".into(), material()));
                        s.objects.push(Object {
                            rotate: *rotate,
                            scale: Vec3::splat(*scale),
                            ..object(source.clone(), "m")
                        });
                    },
                ));
            }
        }
    }
}

const QUAD_OBJ: &str =
    "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl a\nf 1 2 3 4\n";

/// An object drawn with its OBJ file's own materials.
fn obj(file: &str) -> Object {
    Object::new(MeshSource::Obj(file.into()))
}

fn material_cases(out: &mut Vec<Case>) {
    let mtls = [
        ("ka", "newmtl a\nKa 0.6 0.3 0.1\nKd 0 0 0\n"),
        ("kd", "newmtl a\nKa 0 0 0\nKd 0.2 0.7 0.4\n"),
        (
            "ks_ns",
            "newmtl a\nKa 0 0 0\nKd 0.1 0.1 0.1\nKs 0.9 0.8 0.7\nNs 40\n",
        ),
        ("ke", "newmtl a\nKa 0 0 0\nKd 0 0 0\nKe 0.3 0.5 0.7\n"),
        ("d", "newmtl a\nKa 0.1 0.1 0.1\nKd 0.6 0.4 0.2\nd 0.5\n"),
    ];
    for (tag, mtl) in mtls {
        let mut c = lit(
            format!("litmus.material.mtl.{tag}.phong"),
            Shading::Phong,
            |s| {
                s.camera = Camera {
                    eye: Vec3::new(0.0, 0.0, 3.0),
                    ..Camera::default()
                };
                s.lights.push(Light {
                    position: Vec3::new(0.3, 0.4, 1.5),
                    ..light(LightKind::Point)
                });
                s.objects.push(obj("quad.obj"));
            },
        );
        c.files = vec![
            ("quad.obj", QUAD_OBJ.to_string()),
            ("m.mtl", mtl.to_string()),
        ];
        out.push(c);
    }
    // A pyramid without normals (smooth normals are computed), with normals, as quads, and
    // with two materials.
    let pyramid_v = "v 0 1 0\nv -1 -1 1\nv 1 -1 1\nv 1 -1 -1\nv -1 -1 -1\n";
    let objs = [
        ("smooth_normals", format!("{pyramid_v}f 1 2 3\nf 1 3 4\nf 1 4 5\nf 1 5 2\nf 2 5 4 3\n")),
        ("file_normals", format!("{pyramid_v}vn 0 0.45 0.9\nvn 0.9 0.45 0\nvn 0 0.45 -0.9\nvn -0.9 0.45 0\nf 1//1 2//1 3//1\nf 1//2 3//2 4//2\nf 1//3 4//3 5//3\nf 1//4 5//4 2//4\n")),
        ("quads", "v -1 -1 0\nv 0 -1 0\nv 1 -1 0\nv -1 0 0.3\nv 0 0 0.5\nv 1 0 0.3\nv -1 1 0\nv 0 1 0\nv 1 1 0\nf 1 2 5 4\nf 2 3 6 5\nf 4 5 8 7\nf 5 6 9 8\n".to_string()),
        ("two_materials", format!("mtllib m.mtl\n{pyramid_v}usemtl a\nf 1 2 3\nf 1 3 4\nusemtl b\nf 1 4 5\nf 1 5 2\n")),
    ];
    let mtl = "newmtl a\nKa 0.2 0.1 0.1\nKd 0.8 0.3 0.2\nKs 0.5 0.5 0.5\nNs 16\nnewmtl b\nKa 0.1 0.1 0.2\nKd 0.2 0.4 0.8\n";
    for (tag, shape) in objs {
        for mode in MODES {
            let mut c = lit(
                format!("litmus.material.obj.{tag}.{}", mode.name()),
                mode,
                |s| {
                    s.camera = Camera {
                        eye: Vec3::new(1.2, 1.5, 3.5),
                        ..Camera::default()
                    };
                    s.lights.push(key_light());
                    s.objects.push(Object {
                        rotate: Vec3::new(0.0, 20.0, 0.0),
                        ..obj("shape.obj")
                    });
                },
            );
            c.files = vec![("shape.obj", shape.clone()), ("m.mtl", mtl.to_string())];
            out.push(c);
        }
    }
}

/// A triangle in window coordinates.
type Tri = [(f32, f32); 3];

/// Triangles given in window coordinates (pixels, y down), drawn unlit through an orthographic
/// camera that maps world x, y onto the image. As an OBJ file, so it is an ordinary scene.
fn window_scene(width: u32, height: u32, tris: &[Tri], shading: Shading) -> (Scene, String) {
    let mut obj = String::new();
    for (i, t) in tris.iter().enumerate() {
        for (x, y) in t {
            obj += &format!("v {x} {y} 0\n");
        }
        obj += &format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    let (cx, cy) = (width as f32 / 2.0, height as f32 / 2.0);
    let scene = Scene {
        image: ImageDesc {
            width,
            height,
            background: rgb(0.05, 0.05, 0.1),
        },
        camera: Camera {
            eye: Vec3::new(cx, cy, -10.0),
            target: Vec3::new(cx, cy, 0.0),
            up: Vec3::new(0.0, -1.0, 0.0),
            projection: Projection::Orthographic {
                height: height as f32,
            },
            ..Camera::default()
        },
        lighting: Lighting {
            shading,
            two_sided: true,
            ..Lighting::default()
        },
        lights: vec![Light {
            direction: Vec3::new(0.0, 0.0, 1.0),
            ..Light::default()
        }],
        materials: vec![(
            "m".into(),
            Material {
                diffuse: rgb(0.9, 0.6, 0.3),
                ..Material::default()
            },
        )],
        objects: vec![object(MeshSource::Obj("tris.obj".into()), "m")],
        base_dir: std::path::PathBuf::new(),
        ..Scene::default()
    };
    (scene, obj)
}

fn window_case(name: String, w: u32, h: u32, tris: &[Tri], method: Method) -> Case {
    let (scene, obj) = window_scene(w, h, tris, Shading::Unlit);
    let mut c = case(name, scene, method);
    c.files = vec![("tris.obj", obj)];
    c.needs_image_side = w.max(h);
    c
}

/// An n x n grid over a square, two triangles per cell, interior vertices jittered.
fn grid(x0: f32, y0: f32, size: f32, n: usize, jitter: f32) -> Vec<Tri> {
    let mut seed = 0x9e37_79b9u32;
    let mut rnd = move || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
    };
    let mut pts = vec![vec![(0.0, 0.0); n + 1]; n + 1];
    for (i, row) in pts.iter_mut().enumerate() {
        for (j, p) in row.iter_mut().enumerate() {
            let interior = i > 0 && j > 0 && i < n && j < n;
            let (jx, jy) = if interior {
                (rnd() * jitter, rnd() * jitter)
            } else {
                (0.0, 0.0)
            };
            *p = (
                x0 + size * j as f32 / n as f32 + jx,
                y0 + size * i as f32 / n as f32 + jy,
            );
        }
    }
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (pts[i][j], pts[i][j + 1], pts[i + 1][j], pts[i + 1][j + 1]);
            tris.push([a, c, b]);
            tris.push([b, c, d]);
        }
    }
    tris
}

/// Known driver bugs, kept in the suite so a baseline records them and a fix shows as UnexpectedPass.
fn bug_cases(out: &mut Vec<Case>) {
    let file = "examples/bugs/lavapipe-noperspective-clip.toml";
    let text = include_str!("../../../examples/bugs/lavapipe-noperspective-clip.toml");
    let bug = crate::scene::format::parse_str(text, file, std::path::PathBuf::new())
        .expect("the shipped bug scene reads (every_case_is_a_valid_scene)");
    out.push(case(
        "litmus.bug.noperspective_clip.near".into(),
        bug.clone(),
        Method::Threshold(2),
    ));
    // The same bug where the clipped triangles reach the image's borders.
    let mut borders = bug;
    borders.camera.eye = Vec3::new(0.0, 2.0, 3.0);
    borders.camera.near = 0.1;
    out.push(case(
        "litmus.bug.noperspective_clip.borders".into(),
        borders,
        Method::Threshold(2),
    ));
}

impl Case {
    /// The probe `probe` of this case: its scene, judged against the model with the built-in
    /// cases' compare (a golden image is not what a probe is judged by).
    pub fn probed(&self, probe: &super::probe::Probe) -> Case {
        let mut user = self.user.clone();
        if let Some(u) = &mut user {
            u.expect.reference = None;
        }
        Case {
            name: probe.name(),
            method: crate::scene::expect::DEFAULT_MODEL_METHOD,
            selftest: None,
            timeout: None,
            user,
            probe: Some(probe.clone()),
            ..self.clone()
        }
    }

    /// The case's scene file: a user's as its file has it, a built-in case's as scene/write.rs
    /// writes the keys its table sets.
    pub fn text(&self) -> String {
        match &self.user {
            Some(u) => u.text.clone(),
            None => crate::scene::write::write(
                &self.scene,
                "",
                crate::scene::write::Keys::Changed,
                |p| p.display().to_string(),
            ),
        }
    }

    /// The case's scene, read as the worker renders it: a built-in case's file and its files
    /// written to `scratch` and read back, a user case's file from its own folder.
    pub(crate) fn load(&self, scratch: &std::path::Path) -> crate::error::Result<Scene> {
        use crate::error::Error;
        if let Some(u) = &self.user {
            return read_scene(&u.file, &u.suite);
        }
        let dir = scratch.join(&self.name);
        // A folder only for a case with files of its own (an OBJ mesh): a grade loads
        // hundreds of probes, and a folder made and removed for each was 7% of its time
        // (ext4's mkdir and rmdir).
        if !self.files.is_empty() {
            std::fs::create_dir_all(&dir)
                .map_err(|e| Error::runtime(format!("{}: {e}", dir.display())))?;
        }
        for (file, text) in &self.files {
            std::fs::write(dir.join(file), text)
                .map_err(|e| Error::runtime(format!("{}: {e}", dir.join(file).display())))?;
        }
        crate::scene::write::read_back(&self.scene, &self.name, dir)
    }
}

/// Every built-in case, sorted by name (the runner's self-test cases aside: selection::all).
pub(crate) fn builtin() -> Vec<Case> {
    let mut out = Vec::new();
    lighting_cases(&mut out);
    shading_cases(&mut out);
    material_cases(&mut out);
    raster_cases(&mut out);
    bug_cases(&mut out);
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// The case the runner's self-test cases take their scene and method from: an ordinary Phong
/// sphere case's.
pub(super) fn selftest_base() -> Case {
    lit(String::new(), Shading::Phong, |s| {
        sphere_lit_by(s, key_light())
    })
}
