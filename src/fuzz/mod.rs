//! `litmus fuzz`: scenes nobody wrote, judged as conformance cases, and each failure reduced to a
//! small suite case. A scene is generated from (seed, case number) alone, so a finding names what
//! regenerates it; the generator aims at what breaks rasterizers and lighting code (geometry
//! through the near plane, slivers, huge and tiny triangles, extreme image sizes, spot cutoffs
//! near their ends, shininess 0 and 128, many lights). Batches of generated scenes are judged on
//! conformance workers that live for the whole run (conform/pool.rs: a crash or a hang costs one
//! case and a fresh worker; the generic pipelines compiled once a worker), and a failing scene
//! is shrunk (objects, lights, image size, then numbers rounded) while it still fails the same
//! way, each try a request to the same workers; each finding is written as a bundle (bundle/).
//! docs/conformance.md, "Fuzzing".
//!
//! ```no_run
//! use litmus::fuzz::{FuzzOptions, fuzz};
//!
//! let mut opts = FuzzOptions::new("fuzz-out"); // `litmus fuzz --out fuzz-out`
//! opts.cases = Some(64);
//! let report = fuzz(&opts)?;
//! for f in &report.findings {
//!     println!("{} (met {} times): {}", f.signature, f.count, f.file);
//! }
//! # Ok::<(), litmus::Error>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::conform::pool::{Pool, PoolOptions, Request};
use crate::conform::report::Row;
use crate::conform::status::Status;
use crate::error::{Error, Result};
use crate::judge::Judge;
use crate::scene::expect::{Expect, Method};
use crate::scene::write::{self, Keys, rounded};
use crate::scene::{
    Camera, Color, ImageDesc, Interpolation, Light, LightKind, Lighting, Material, MeshSource,
    Object, Projection, Scene, Shading,
};
use glam::Vec3;

mod report;
pub use report::merge;

/// SplitMix64: tiny, fast and the same everywhere, so a seed means one scene on any machine.
struct Rng(u64);

impl Rng {
    fn new(seed: u64, case: u64) -> Rng {
        let mut r = Rng(seed ^ case.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        r.next();
        r
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len() as u64) as usize]
    }

    /// A value in [lo, hi], often one of its ends or a value just inside them: the corners.
    fn cornered(&mut self, lo: f64, hi: f64) -> f64 {
        match self.below(6) {
            0 => lo,
            1 => hi,
            2 => lo + (hi - lo) * 1e-3,
            3 => hi - (hi - lo) * 1e-3,
            _ => self.range(lo, hi),
        }
    }
}

/// A generated scene: the scene's values (written as a file by scene/write.rs, so the runner
/// reads it as it reads any user's case) and the OBJ files its objects may name.
#[derive(Clone, Debug, PartialEq)]
pub struct Generated {
    /// The generated scene.
    pub scene: Scene,
    /// OBJ files the objects name: (file name, contents).
    pub files: Vec<(String, String)>,
    /// The most decimals a number of the scene has (the reducer takes them away one by one).
    pub(crate) digits: usize,
}

/// The generator's numbers have at most this many decimals: each is `rounded` to the places it
/// has always been spelled with, so a seed keeps its scenes.
const DIGITS: usize = 4;

fn v3(r: &mut Rng, scale: f64) -> Vec3 {
    let x = rounded(r.range(-scale, scale), 4);
    let y = rounded(r.range(-scale, scale), 4);
    let z = rounded(r.range(-scale, scale), 4);
    Vec3::new(x, y, z)
}

fn rgb(r: &mut Rng) -> Color {
    let red = rounded(r.cornered(0.0, 1.0), 3);
    let green = rounded(r.cornered(0.0, 1.0), 3);
    let blue = rounded(r.cornered(0.0, 1.0), 3);
    [red, green, blue, 1.0]
}

const BLACK: Color = [0.0, 0.0, 0.0, 1.0];

impl Generated {
    /// The scene for (`seed`, `case`).
    pub fn new(seed: u64, case: u64) -> Generated {
        let mut r = Rng::new(seed, case);
        let (width, height) = match r.below(8) {
            0 => (1 + r.below(4) as u32, 1 + r.below(4) as u32),
            1 => (1 + r.below(3) as u32, 64 + r.below(64) as u32),
            2 => (200 + r.below(120) as u32, 150 + r.below(90) as u32),
            _ => (16 + r.below(112) as u32, 16 + r.below(112) as u32),
        };
        let camera = Generated::camera(&mut r);
        let lighting = Generated::lighting(&mut r);
        let materials = 1 + r.below(3);
        let materials = (0..materials)
            .map(|m| (format!("m{m}"), Generated::material(&mut r)))
            .collect::<Vec<_>>();
        // Usually a few lights, now and then up to the limit of 16.
        let most = if r.chance(0.1) { 17 } else { 5 };
        let lights = (0..r.below(most))
            .map(|_| Generated::light(&mut r))
            .collect();
        let mut files = Vec::new();
        let objects = (0..1 + r.below(4))
            .map(|i| Generated::object(&mut r, i, materials.len() as u64, &mut files))
            .collect();
        let scene = Scene {
            image: ImageDesc {
                width,
                height,
                background: [0.05, 0.05, 0.1, 1.0],
            },
            camera,
            lighting,
            lights,
            materials,
            objects,
            // The OBJ files are written beside the scene, named as they are.
            base_dir: PathBuf::new(),
            ..Scene::default()
        };
        Generated {
            scene,
            files,
            digits: DIGITS,
        }
    }

    fn camera(r: &mut Rng) -> Camera {
        // Near the geometry often, so triangles cross the near plane (and w goes through 0).
        let distance = if r.chance(0.3) {
            r.range(0.3, 1.5)
        } else {
            r.range(2.0, 8.0)
        };
        let (theta, phi) = (r.range(0.0, std::f64::consts::TAU), r.range(-1.3, 1.3));
        let eye = Vec3::new(
            rounded(distance * phi.cos() * theta.sin(), 4),
            rounded(distance * phi.sin(), 4),
            rounded(distance * phi.cos() * theta.cos(), 4),
        );
        let near = if r.chance(0.2) {
            r.cornered(0.001, 0.1)
        } else {
            r.range(0.05, 1.0)
        };
        let far = near + r.range(2.0, 40.0);
        let projection = if r.chance(0.15) {
            Projection::Orthographic {
                height: rounded(r.range(0.5, 8.0), 3),
            }
        } else {
            Projection::Perspective {
                fov_y: rounded(r.cornered(5.0, 150.0), 3),
            }
        };
        Camera {
            eye,
            target: v3(r, 0.3),
            projection,
            near: rounded(near, 4),
            far: rounded(far, 4),
            ..Camera::default()
        }
    }

    fn lighting(r: &mut Rng) -> Lighting {
        let shading = *r.pick(&Shading::ALL);
        let interpolation = *r.pick(&[Interpolation::Perspective, Interpolation::Screen]);
        Lighting {
            shading,
            interpolation,
            global_ambient: rgb(r),
            local_viewer: r.chance(0.5),
            two_sided: r.chance(0.4),
            ..Lighting::default()
        }
    }

    fn material(r: &mut Rng) -> Material {
        let shininess = match r.below(4) {
            0 => 0.0,
            1 => 128.0,
            _ => r.range(0.0, 128.0),
        };
        if r.chance(0.1) {
            // Emission only: the lights must change nothing.
            return Material {
                ambient: BLACK,
                diffuse: BLACK,
                specular: BLACK,
                emission: rgb(r),
                ..Material::default()
            };
        }
        let ambient = rgb(r);
        let diffuse = rgb(r);
        let specular = rgb(r);
        let emission = if r.chance(0.2) { rgb(r) } else { BLACK };
        Material {
            ambient,
            diffuse,
            specular,
            emission,
            shininess: rounded(shininess, 3),
        }
    }

    fn light(r: &mut Rng) -> Light {
        let kind = *r.pick(&[LightKind::Directional, LightKind::Point, LightKind::Spot]);
        let mut light = Light {
            kind,
            ambient: rgb(r),
            diffuse: rgb(r),
            specular: rgb(r),
            ..Light::default()
        };
        if kind != LightKind::Point {
            let d = v3(r, 1.0);
            light.direction = if d == Vec3::ZERO { Vec3::NEG_Z } else { d };
        }
        if kind != LightKind::Directional {
            light.position = v3(r, 4.0);
            let k = |r: &mut Rng| {
                if r.chance(0.3) {
                    0.0
                } else {
                    r.cornered(0.0, 2.0)
                }
            };
            let (c, l, q) = (r.cornered(0.05, 2.0), k(r), k(r));
            light.attenuation = [rounded(c, 4), rounded(l, 4), rounded(q, 4)];
        }
        if kind == LightKind::Spot {
            light.cutoff = rounded(r.cornered(0.5, 90.0), 4);
            light.exponent = rounded(r.cornered(0.0, 128.0), 3);
        }
        light
    }

    fn object(r: &mut Rng, i: u64, materials: u64, files: &mut Vec<(String, String)>) -> Object {
        let mesh = match r.below(6) {
            0 => {
                let stacks = 2 + r.below(20) as u32;
                let slices = 3 + r.below(30) as u32;
                MeshSource::Sphere { stacks, slices }
            }
            1 => MeshSource::Cube,
            2 => {
                let rings = 3 + r.below(24) as u32;
                let sides = 3 + r.below(12) as u32;
                let minor_radius = rounded(r.range(0.05, 0.9), 3);
                MeshSource::Torus {
                    rings,
                    sides,
                    minor_radius,
                }
            }
            3 => MeshSource::Plane {
                divisions: 1 + r.below(8) as u32,
            },
            _ => {
                let name = format!("soup{i}.obj");
                files.push((name.clone(), Generated::soup(r)));
                MeshSource::Obj(name.into())
            }
        };
        let scale = if r.chance(0.1) {
            r.range(5.0, 60.0)
        } else {
            r.range(0.2, 1.5)
        };
        let material = format!("m{}", r.below(materials));
        let translate = v3(r, 1.5);
        let rotate = v3(r, 180.0);
        Object {
            material: Some(material),
            translate,
            rotate,
            scale: Vec3::splat(rounded(scale, 4)),
            ..Object::new(mesh)
        }
    }

    /// A random triangle soup: slivers, shared edges and degenerate triangles among others.
    fn soup(r: &mut Rng) -> String {
        let mut v = Vec::new();
        let mut f = Vec::new();
        for _ in 0..1 + r.below(12) {
            let base = v.len();
            let a = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
            let b = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
            let c = match r.below(4) {
                // A sliver: c close to the line through a and b.
                0 => [
                    (a[0] + b[0]) / 2.0 + r.range(-1e-3, 1e-3),
                    (a[1] + b[1]) / 2.0 + r.range(-1e-3, 1e-3),
                    (a[2] + b[2]) / 2.0,
                ],
                // Degenerate: c on a.
                1 => a,
                _ => [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)],
            };
            v.extend([a, b, c]);
            f.push([base + 1, base + 2, base + 3]);
            if r.chance(0.3) {
                // A neighbour sharing the edge b-c.
                let d = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
                v.push(d);
                f.push([base + 3, base + 2, v.len()]);
            }
        }
        let mut s = String::new();
        for p in &v {
            s += &format!("v {:.5} {:.5} {:.5}\n", p[0], p[1], p[2]);
        }
        for t in &f {
            s += &format!("f {} {} {}\n", t[0], t[1], t[2]);
        }
        s
    }

    /// The scene file, `header`'s lines as comments above it.
    pub fn to_toml(&self, header: &str) -> String {
        write::write(&self.scene, header, Keys::Changed, |p| {
            p.display().to_string()
        })
    }

    /// Write the scene (`header` above it) and the OBJ files its objects still name into `dir`
    /// as `name.toml`.
    fn write(&self, dir: &Path, name: &str, header: &str) -> Result<()> {
        let fail = |p: &Path, e: std::io::Error| Error::runtime(format!("{}: {e}", p.display()));
        std::fs::create_dir_all(dir).map_err(|e| fail(dir, e))?;
        for (file, body) in &self.files {
            let named =
                self.scene.objects.iter().any(
                    |o| matches!(&o.mesh, MeshSource::Obj(p) if p.as_os_str() == file.as_str()),
                );
            if named {
                std::fs::write(dir.join(file), body).map_err(|e| fail(&dir.join(file), e))?;
            }
        }
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, self.to_toml(header)).map_err(|e| fail(&path, e))
    }

    /// The scene `write` wrote into `dir` as `case.toml`, read as a file is (its OBJ soups
    /// beside it), without the linter's warnings (a generated scene may have no lights).
    fn read_back(dir: &Path) -> Result<Scene> {
        let path = dir.join("case.toml");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Error::runtime(format!("{}: {e}", path.display())))?;
        crate::scene::format::parse_str(&text, "case.toml", dir.to_path_buf())
    }

    /// The scene lit by every term, wherever the case's own colors leave one dark: each
    /// material's black emission, ambient, diffuse or specular given a gray, a black global
    /// ambient one too, and white point lights at the eye and behind the target besides the
    /// case's own (diffuse and specular then vary over every surface the eye sees, front or
    /// back: a constant color shows no error of interpolation). Alphas stay, so coverage does.
    fn lit_by_every_term(&self) -> Generated {
        let mut g = self.clone();
        let s = &mut g.scene;
        let fill = |c: &mut Color, v: f32| {
            if c[..3].iter().all(|&x| x == 0.0) {
                c[..3].fill(v);
            }
        };
        for (_, m) in &mut s.materials {
            fill(&mut m.emission, 0.1);
            fill(&mut m.ambient, 0.3);
            fill(&mut m.diffuse, 0.6);
            fill(&mut m.specular, 0.5);
            if m.shininess == 0.0 {
                m.shininess = 16.0;
            }
        }
        fill(&mut s.lighting.global_ambient, 0.2);
        // A light at the eye lights the front faces it sees, one behind the target (as far
        // from it) the back faces (two-sided lighting or not).
        let (eye, target) = (s.camera.eye, s.camera.target);
        for position in [eye, target + (target - eye)] {
            if s.lights.len() < crate::shader_interface::MAX_LIGHTS {
                s.lights.push(Light {
                    kind: LightKind::Point,
                    position,
                    ambient: [0.1, 0.1, 0.1, 1.0],
                    ..Light::default()
                });
            }
        }
        for l in &mut s.lights {
            fill(&mut l.diffuse, 0.8);
            fill(&mut l.specular, 0.8);
        }
        g
    }

    /// Whether the model's image of the term `term` (`depth`, `emissive`, ...) lights some
    /// pixel: a covered pixel with a channel above two levels (for depth: one drawn at all).
    /// A term that is not one (`none`) shows where the full image does.
    fn shows(&self, term: &str) -> bool {
        let Ok(mut p) = self.prepared() else {
            return true;
        };
        let term = crate::scene::Term::ALL
            .into_iter()
            .find(|t| t.name() == term)
            .unwrap_or(crate::scene::Term::Full);
        p.scene.lighting.term = term;
        let (img, depth, _) = crate::cpu::render_with_rules(&p, crate::cpu::RasterRules::LAVAPIPE);
        // Covered: drawn in front of the cleared depth.
        img.pixels.chunks_exact(4).zip(&depth).any(|(px, &z)| {
            z < 1.0 && (term == crate::scene::Term::Depth || px[..3].iter().any(|&c| c > 2))
        })
    }

    /// The scene prepared as a worker prepares it (its OBJ soups written and read back).
    fn prepared(&self) -> Result<crate::scene::Prepared> {
        let s = crate::files::Scratch::new("fuzz-prepare")?;
        self.write(s.path(), "case", "")?;
        crate::scene::prepare(&Generated::read_back(s.path())?)
    }

    /// How big the case is, as findings are compared to keep the smallest: its triangles, then
    /// its pixels.
    fn size(&self) -> [u64; 2] {
        let triangles = self
            .prepared()
            .map_or(u64::MAX, |p| p.triangle_count() as u64);
        let image = &self.scene.image;
        [triangles, image.width as u64 * image.height as u64]
    }

    /// The scene with each factor a failure may need changed, one at a time: the factor, and
    /// the scene without it (`Factor`); and the factors it has that cannot be taken away,
    /// kept (clipping no view from further back takes away).
    fn without_factors(&self) -> (Vec<(Factor, Generated)>, Vec<Factor>) {
        let s = &self.scene;
        let mut out = Vec::new();
        let mut kept = Vec::new();
        let with = |change: &dyn Fn(&mut Scene)| {
            let mut g = self.clone();
            change(&mut g.scene);
            g
        };
        let l = &s.lighting;
        // Shading: the nearest other mode (the interpolation kept where both have one).
        let (other, interpolation) = match l.shading {
            Shading::Phong => (Shading::Gouraud, l.interpolation),
            Shading::Gouraud => (Shading::Phong, l.interpolation),
            Shading::Flat | Shading::Unlit => (Shading::Gouraud, Interpolation::Perspective),
        };
        out.push((
            Factor::Shading(l.shading.name()),
            with(&|s| {
                s.lighting.shading = other;
                s.lighting.interpolation = interpolation;
            }),
        ));
        if matches!(l.shading, Shading::Gouraud | Shading::Phong) {
            let flipped = match l.interpolation {
                Interpolation::Perspective => Interpolation::Screen,
                Interpolation::Screen => Interpolation::Perspective,
            };
            out.push((
                Factor::Interpolation(l.interpolation.name()),
                with(&|s| s.lighting.interpolation = flipped),
            ));
        }
        if let Ok(p) = self.prepared() {
            let clipped = match clipping(&p) {
                "through the near plane" => Some("clip_near"),
                "clipped at the view volume's sides or far plane" => Some("clip_sides"),
                _ => None,
            };
            if let Some(name) = clipped {
                match self.unclipped() {
                    Some(g) => out.push((Factor::Clipping(name), g)),
                    // (The eye inside a huge object.) Not shown to be unneeded: kept.
                    None => {
                        log::debug!("factors: {name}: no view from further back unclips it");
                        kept.push(Factor::Clipping(name));
                    }
                }
            }
        }
        let mut kinds: Vec<LightKind> = s.lights.iter().map(|l| l.kind).collect();
        kinds.sort_by_key(|k| k.name());
        kinds.dedup();
        for kind in kinds {
            let other = match kind {
                LightKind::Spot => LightKind::Point,
                LightKind::Point => LightKind::Directional,
                LightKind::Directional => LightKind::Point,
            };
            let target = s.camera.target;
            out.push((
                Factor::Light(kind.name()),
                with(&|s| {
                    for l in &mut s.lights {
                        if l.kind == kind {
                            *l = light_as(l, other, target);
                        }
                    }
                }),
            ));
        }
        if l.two_sided {
            out.push((Factor::TwoSided, with(&|s| s.lighting.two_sided = false)));
        }
        (out, kept)
    }

    /// The scene seen from far enough back (the eye moved away from the target, an
    /// orthographic view widened, the far plane pushed out as much, the image as much larger)
    /// that no triangle is clipped; None if no distance whose image fits MAX_UNCLIPPED_SIDE
    /// does it.
    fn unclipped(&self) -> Option<Generated> {
        for k in [2u32, 4, 8, 16, 64, 256, 1024] {
            let mut g = self.clone();
            let c = &mut g.scene.camera;
            let f = k as f32;
            c.eye = c.target + (c.eye - c.target) * f;
            c.far *= 4.0 * f;
            if let Projection::Orthographic { height } = &mut c.projection {
                *height *= f;
            }
            // The image as much larger, so the geometry covers about the pixels it did: a
            // change that shrank it to a few pixels would hide any failure.
            let image = &mut g.scene.image;
            let (w, h) = (
                image.width.saturating_mul(k),
                image.height.saturating_mul(k),
            );
            if w.max(h) > MAX_UNCLIPPED_SIDE {
                return None;
            }
            (image.width, image.height) = (w, h);
            if g.prepared()
                .is_ok_and(|p| clipping(&p) == "inside the view volume")
            {
                return Some(g);
            }
        }
        None
    }

    /// Smaller scenes to try, the biggest cut first: an object, a light, a material no object
    /// names, half the image, then every number with one decimal fewer.
    fn shrinks(&self) -> Vec<Generated> {
        let s = &self.scene;
        let mut out = Vec::new();
        let with = |change: &dyn Fn(&mut Scene)| {
            let mut g = self.clone();
            change(&mut g.scene);
            g
        };
        if s.objects.len() > 1 {
            for i in 0..s.objects.len() {
                out.push(with(&|s| {
                    s.objects.remove(i);
                }));
            }
        }
        for i in 0..s.lights.len() {
            out.push(with(&|s| {
                s.lights.remove(i);
            }));
        }
        for (i, (name, _)) in s.materials.iter().enumerate() {
            if !s.objects.iter().any(|o| o.material.as_ref() == Some(name)) {
                out.push(with(&|s| {
                    s.materials.remove(i);
                }));
            }
        }
        if s.image.width > 4 || s.image.height > 4 {
            out.push(with(&|s| {
                s.image.width = (s.image.width / 2).max(1);
                s.image.height = (s.image.height / 2).max(1);
            }));
        }
        if self.digits > 1 {
            let mut g = self.clone();
            g.digits -= 1;
            round_numbers(&mut g.scene, g.digits);
            if g.scene != self.scene {
                out.push(g);
            }
        }
        out
    }
}

/// Every number of the scene's tables (not the image size or the mesh counts) to `places`
/// decimals.
fn round_numbers(s: &mut Scene, places: usize) {
    let round = |x: &mut f32| *x = rounded(*x as f64, places);
    let vec = |v: &mut Vec3| {
        for x in v.as_mut() {
            round(x)
        }
    };
    let color = |c: &mut Color| c.iter_mut().for_each(round);
    let c = &mut s.camera;
    vec(&mut c.eye);
    vec(&mut c.target);
    vec(&mut c.up);
    match &mut c.projection {
        Projection::Perspective { fov_y } => round(fov_y),
        Projection::Orthographic { height } => round(height),
    }
    round(&mut c.near);
    round(&mut c.far);
    color(&mut s.lighting.global_ambient);
    for l in &mut s.lights {
        vec(&mut l.direction);
        vec(&mut l.position);
        color(&mut l.ambient);
        color(&mut l.diffuse);
        color(&mut l.specular);
        l.attenuation.iter_mut().for_each(round);
        round(&mut l.cutoff);
        round(&mut l.exponent);
    }
    for (_, m) in &mut s.materials {
        color(&mut m.ambient);
        color(&mut m.diffuse);
        color(&mut m.specular);
        color(&mut m.emission);
        round(&mut m.shininess);
    }
    for o in &mut s.objects {
        vec(&mut o.translate);
        vec(&mut o.rotate);
        vec(&mut o.scale);
        if let MeshSource::Torus { minor_radius, .. } = &mut o.mesh {
            round(minor_radius);
        }
    }
}

/// Write finding `f`'s reduced scene into `dir` as a bundle (bundle/): a suite case with the
/// compare that fails, its images from a last run of it, the worst pixel explained, a RenderDoc
/// capture, the devices and a README with the commands.
fn write_finding(
    o: &FuzzOptions,
    g: &Generated,
    f: &Finding,
    device: &str,
    dir: &Path,
) -> Result<()> {
    let mut case = g.clone();
    case.scene.expect = Some(Expect {
        method: Some(Method::Threshold(2)),
        ..Expect::default()
    });
    // The scene read back from a file, its OBJ soups beside it, as the bundle copies them.
    let scratch = crate::files::Scratch::new("fuzz-finding")?;
    case.write(scratch.path(), "case", "")?;
    let scene = Generated::read_back(scratch.path())?;
    let desc = crate::bundle::BundleDesc {
        dir,
        title: format!(
            "litmus fuzz finding {}: {} on {device}",
            f.signature, f.metric
        ),
        about: vec![
            format!("the reduced case: {}", f.traits),
            format!(
                "it needs: {} (each changed alone, the case passes; the signature names them)",
                describe_factors(&f.factors)
            ),
            format!(
                "case {} of seed {}, reduced: the smallest case of its signature (findings.json counts how often it was met)",
                f.case, f.seed
            ),
            format!(
                "regenerate the original: litmus fuzz --seed {} --cases {} (the last case)",
                f.seed,
                f.case + 1
            ),
        ],
        scene: &scene,
        judge: o.judge,
        program: o.program.clone(),
        gpu: o.gpu.clone(),
        reference_device: o.reference_device.clone(),
        diagnose_terms: true,
        timeout: TIMEOUT,
    };
    crate::bundle::make(&desc)?;
    Ok(())
}

/// How a case failed, coarsely: what the reducer keeps and what names a finding.
fn kind(row: &Row) -> String {
    let m = &row.metric;
    match row.status {
        Status::Crash => "crash".into(),
        Status::Timeout => "timeout".into(),
        _ if m.starts_with("validation") => "validation".into(),
        _ if m.contains("ERROR_DEVICE_LOST") => "device-lost".into(),
        _ if m.starts_with("error") => "error".into(),
        _ if m.contains("coverage_mismatches=") && !m.contains("coverage_mismatches=0 ") => {
            "coverage".into()
        }
        _ if m.contains("coverage mismatches elsewhere") => "spec-bounds".into(),
        _ => "color".into(),
    }
}

/// The bug a failure shows, as the reducer keeps it and a signature names it: its kind, and
/// for colors that differ, the first term whose image differs too, in the order depth,
/// emissive, ambient, diffuse, specular (the worker's `terms=`, `--diagnose-terms`):
/// `color:specular`, `color:depth`, `coverage`, `crash`. The first rather than all: two bugs in
/// one case (a wrong diffuse term and a missing highlight: `terms=diffuse+specular`) are the
/// bug that shows first, which that bug alone reproduces; one bug's other terms add nothing to
/// tell it apart. A coverage mismatch says what differs already (which pixels are drawn), and
/// which term images share it depends on the scene more than on the bug, so it is named alone.
fn bug(row: &Row) -> String {
    let k = kind(row);
    if k != "color" {
        return k;
    }
    let first = row
        .metric
        .split_whitespace()
        .find_map(|w| w.strip_prefix("terms="))
        .and_then(|t| t.split('+').next())
        .unwrap_or("unknown");
    format!("{k}:{first}")
}

/// The terms whose images fail too, as the worker said (`terms=`): none where it did not look.
fn failing_terms(row: &Row) -> Vec<&str> {
    row.metric
        .split_whitespace()
        .find_map(|w| w.strip_prefix("terms="))
        .map_or_else(Vec::new, |t| t.split('+').collect())
}

/// What a reduced case holds, for the driver developer: where its geometry is clipped (the near
/// plane, another plane of the view volume, or nowhere) and its lights' kinds.
fn traits(g: &Generated) -> String {
    let lights = {
        let mut kinds: Vec<&str> = g.scene.lights.iter().map(|l| l.kind.name()).collect();
        kinds.sort_unstable();
        kinds.dedup();
        match kinds.is_empty() {
            true => "no lights".to_string(),
            false => format!("{} lights", kinds.join("+")),
        }
    };
    let clipped = g.prepared().map_or("clipping unknown", |p| clipping(&p));
    format!("{clipped}, {lights}")
}

/// Where a prepared scene's triangles cross the view volume's planes: a triangle with some
/// corners outside a plane and some not is clipped by it (one wholly outside is dropped).
fn clipping(p: &crate::scene::Prepared) -> &'static str {
    use glam::Vec4;
    let (w, h) = (p.scene.image.width as f32, p.scene.image.height as f32);
    let camera = &p.scene.camera;
    let vp = camera.projection(w / h) * camera.view();
    let planes: [fn(Vec4) -> bool; 6] = [
        |v| v.z < 0.0,
        |v| v.z > v.w,
        |v| v.x < -v.w,
        |v| v.x > v.w,
        |v| v.y < -v.w,
        |v| v.y > v.w,
    ];
    let (mut near, mut other) = (false, false);
    for d in &p.draws {
        let mvp = vp * d.model;
        for t in &d.mesh.triangles {
            let c = t.map(|i| mvp * Vec3::from(d.mesh.vertices[i as usize].position).extend(1.0));
            for (i, outside) in planes.iter().enumerate() {
                let n = c.iter().filter(|v| outside(**v)).count();
                if n > 0 && n < 3 {
                    if i == 0 {
                        near = true;
                    } else {
                        other = true;
                    }
                }
            }
        }
    }
    match (near, other) {
        (true, _) => "through the near plane",
        (false, true) => "clipped at the view volume's sides or far plane",
        (false, false) => "inside the view volume",
    }
}

/// A factor of a reduced failure, as the signature names it when the failure needs it.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Factor {
    /// Its shading mode (`phong`): another mode draws it right.
    Shading(&'static str),
    /// Its interpolation (`screen`): the other one draws it right.
    Interpolation(&'static str),
    /// The one term whose image shows the failure (`specular`), of the terms the case lights.
    Term(&'static str),
    /// Where its geometry is clipped (`clip_near`, `clip_sides`): seen from far enough back for
    /// nothing to be clipped, it is drawn right.
    Clipping(&'static str),
    /// A kind of its lights (`spot`): lights of another kind in their place light it right.
    Light(&'static str),
    /// Two-sided lighting: one-sided, it is drawn right.
    TwoSided,
}

impl Factor {
    /// A factor of the pipeline's stages, not of the lighting: the interpolation, the clipping,
    /// flat shading (its one color a triangle) and unlit shading (no lighting).
    fn of_the_pipeline(&self) -> bool {
        matches!(
            self,
            Factor::Interpolation(_) | Factor::Clipping(_) | Factor::Shading("flat" | "unlit")
        )
    }

    fn name(&self) -> String {
        match self {
            Factor::Shading(n)
            | Factor::Interpolation(n)
            | Factor::Term(n)
            | Factor::Clipping(n)
            | Factor::Light(n) => n.to_string(),
            Factor::TwoSided => "two_sided".into(),
        }
    }
}

/// How much of a factor the signature keeps: a finding's factors in this order.
fn factor_order(f: &Factor) -> usize {
    match f {
        Factor::Shading(_) => 0,
        Factor::Interpolation(_) => 1,
        Factor::Term(_) => 2,
        Factor::Clipping(_) => 3,
        Factor::Light(_) => 4,
        Factor::TwoSided => 5,
    }
}

/// The scene's lit terms: emissive, ambient, diffuse, specular where some material (and for
/// the last three some light, or the global ambient) gives it.
fn lit_terms(s: &Scene) -> Vec<&'static str> {
    if s.lighting.shading == Shading::Unlit {
        return Vec::new();
    }
    let used: Vec<&Material> = s
        .materials
        .iter()
        .filter(|(n, _)| s.objects.iter().any(|o| o.material.as_deref() == Some(n)))
        .map(|(_, m)| m)
        .collect();
    let some = |c: &Color| c[..3].iter().any(|&x| x > 0.0);
    let material = |f: fn(&Material) -> Color| used.iter().any(|m| some(&f(m)));
    let light = |f: fn(&Light) -> Color| s.lights.iter().any(|l| some(&f(l)));
    let mut out = Vec::new();
    if material(|m| m.emission) {
        out.push("emissive");
    }
    if material(|m| m.ambient) && (some(&s.lighting.global_ambient) || light(|l| l.ambient)) {
        out.push("ambient");
    }
    if material(|m| m.diffuse) && light(|l| l.diffuse) {
        out.push("diffuse");
    }
    if material(|m| m.specular) && light(|l| l.specular) {
        out.push("specular");
    }
    out
}

/// A light of `kind` where `l` was: its colors and, where both have one, its position and
/// attenuation; a point light where a directional one shone from far along its direction, a
/// directional one shining from a point light toward `target`.
fn light_as(l: &Light, kind: LightKind, target: Vec3) -> Light {
    let mut n = Light {
        kind,
        ambient: l.ambient,
        diffuse: l.diffuse,
        specular: l.specular,
        ..Light::default()
    };
    match kind {
        LightKind::Directional => {
            let d = target - l.position;
            n.direction = if d.length() > 1e-3 {
                d.normalize()
            } else {
                Vec3::NEG_Z
            };
        }
        _ => {
            n.position = match l.kind {
                LightKind::Directional => target - l.direction.normalize_or(Vec3::NEG_Z) * 10.0,
                _ => l.position,
            };
            n.attenuation = match l.kind {
                LightKind::Directional => Light::default().attenuation,
                _ => l.attenuation,
            };
        }
    }
    n
}

/// Whether a failure of `kind` is an image that differs (coverage or color): the only kind the
/// spec's bounds can excuse. A crash, a hang, a validation message, a lost device or an error is
/// a finding whatever any judge says of the image.
fn is_mismatch(kind: &str) -> bool {
    // (A bug's kind is before its terms.)
    let kind = kind.split(':').next().unwrap_or(kind);
    matches!(kind, "coverage" | "color" | "spec-bounds")
}

/// What `litmus fuzz` is asked to do.
pub struct FuzzOptions {
    /// The folder findings and the report go to.
    pub out: PathBuf,
    /// The seed the cases are generated from.
    pub seed: u64,
    /// Stop after this many cases (case numbers 0..N, over all shards)...
    pub cases: Option<u64>,
    /// ... or after this long.
    pub minutes: Option<f64>,
    /// This process's slice (K, N), 1 <= K <= N: the case numbers c with c % N == K - 1.
    pub shard: (u64, u64),
    /// Worker processes run at once.
    pub jobs: usize,
    /// How images are compared with the model's.
    pub judge: Judge,
    /// The program the workers are (the litmus binary by default).
    pub program: crate::conform::protocol::WorkerProgram,
    /// The device the workers open (the lighting function among the options).
    pub gpu: crate::backend::GpuOptions,
    /// A second device to check against, instead of the CPU model.
    pub reference_device: Option<String>,
    /// Draw with the specialized pipelines on any driver (see `pipelines`).
    pub specialized_pipelines: bool,
    /// No progress line.
    pub quiet: bool,
}

impl FuzzOptions {
    /// `litmus fuzz --out OUT`'s defaults: seed 1, 256 cases, one shard, a worker a core, the
    /// device's own judge against the CPU model, the generic pipelines.
    pub fn new(out: impl Into<PathBuf>) -> FuzzOptions {
        FuzzOptions {
            out: out.into(),
            seed: 1,
            cases: Some(256),
            minutes: None,
            shard: (1, 1),
            jobs: std::thread::available_parallelism().map_or(2, |n| n.get()),
            judge: Judge::default(),
            program: Default::default(),
            gpu: Default::default(),
            reference_device: None,
            specialized_pipelines: false,
            quiet: false,
        }
    }
}

/// What a failure says about whom: the driver did what the spec forbids, or it did what the
/// spec allows and the exact model did not foresee.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Class {
    /// Outside the spec's bounds (or judged by them, or against a reference device): a bug to
    /// report, in the driver (or in litmus's model, to be shown otherwise).
    Driver,
    /// Fails the exact profile, passes the spec's bounds: the driver's choice is allowed; the
    /// model's imitation of it is incomplete (a depth tie decided by the last bit, say).
    ModelGap,
}

impl Class {
    /// The folder inside --out its findings go to.
    pub(crate) fn folder(self) -> &'static str {
        match self {
            Class::Driver => "findings",
            Class::ModelGap => "model-gaps",
        }
    }
}

/// One finding: a failure kind, the reduced case that shows it, and how often it was met.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Finding {
    /// What makes findings the same: the kind and the factors the failure needs.
    pub signature: String,
    /// The failure's kind (`coverage`, `color`, `crash`, ...).
    pub kind: String,
    #[serde(default = "driver")]
    pub(crate) class: Class,
    /// The (seed, case) its kept case was reduced from, the smallest met (of equals, the
    /// first): `litmus fuzz --seed S --cases C+1` generates it again as its last case.
    pub seed: u64,
    /// The case it was reduced from (with `seed`).
    pub case: u64,
    /// How many failures were this finding.
    pub count: u64,
    /// Seconds into the run when it was first met (before its reduction).
    #[serde(default)]
    pub(crate) found_after_s: f64,
    /// The failure's measure in one line.
    pub metric: String,
    /// The reduced scene file, inside `out/findings/` (or `out/model-gaps/`).
    pub file: String,
    /// What the reduced case holds: its geometry clipped by the near plane, by another plane or
    /// not at all, and its lights' kinds ("through the near plane, point+spot lights").
    #[serde(default)]
    pub(crate) traits: String,
    /// The factors of the reduced case the failure needs (`factors`), which with the kind make
    /// the signature: `screen`, `clip_near`, `specular`, ...
    #[serde(default)]
    pub(crate) factors: Vec<String>,
    /// How failures looked when first met (their bug and shading, `met_as`): a failure met
    /// looking so again is this finding, counted without reducing it again.
    #[serde(default)]
    pub(crate) met: Vec<String>,
    /// The kept case's size: its triangles and pixels (the smallest reduced case is kept).
    #[serde(default)]
    pub(crate) size: [u64; 2],
}

fn driver() -> Class {
    Class::Driver
}

/// What a fuzz run did.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FuzzReport {
    /// The run's seed.
    pub seed: u64,
    /// Cases generated and run.
    pub cases: u64,
    /// Cases that failed.
    pub failed: u64,
    /// Cases that failed and then passed when rerun.
    pub flaky: u64,
    /// Wall time.
    pub seconds: f64,
    /// The device's name.
    pub device: String,
    /// "K/N" of a sharded run.
    #[serde(default)]
    pub shard: Option<String>,
    /// Where the time went.
    #[serde(default)]
    pub times: Times,
    /// Worker processes started: the pool's (`--jobs` of them, and one more for each that
    /// crashed or hung).
    #[serde(default)]
    pub(crate) workers_started: u64,
    /// The distinct failures, each reduced once.
    pub findings: Vec<Finding>,
}

/// Where a fuzz run's time went, in seconds: judging the batches (with their reruns and the
/// spec's second look at their failures), reducing new findings, writing their bundles. The
/// rest is generating and writing the scenes.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Times {
    /// Judging batches of cases.
    pub judging_s: f64,
    /// Reducing new findings.
    pub reducing_s: f64,
    /// Writing their bundles.
    pub bundling_s: f64,
}

impl FuzzReport {
    /// The findings of one class.
    pub fn of(&self, class: Class) -> impl Iterator<Item = &Finding> {
        self.findings.iter().filter(move |f| f.class == class)
    }
}

const BATCH: u64 = 64;

/// The folder inside --out the batches and reductions run in, removed at the end: a name of
/// litmus's own, so a folder of the user's in --out is never touched.
const WORK: &str = ".litmus-fuzz-work";

/// The largest image side an unclipped view of a case may have (`Generated::unclipped`).
const MAX_UNCLIPPED_SIDE: u32 = 2048;

/// A reduction stops after this many candidate runs.
const MAX_TRIES: usize = 60;

/// How long a case (and each step of a finding's bundle) may take.
const TIMEOUT: Duration = Duration::from_secs(60);

impl FuzzOptions {
    /// The workers the run judges on. They draw with the generic pipelines unless asked for
    /// the specialized ones: every generated scene has a light configuration of its own, so
    /// specialized pipelines are compiled nearly a case each, where the generic ones (the same
    /// pixels) are compiled once a worker. Measured, judging rates: SwiftShader 229-301 cases/s
    /// generic against 29-44 specialized (3/4 of its time was its shader compiler); lavapipe
    /// 151-164 against 93-95 (2,048 cases of seed 11).
    /// Their failures name the terms whose images fail too (which terms fail tells bugs
    /// apart: bug()).
    fn pool(&self) -> Result<Pool> {
        Pool::new(&PoolOptions {
            program: self.program.clone(),
            gpu: crate::backend::GpuOptions {
                generic_pipelines: self.gpu.generic_pipelines || !self.specialized_pipelines,
                ..self.gpu.clone()
            },
            reference_device: self.reference_device.clone(),
            diagnose_terms: true,
            timeout: TIMEOUT,
        })
    }

    /// Whether failures are judged exactly (and so can be told apart by the spec's bounds).
    fn exact_possible(&self) -> bool {
        self.judge != Judge::Spec && self.reference_device.is_none()
    }

    /// Judge the case `files` of `suite` under `judge` on the pool's workers, a row each in
    /// order, with what `look` asks of a failure. With `Look::Rerun` a failure the worker could
    /// not render again itself (a crash, a hang, a validation message) is sent once more for
    /// its status alone: a Flake if it passes then (a batch: a flaky failure is no finding).
    fn judge_files(
        &self,
        pool: &Pool,
        suite: &Path,
        files: &[PathBuf],
        judge: Judge,
        look: Look,
    ) -> Vec<Row> {
        let spec = self.exact_possible() && judge != Judge::Spec;
        let requests: Vec<Request> = files
            .iter()
            .map(|f| Request {
                file: f.clone(),
                suite: suite.to_path_buf(),
                judge,
                terms: look != Look::Status,
                rerun: look == Look::Rerun,
                spec: spec && matches!(look, Look::Rerun | Look::Gap),
            })
            .collect();
        let mut rows = pool.run(&requests, self.jobs);
        if look == Look::Rerun {
            let again: Vec<usize> = (0..rows.len())
                .filter(|&i| rows[i].status.is_failure() && !rows[i].metric.contains(" rerun="))
                .collect();
            let retried: Vec<Request> = again
                .iter()
                .map(|&i| Request {
                    terms: false,
                    rerun: false,
                    spec: false,
                    ..requests[i].clone()
                })
                .collect();
            for (k, r) in pool.run(&retried, self.jobs).into_iter().enumerate() {
                if r.status == Status::Pass {
                    rows[again[k]].status = Status::Flake;
                }
            }
        }
        rows
    }

    /// Run one scene as a case under `judge`; None where the format refuses it (a candidate
    /// whose number was rounded out of its range is no smaller case of anything: the worker
    /// skips it).
    fn run_one(
        &self,
        pool: &Pool,
        g: &Generated,
        dir: &Path,
        judge: Judge,
        look: Look,
    ) -> Option<Row> {
        let suite = dir.join("suite");
        let row = g.write(&suite, "case", "").ok().and_then(|_| {
            let rows = self.judge_files(pool, &suite, &[suite.join("case.toml")], judge, look);
            rows.into_iter().next()
        });
        let _ = std::fs::remove_dir_all(dir);
        row.filter(|r| r.status != Status::Skip)
    }

    /// Does `g` fail as `want` (a bug: its kind and first term) of `class`? The row that
    /// shows it.
    fn fails_as(
        &self,
        pool: &Pool,
        g: &Generated,
        want: &str,
        class: Class,
        dir: &Path,
    ) -> Option<Row> {
        self.fails_so(pool, g, want, class, dir, &|r| bug(r) == want)
    }

    /// Does `g` fail, of `class`, in a way `same` takes for the failure of `want` (whose kind
    /// decides how it is judged)? The row that shows it.
    fn fails_so(
        &self,
        pool: &Pool,
        g: &Generated,
        want: &str,
        class: Class,
        dir: &Path,
        same: &dyn Fn(&Row) -> bool,
    ) -> Option<Row> {
        match class {
            // A driver's mismatch stays outside the spec's bounds while it shrinks; a crash, a
            // hang or a message is looked for as it was met.
            Class::Driver => {
                let judge = if self.exact_possible() && is_mismatch(want) {
                    Judge::Spec
                } else {
                    self.judge
                };
                self.run_one(pool, g, dir, judge, Look::Terms)
                    .filter(|r| r.status.is_failure() && same(r))
            }
            // A model gap keeps failing exactly and passing the bounds.
            Class::ModelGap => {
                let r = self
                    .run_one(pool, g, dir, self.judge, Look::Gap)
                    .filter(|r| r.status.is_failure() && same(r))?;
                let within = match within_spec(&r) {
                    Some(yes) => yes,
                    None => {
                        self.run_one(pool, g, dir, Judge::Spec, Look::Status)?
                            .status
                            == Status::Pass
                    }
                };
                within.then_some(r)
            }
        }
    }

    /// Shrink `g` while it still fails as `want` of `class`; the smallest scene and its row.
    fn reduce(
        &self,
        pool: &Pool,
        g: &Generated,
        want: &str,
        class: Class,
        row: Row,
        work: &Path,
    ) -> (Generated, Row) {
        let (mut best, mut best_row) = (g.clone(), row);
        let mut tries = 0;
        'outer: while tries < MAX_TRIES {
            for candidate in best.shrinks() {
                tries += 1;
                let dir = work.join(format!("try{tries}"));
                if let Some(r) = self.fails_as(pool, &candidate, want, class, &dir) {
                    best = candidate;
                    best_row = r;
                    continue 'outer;
                }
                if tries >= MAX_TRIES {
                    break 'outer;
                }
            }
            break;
        }
        (best, best_row)
    }

    /// The factors the reduced failure `g` of `class` needs: each changed in turn
    /// (`without_factors`) on the case lit by every term, and kept where the case then no longer
    /// fails as one of its kind (a color that differs in any term, a crash...), sorted. An image
    /// that differs is judged exactly here, by one level (where the judge can be exact): a change
    /// that only makes the error smaller, or the spec's bounds wider, leaves the failure there.
    /// A term is kept where the failure shows in that term's image alone; depth where it shows
    /// in the depth image too (the worker's `terms=`): which surface is in front.
    fn factors(
        &self,
        pool: &Pool,
        g: &Generated,
        row: &Row,
        class: Class,
        work: &Path,
    ) -> Vec<String> {
        let k = kind(row);
        let want = bug(row);
        // The same failure: of the same kind, and for colors still in the term its bug first
        // showed in (another bug the change lets show, in another term, is not this one).
        let first = want.split_once(':').map(|(_, t)| t.to_string());
        let same = |r: &Row| {
            kind(r) == k
                && match first.as_deref() {
                    None | Some("none" | "unknown") => true,
                    Some(t) => failing_terms(r).contains(&t),
                }
        };
        let exactly = is_mismatch(&k) && self.exact_possible();
        let fails = |g: &Generated, dir: &Path| -> Option<Row> {
            if !exactly {
                return self.fails_so(pool, g, &want, class, dir, &same);
            }
            let mut g = g.clone();
            g.scene.expect = Some(Expect {
                method: Some(Method::Threshold(1)),
                ..Expect::default()
            });
            self.run_one(pool, &g, dir, Judge::Exact, Look::Terms)
                .filter(|r| r.status.is_failure() && same(r))
        };
        // Changed on the case lit by every term (if it still fails so): a change must not
        // hide the failure behind a term that lit nothing there.
        let lit = g.lit_by_every_term();
        let (g, row) = match fails(&lit, &work.join("lit")) {
            Some(r) => (&lit, r),
            None => {
                log::debug!("factors: lit by every term, the case no longer fails ({want})");
                (g, row.clone())
            }
        };
        let (changes, mut kept) = g.without_factors();
        for (i, (factor, without)) in changes.into_iter().enumerate() {
            // A change that leaves nothing of the term the failure shows in (the geometry seen
            // from afar covering no pixel that term lights, say) hides it: it shows nothing.
            let hidden = first.as_deref().is_some_and(|t| !without.shows(t));
            let still = hidden || fails(&without, &work.join(format!("factor{i}"))).is_some();
            log::debug!(
                "factors: without {}: {}",
                factor.name(),
                if still { "still fails" } else { "passes: kept" }
            );
            if !still {
                kept.push(factor);
            }
        }
        // A term: where the failure shows in one term's image alone, of the four the case
        // lights (the worker judges each term's image: `terms=`). A bug that shows in several
        // is no term's (an error of interpolation shows in each term that varies).
        let terms = failing_terms(&row);
        let lit_terms = lit_terms(&g.scene);
        let shown: Vec<&&str> = lit_terms.iter().filter(|t| terms.contains(t)).collect();
        if let [t] = shown[..] {
            kept.push(Factor::Term(t));
        }
        log::debug!("factors: terms {terms:?} of {lit_terms:?}");
        let depth = terms.contains(&"depth");
        // A failure the pipeline's stages explain (the interpolation, the clipping, a shading
        // mode that interpolates nothing, depth) shows in whichever terms, lights and mode
        // vary most where it strikes: those are named only for a failure none of these explain.
        if depth || kept.iter().any(Factor::of_the_pipeline) {
            kept.retain(Factor::of_the_pipeline);
        }
        kept.sort_by_key(factor_order);
        let mut names: Vec<String> = kept.iter().map(Factor::name).collect();
        if depth {
            names.push("depth".into());
        }
        names
    }

    /// The failures of a batch that pass within the spec's bounds (model gaps), by case name.
    fn within_spec(
        &self,
        pool: &Pool,
        failures: &[(&Row, &Generated)],
        work: &Path,
    ) -> Result<Vec<String>> {
        if !self.exact_possible() || failures.is_empty() {
            return Ok(Vec::new());
        }
        // The worker judged most by the bounds already, on the image that failed.
        let mut gaps: Vec<String> = failures
            .iter()
            .filter(|(row, _)| within_spec(row) == Some(true))
            .map(|(row, _)| row.case.clone())
            .collect();
        let unjudged: Vec<_> = failures
            .iter()
            .filter(|(row, _)| within_spec(row).is_none())
            .collect();
        if unjudged.is_empty() {
            return Ok(gaps);
        }
        let suite = work.join("respec");
        let _ = std::fs::remove_dir_all(&suite);
        let mut files = Vec::new();
        for (row, g) in unjudged {
            let folder = suite.join(case_folder(row));
            g.write(&folder, "case", "")?;
            files.push(folder.join("case.toml"));
        }
        let rows = self.judge_files(pool, &suite, &files, Judge::Spec, Look::Status);
        let _ = std::fs::remove_dir_all(&suite);
        gaps.extend(
            rows.into_iter()
                .filter(|r| r.status == Status::Pass)
                .map(|r| r.case),
        );
        Ok(gaps)
    }

    /// The case numbers this process runs, in order, from the i-th of its slice on.
    fn case_number(&self, i: u64) -> u64 {
        let (k, n) = self.shard;
        i * n + (k - 1)
    }
}

/// What a judgment of cases is for, which decides what is asked of the workers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Look {
    /// A failure's status and the terms whose images fail too (a reduction's try: the
    /// signature names a term).
    Terms,
    /// A batch: `Terms`, each failing image rendered once more (a flake), and judged by the
    /// spec's bounds too (a model gap), in the worker; a failure of another kind sent again.
    Rerun,
    /// A model gap's reduction try: `Terms`, and the bounds' verdict on the same image.
    Gap,
    /// The status alone (the spec's second look).
    Status,
}

/// What the worker's look by the spec's bounds said of a failing image (`within_spec=` in
/// the metric): None where it did not look.
fn within_spec(row: &Row) -> Option<bool> {
    row.metric.split(' ').find_map(|w| match w {
        "within_spec=yes" => Some(true),
        "within_spec=no" => Some(false),
        _ => None,
    })
}

/// One batch of generated cases, written as a suite for the pool's workers.
struct Batch {
    /// Which batch of the run (0, 1, ...): its folder alternates with the next one's.
    number: u64,
    suite: PathBuf,
    cases: Vec<(u64, Generated)>,
    files: Vec<PathBuf>,
}

impl Batch {
    /// Generate `left` cases from the `from`-th of this process's slice into `work`.
    fn make(o: &FuzzOptions, work: &Path, number: u64, from: u64, left: u64) -> Result<Batch> {
        let suite = work.join(format!("batch{}", number % 2));
        let _ = std::fs::remove_dir_all(&suite);
        let cases: Vec<(u64, Generated)> = (from..from + left)
            .map(|i| o.case_number(i))
            .map(|c| (c, Generated::new(o.seed, c)))
            .collect();
        let mut files = Vec::new();
        for (c, g) in &cases {
            let folder = suite.join(format!("c{c:07}"));
            g.write(&folder, "case", "")?;
            files.push(folder.join("case.toml"));
        }
        Ok(Batch {
            number,
            suite,
            cases,
            files,
        })
    }
}

/// The folder a case of a batch is written to: `c0000042` (case `user.c0000042.case`).
fn case_folder(row: &Row) -> String {
    row.case
        .trim_start_matches("user.")
        .split('.')
        .next()
        .unwrap_or("")
        .to_string()
}

fn shading_of(g: &Generated) -> String {
    let l = &g.scene.lighting;
    format!("{}-{}", l.shading.name(), l.interpolation.name())
}

/// A finding's factors for people: "screen interpolation, clipped at the near plane".
pub(crate) fn describe_factors(factors: &[String]) -> String {
    if factors.is_empty() {
        return "none of the factors litmus changes (shading, interpolation, terms, clipping, light kinds, two-sided lighting)".into();
    }
    let said: Vec<String> = factors
        .iter()
        .map(|f| match f.as_str() {
            "screen" | "perspective" => format!("{f} interpolation"),
            "flat" | "gouraud" | "phong" | "unlit" => format!("{f} shading"),
            "emissive" | "ambient" | "diffuse" | "specular" => format!("the {f} term"),
            "clip_near" => "clipping at the near plane".into(),
            "clip_sides" => "clipping at the view volume's sides or far plane".into(),
            "directional" | "point" | "spot" => format!("{f} lights"),
            "two_sided" => "two-sided lighting".into(),
            "depth" => "the depth test (it shows in the depth image)".into(),
            other => other.to_string(),
        })
        .collect();
    said.join(", ")
}

/// How a failure looks when met, before it is reduced: its bug (its kind, for colors the first
/// term that differs) and the case's shading and interpolation, `color-specular-phong-screen`.
/// One bug may look several ways (which terms a generated material lights is chance); a failure
/// that looks as one met before is the same finding.
fn met_as(prefix: &str, bug: &str, g: &Generated) -> String {
    format!("{prefix}{}-{}", bug.replace(':', "-"), shading_of(g))
}

/// A finding's name: its class's prefix, its kind and the factors its reduced case needs,
/// `color-screen-clip_near`; `color-any` where it needs none of them.
fn signature(prefix: &str, kind: &str, factors: &[String]) -> String {
    match factors.is_empty() {
        true => format!("{prefix}{kind}-any"),
        false => format!("{prefix}{kind}-{}", factors.join("-")),
    }
}

/// The findings an earlier run left in `out` (whose case files are still there).
fn earlier_findings(out: &Path) -> BTreeMap<String, Finding> {
    crate::shard::read_part_json::<FuzzReport>(out, "findings.json", "a litmus fuzz report")
        .ok()
        .map(|r| {
            r.findings
                .into_iter()
                .filter(|f| out.join(&f.file).is_file())
                .map(|f| (f.signature.clone(), f))
                .collect()
        })
        .unwrap_or_default()
}

/// A fuzz run in progress: what it found and counted so far.
struct Run<'a> {
    o: &'a FuzzOptions,
    /// The workers every batch, rerun and reduction try is judged on.
    pool: Pool,
    times: Times,
    start: Instant,
    work: PathBuf,
    found: BTreeMap<String, Finding>,
    failed: u64,
    flaky: u64,
    device: String,
    bar: crate::progress::Bar,
}

impl Run<'_> {
    /// The line the run's progress shows after `done` cases.
    fn progress_line(&self, done: u64) -> String {
        let drivers = self
            .found
            .values()
            .filter(|f| f.class == Class::Driver)
            .count();
        format!(
            "{done} cases, {} failed, {drivers} findings, {} model gaps, {:.1} cases/s",
            self.failed,
            self.found.len() - drivers,
            done as f64 / self.start.elapsed().as_secs_f64()
        )
    }

    /// Judge one batch's rows: count, classify, and reduce and write each new finding.
    fn take(&mut self, rows: Vec<Row>, batch: &[(u64, Generated)]) -> Result<()> {
        let mut failures = Vec::new();
        for row in &rows {
            match row.status {
                Status::Flake => self.flaky += 1,
                s if s.is_failure() => {
                    let name = case_folder(row);
                    let g = &batch
                        .iter()
                        .find(|(c, _)| format!("c{c:07}") == name)
                        .expect("a case of the batch")
                        .1;
                    failures.push((row, g));
                }
                _ => {}
            }
        }
        self.failed += failures.len() as u64;
        // Only an image that differs can be within the spec's bounds.
        let mismatches: Vec<_> = failures
            .iter()
            .filter(|(row, _)| is_mismatch(&kind(row)))
            .copied()
            .collect();
        let started = Instant::now();
        let gaps = self.o.within_spec(&self.pool, &mismatches, &self.work)?;
        self.times.judging_s += started.elapsed().as_secs_f64();
        for (row, g) in failures {
            let class = match gaps.contains(&row.case) {
                true => Class::ModelGap,
                false => Class::Driver,
            };
            let c: u64 = case_folder(row)
                .get(1..)
                .and_then(|n| n.parse().ok())
                .unwrap_or(0);
            self.finding(row.clone(), g, c, class)?;
        }
        Ok(())
    }

    /// Count a failure of case `c`; if it looks as no failure met before (`met_as`), reduce
    /// it, find the factors it needs, and write it as a finding of its signature (kind and
    /// factors), or count it to the finding of the same signature, keeping the smaller case.
    fn finding(&mut self, row: Row, g: &Generated, c: u64, class: Class) -> Result<()> {
        let (k, b) = (kind(&row), bug(&row));
        let prefix = match class {
            Class::Driver => "",
            Class::ModelGap => "within-spec-",
        };
        let met = met_as(prefix, &b, g);
        if let Some(f) = self.found.values_mut().find(|f| f.met.contains(&met)) {
            f.count += 1;
            return Ok(());
        }
        let met_at = self.start.elapsed().as_secs_f64();
        if !self.o.quiet {
            self.bar.println(&format!(
                "litmus: note: case {c} fails ({met}): {}; reducing",
                row.metric
            ));
        }
        let reduce_dir = self.work.join("reduce");
        let started = Instant::now();
        let (small, small_row) = self.o.reduce(&self.pool, g, &b, class, row, &reduce_dir);
        let factors = self
            .o
            .factors(&self.pool, &small, &small_row, class, &reduce_dir);
        self.times.reducing_s += started.elapsed().as_secs_f64();
        let signature = signature(prefix, &k, &factors);
        let size = small.size();
        if let Some(f) = self.found.get_mut(&signature) {
            // The same bug, met looking otherwise (another term, another shading).
            f.count += 1;
            f.met.push(met.clone());
            if size >= f.size {
                return Ok(());
            }
        }
        let file = format!("{}/{signature}/case.toml", class.folder());
        let earlier = self.found.get(&signature);
        let finding = Finding {
            file: file.clone(),
            signature: signature.clone(),
            kind: k,
            class,
            seed: self.o.seed,
            case: c,
            count: earlier.map_or(1, |f| f.count),
            found_after_s: earlier.map_or(met_at, |f| f.found_after_s),
            metric: small_row.metric,
            traits: traits(&small),
            factors,
            met: earlier.map_or_else(|| vec![met], |f| f.met.clone()),
            size,
        };
        let dir = self.o.out.join(class.folder()).join(&signature);
        let started = Instant::now();
        write_finding(self.o, &small, &finding, &self.device, &dir)?;
        self.times.bundling_s += started.elapsed().as_secs_f64();
        self.found.insert(signature, finding);
        Ok(())
    }
}

/// Run the fuzzer.
pub fn fuzz(o: &FuzzOptions) -> Result<FuzzReport> {
    if o.cases.is_none() && o.minutes.is_none() {
        return Err(Error::input("give --cases N or --minutes M"));
    }
    let start = Instant::now();
    let deadline = o.minutes.map(|m| start + Duration::from_secs_f64(m * 60.0));
    let work = o.out.join(WORK);
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(o.out.join("findings"))
        .map_err(|e| Error::input(format!("--out {}: {e}", o.out.display())))?;
    // This shard's share of --cases (all of them unsharded); unknown for --minutes alone.
    let total = o.cases.map_or(0, |n| {
        let (k, parts) = o.shard;
        n.saturating_sub(k - 1).div_ceil(parts)
    });
    let pool = o.pool()?;
    let mut run = Run {
        o,
        pool,
        times: Times::default(),
        start,
        work: work.clone(),
        // The findings of earlier runs into the same folder: one bug met again is counted,
        // not reduced and written again.
        found: earlier_findings(&o.out),
        failed: 0,
        flaky: 0,
        device: String::new(),
        bar: crate::progress::Bar::new(total, "fuzz", "cases", !o.quiet, false),
    };
    let size = |done: u64| match o.cases {
        Some(_) => total.saturating_sub(done).min(BATCH),
        None => BATCH,
    };
    let mut done = 0u64;
    let mut next = match size(0) {
        0 => None,
        left => Some(Batch::make(o, &work, 0, 0, left)?),
    };
    while let Some(batch) = next.take() {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let left = batch.cases.len() as u64;
        let following = size(done + left);
        let started = Instant::now();
        // The next batch is generated and written while this one is judged: the workers
        // would otherwise wait for it (an eighth of a 2,048-case run on lavapipe).
        let (rows, made) = std::thread::scope(|s| {
            let (work, number) = (&work, batch.number + 1);
            let maker = (following > 0)
                .then(|| s.spawn(move || Batch::make(o, work, number, done + left, following)));
            let rows = o.judge_files(&run.pool, &batch.suite, &batch.files, o.judge, Look::Rerun);
            let made = maker.map(|m| m.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
            (rows, made)
        });
        run.times.judging_s += started.elapsed().as_secs_f64();
        next = made.transpose()?;
        if run.device.is_empty() {
            run.device = run.pool.device();
        }
        run.take(rows, &batch.cases)?;
        let _ = std::fs::remove_dir_all(&batch.suite);
        done += left;
        let line = run.progress_line(done);
        run.bar.inc_by(left, &line);
        if !o.quiet && !run.bar.drawn() {
            crate::progress::note(&line);
        }
    }
    run.bar.finish();
    // The workers go before the report is written: a message at their teardown is the run's.
    let workers_started = run.pool.started() as u64;
    let closed = run.pool.finish();
    let _ = std::fs::remove_dir_all(&work);
    closed?;
    let (k, n) = o.shard;
    let report = FuzzReport {
        seed: o.seed,
        cases: done,
        failed: run.failed,
        flaky: run.flaky,
        seconds: start.elapsed().as_secs_f64(),
        device: run.device,
        shard: (n > 1).then(|| format!("{k}/{n}")),
        times: run.times,
        workers_started,
        findings: run.found.into_values().collect(),
    };
    report::write(&o.out, &report)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_and_case_make_one_scene_and_every_scene_loads() {
        assert_eq!(Generated::new(7, 3), Generated::new(7, 3));
        assert_ne!(Generated::new(7, 3), Generated::new(7, 4));
        assert_ne!(Generated::new(7, 3), Generated::new(8, 3));
        let scratch = crate::files::Scratch::new("fuzz-gen").unwrap();
        let dir = scratch.path();
        for c in 0..300 {
            let g = Generated::new(1, c);
            g.write(dir, "s", "").unwrap();
            let loaded = crate::scene::format::load(&dir.join("s.toml"))
                .and_then(|s| crate::scene::prepare(&s).map(|_| ()));
            assert!(
                loaded.is_ok(),
                "case {c}: {:?}\n{}",
                loaded.err(),
                g.to_toml("")
            );
        }
    }

    #[test]
    fn shrinks_take_parts_away_and_round_numbers() {
        let g = Generated::new(3, 1);
        let s = g.shrinks();
        let (objects, lights) = (g.scene.objects.len(), g.scene.lights.len());
        assert!(s.iter().all(|x| x.scene.objects.len() <= objects));
        assert!(s.iter().any(|x| x.scene.lights.len() < lights) || lights == 0);
        let rounder = s
            .iter()
            .find(|x| x.digits == DIGITS - 1)
            .expect("a rounding");
        assert_eq!(rounder.scene.lights.len(), lights);
        // Every number of the rounded scene has at most 3 decimals.
        let text = rounder.to_toml("");
        let re = regex::Regex::new(r"\.\d{4,}").unwrap();
        assert!(!re.is_match(&text), "{text}");
        let mut one = Scene::default();
        one.camera.near = 0.1234;
        one.lights.push(Light {
            exponent: 2.5,
            ..Light::default()
        });
        round_numbers(&mut one, 2);
        assert_eq!((one.camera.near, one.lights[0].exponent), (0.12, 2.5));
    }

    /// A generated case with a Gouraud, screen-interpolated, two-sided view of a sphere lit
    /// by a spot light, seen from so close that the near plane cuts it.
    fn close_spot_case() -> Generated {
        let mut g = Generated::new(1, 0);
        let s = &mut g.scene;
        s.lighting.shading = Shading::Gouraud;
        s.lighting.interpolation = Interpolation::Screen;
        s.lighting.two_sided = true;
        s.lights = vec![Light {
            kind: LightKind::Spot,
            position: Vec3::new(0.0, 2.0, 2.0),
            direction: Vec3::NEG_Y,
            cutoff: 30.0,
            ..Light::default()
        }];
        s.objects = vec![Object {
            material: Some("m0".into()),
            ..Object::new(MeshSource::Sphere {
                stacks: 8,
                slices: 12,
            })
        }];
        s.materials.truncate(1);
        s.camera = Camera {
            eye: Vec3::new(0.0, 0.0, 1.05),
            near: 0.1,
            ..Camera::default()
        };
        g.files.clear();
        g
    }

    #[test]
    fn each_factor_is_changed_alone() {
        let g = close_spot_case();
        let (changes, kept) = g.without_factors();
        assert!(kept.is_empty(), "{kept:?}");
        let names: Vec<String> = changes.iter().map(|(f, _)| f.name()).collect();
        assert_eq!(
            names,
            ["gouraud", "screen", "clip_near", "spot", "two_sided"],
            "{names:?}"
        );
        for (f, h) in &changes {
            let (a, b) = (&g.scene, &h.scene);
            match f {
                Factor::Shading(_) => assert_eq!(b.lighting.shading, Shading::Phong),
                Factor::Interpolation(_) => {
                    assert_eq!(b.lighting.interpolation, Interpolation::Perspective);
                    assert_eq!(b.lighting.shading, a.lighting.shading);
                }
                Factor::Clipping(_) => {
                    // Seen from further back, larger, nothing clipped: the rest the same.
                    let p = h.prepared().unwrap();
                    assert_eq!(clipping(&p), "inside the view volume");
                    assert!(b.image.width > a.image.width);
                    assert_eq!(b.lights, a.lights);
                }
                Factor::Light(_) => {
                    assert_eq!(b.lights[0].kind, LightKind::Point);
                    assert_eq!(b.lights[0].position, a.lights[0].position);
                    assert_eq!(b.lights[0].cutoff, Light::default().cutoff);
                }
                Factor::TwoSided => assert!(!b.lighting.two_sided),
                Factor::Term(_) => panic!("terms are read from the term images"),
            }
            // Every change is a scene the format takes.
            let dir = crate::files::Scratch::new("fuzz-factor").unwrap();
            h.write(dir.path(), "case", "").unwrap();
            Generated::read_back(dir.path()).unwrap();
        }
    }

    #[test]
    fn lit_by_every_term_fills_only_what_is_dark_and_keeps_alphas() {
        let mut g = close_spot_case();
        g.scene.materials[0].1 = Material {
            diffuse: [0.0, 0.0, 0.0, 0.5],
            specular: [0.3, 0.2, 0.1, 1.0],
            emission: BLACK,
            ..Material::default()
        };
        let lit = g.lit_by_every_term();
        let m = &lit.scene.materials[0].1;
        assert_eq!(m.diffuse, [0.6, 0.6, 0.6, 0.5], "alpha kept");
        assert_eq!(m.specular, [0.3, 0.2, 0.1, 1.0], "a lit term left alone");
        assert_eq!(m.emission[..3], [0.1; 3]);
        assert_eq!(
            lit_terms(&lit.scene),
            ["emissive", "ambient", "diffuse", "specular"]
        );
        // Two lights more: at the eye, and behind the target.
        assert_eq!(lit.scene.lights.len(), g.scene.lights.len() + 2);
        assert_eq!(lit.scene.lights[1].position, g.scene.camera.eye);
        // The sphere faces the eye: the diffuse image shows; unlit shading lights nothing.
        assert!(lit.shows("depth"), "drawn");
        assert!(lit.shows("diffuse"), "lit");
        let mut unlit = lit.clone();
        unlit.scene.lighting.shading = Shading::Unlit;
        assert!(lit_terms(&unlit.scene).is_empty());
        let mut away = lit.clone();
        away.scene.camera.eye = Vec3::new(0.0, 0.0, -50.0);
        away.scene.camera.target = Vec3::new(0.0, 0.0, -60.0);
        assert!(!away.shows("diffuse"), "nothing in view");
    }

    #[test]
    fn a_light_of_another_kind_keeps_its_colors() {
        let spot = Light {
            kind: LightKind::Spot,
            position: Vec3::new(1.0, 2.0, 3.0),
            attenuation: [1.0, 0.5, 0.0],
            cutoff: 20.0,
            diffuse: [0.1, 0.2, 0.3, 1.0],
            ..Light::default()
        };
        let point = light_as(&spot, LightKind::Point, Vec3::ZERO);
        assert_eq!(
            (point.position, point.attenuation),
            (spot.position, spot.attenuation)
        );
        assert_eq!(point.cutoff, Light::default().cutoff);
        assert_eq!(point.diffuse, spot.diffuse);
        let directional = light_as(&point, LightKind::Directional, Vec3::ZERO);
        assert!((directional.direction - (-spot.position.normalize())).length() < 1e-6);
        let back = light_as(&directional, LightKind::Point, Vec3::ZERO);
        assert!((back.position - spot.position.normalize() * 10.0).length() < 1e-4);
    }

    #[test]
    fn signatures_name_the_kind_and_the_factors() {
        let f = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            signature("", "color", &f(&["screen", "clip_near"])),
            "color-screen-clip_near"
        );
        assert_eq!(
            signature("within-spec-", "color", &[]),
            "within-spec-color-any"
        );
        assert_eq!(
            describe_factors(&f(&["screen", "clip_sides", "depth"])),
            "screen interpolation, clipping at the view volume's sides or far plane, the depth test (it shows in the depth image)"
        );
        // The pipeline's factors, the lighting's not.
        assert!(Factor::Interpolation("screen").of_the_pipeline());
        assert!(Factor::Shading("flat").of_the_pipeline());
        assert!(!Factor::Shading("phong").of_the_pipeline());
        assert!(!Factor::Term("specular").of_the_pipeline());
    }
}
