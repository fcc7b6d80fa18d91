//! The scene: what is drawn, seen from where, lit how. The bottom layer above `error`: it must
//! not depend on the model, either backend or the command line.
//!
//! `Scene` is the validated description (from a TOML file, `format.rs`, or built in code). Its
//! `Default` impls are the one place scene defaults live; docs/scene-format.md lists the same
//! values. `prepare` turns a `Scene` into `Prepared`: meshes generated or loaded, materials
//! resolved, matrices computed: everything either backend needs to draw a frame.

pub mod animate;
pub(crate) mod expect;
pub mod format;
pub(crate) mod limits;
pub mod mesh;
mod objcheck;
pub(crate) mod requirements;
pub(crate) mod write;

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3};

use crate::error::{Error, Result};
pub use mesh::{Mesh, MeshSource, Vertex};

/// Lights a scene may hold (the size of the shaders' light array).
pub(crate) use limits::MAX_LIGHTS;

/// Linear RGBA in [0, 1].
pub(crate) type Color = [f32; 4];

/// A scene: image, camera, lighting, lights, materials and objects, as a scene file holds them.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The image's size and background.
    pub image: ImageDesc,
    /// Where the viewer is and what it sees.
    pub camera: Camera,
    /// The shading model and the lighting switches.
    pub lighting: Lighting,
    /// The lights, at most 16.
    pub lights: Vec<Light>,
    /// Named materials; the reader lists them by name (TOML tables are sorted).
    pub materials: Vec<(String, Material)>,
    /// The objects, drawn in this order.
    pub objects: Vec<Object>,
    /// What changes from frame to frame of a dump.
    pub animation: crate::scene::animate::Animation,
    /// Directory relative mesh paths are resolved against.
    pub(crate) base_dir: PathBuf,
    /// Where the image size and the objects came from, for messages about them found after
    /// loading (a mesh file read at prepare, a device limit at render).
    pub provenance: Provenance,
    /// The `[expect]` table: what the scene expects as a conformance case (conform --suite).
    pub expect: Option<expect::Expect>,
    /// The folder every file the scene names must resolve inside: its suite's, for a suite's
    /// case (files.rs); None for a scene the command line names.
    pub(crate) confine: Option<crate::files::Confine>,
}

/// Where a value of a scene came from.
#[derive(Clone, Debug, Default)]
pub enum Origin {
    /// The default (or a scene made in code).
    #[default]
    Default,
    /// The scene file, at `FILE:LINE:COL`.
    File(crate::error::Place),
    /// A command-line option, as given (`--size 20000x100`).
    Option(String),
}

impl Origin {
    /// An input error about `key`, which `what` is `value`, said with where it came from:
    /// "s.toml:3:9: image.width = 20000: ...", "--size 20000x100: the width 20000: ...".
    pub(crate) fn error_about(
        &self,
        key: &str,
        what: &str,
        value: impl std::fmt::Display,
        message: &str,
    ) -> Error {
        match self {
            Origin::Default => Error::input(format!("{key} = {value}: {message}")),
            Origin::File(p) => p.error(None, format!("{key} = {value}: {message}")),
            Origin::Option(o) => Error::input(format!("{o}: the {what} {value}: {message}")),
        }
    }

    /// An input error about `key`, with where it came from: "s.toml:5:8: object[2].mesh: ...".
    pub(crate) fn error(&self, key: &str, message: impl Into<String>) -> Error {
        match self {
            Origin::Default => Error::input_key(key, message),
            Origin::File(p) => p.error(Some(key), message),
            Origin::Option(o) => Error::input(format!("{o}: {key}: {}", message.into())),
        }
    }

    /// `e`, found later than `key` was read, said about `key` and where it came from.
    pub(crate) fn within(&self, e: Error, key: &str) -> Error {
        match self {
            Origin::Default => e.within(None, key),
            Origin::File(p) => e.within(Some(p), key),
            Origin::Option(o) => e.within(None, &format!("{o}: {key}")),
        }
    }
}

/// Where a scene's values came from (see `Origin`).
#[derive(Clone, Debug, Default)]
pub struct Provenance {
    /// Where the width came from.
    pub width: Origin,
    /// Where the height came from.
    pub height: Origin,
    /// Each object's `mesh` key, by object index.
    pub objects: Vec<Origin>,
    /// Each scene material's `diffuse` key, in file order.
    pub materials: Vec<Origin>,
}

impl Provenance {
    /// The origin of object `i`'s mesh.
    pub(crate) fn object(&self, i: usize) -> &Origin {
        self.objects.get(i).unwrap_or(&Origin::Default)
    }

    /// The origin of scene material `i`'s diffuse color.
    pub(crate) fn material(&self, i: usize) -> &Origin {
        self.materials.get(i).unwrap_or(&Origin::Default)
    }
}

/// Where a value came from is not part of the scene's value: two scenes with the same values are
/// equal wherever they were read.
impl PartialEq for Provenance {
    fn eq(&self, _: &Provenance) -> bool {
        true
    }
}

/// The image: its size and background.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageDesc {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The color uncovered pixels keep.
    pub background: Color,
}

impl Default for ImageDesc {
    fn default() -> Self {
        ImageDesc {
            width: 640,
            height: 480,
            background: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A perspective projection.
    Perspective {
        /// Vertical field of view in degrees.
        fov_y: f32,
    },
    /// An orthographic projection.
    Orthographic {
        /// World-space height of the view volume.
        height: f32,
    },
}

/// The camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Where the viewer is.
    pub eye: Vec3,
    /// What it looks at.
    pub target: Vec3,
    /// Which way is up.
    pub up: Vec3,
    /// How it projects.
    pub projection: Projection,
    pub(crate) near: f32,
    pub(crate) far: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 45.0 },
            near: 0.1,
            far: 100.0,
        }
    }
}

impl Camera {
    /// The view matrix (world to eye space).
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// Vulkan clip space: Y down in NDC (so world +Y is up in the image), Z in [0, 1].
    pub fn projection(&self, aspect: f32) -> Mat4 {
        use glam::camera::rh::proj::vulkan;
        match self.projection {
            Projection::Perspective { fov_y } => {
                vulkan::perspective(fov_y.to_radians(), aspect, self.near, self.far)
            }
            Projection::Orthographic { height } => {
                let h = height * 0.5;
                let w = h * aspect;
                vulkan::orthographic(-w, w, -h, h, self.near, self.far)
            }
        }
    }

    /// The camera's backward axis: v for the infinite viewer.
    pub(crate) fn backward(&self) -> Vec3 {
        (self.eye - self.target).normalize()
    }
}

/// Where the lighting equation is evaluated (the seed's shading models).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Shading {
    /// Once per triangle, at its provoking vertex: one color a triangle.
    Flat,
    /// Per vertex, the colors interpolated across the triangle.
    Gouraud,
    /// Per fragment, with the interpolated normal.
    Phong,
    /// No lighting: the diffuse color.
    Unlit,
}

impl Shading {
    /// Every mode.
    pub const ALL: [Shading; 4] = [
        Shading::Flat,
        Shading::Gouraud,
        Shading::Phong,
        Shading::Unlit,
    ];

    /// The mode's name in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
            Shading::Unlit => "unlit",
        }
    }

    /// The mode a name names.
    pub(crate) fn parse(s: &str) -> Option<Shading> {
        Shading::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// What a render writes: the lit color, or one quantity of the equation alone (`render --term`),
/// evaluated where the shading mode evaluates lighting (per vertex for flat and Gouraud, per
/// fragment for Phong), so the term images add up to the picture the mode draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Term {
    /// The whole equation: the normal image.
    #[default]
    Full,
    /// e_mat alone.
    Emissive,
    /// The ambient terms: a_global*a_mat + sum of att*spot*a_i*a_mat.
    Ambient,
    /// The diffuse terms: sum of att*spot*max(n.l,0)*d_i*d_mat.
    Diffuse,
    /// The specular terms: sum of att*spot*f*max(n.h,0)^S*s_i*s_mat.
    Specular,
    /// The unit normal n the lighting uses, as color n*0.5+0.5.
    Normal,
    /// max(n.l, 0) of light 0, as gray (black without lights).
    NDotL,
    /// Window-space depth, as gray (0 at the near plane, 1 at the far plane).
    Depth,
}

impl Term {
    /// Every term.
    pub const ALL: [Term; 8] = [
        Term::Full,
        Term::Emissive,
        Term::Ambient,
        Term::Diffuse,
        Term::Specular,
        Term::Normal,
        Term::NDotL,
        Term::Depth,
    ];

    /// The term's name on the command line (`litmus render --term`).
    pub fn name(self) -> &'static str {
        match self {
            Term::Full => "full",
            Term::Emissive => "emissive",
            Term::Ambient => "ambient",
            Term::Diffuse => "diffuse",
            Term::Specular => "specular",
            Term::Normal => "normal",
            Term::NDotL => "n-dot-l",
            Term::Depth => "depth",
        }
    }

    /// The shaders' TERM_* value (src/shader_interface.rs).
    pub(crate) fn code(self) -> i32 {
        Term::ALL.iter().position(|&t| t == self).expect("listed") as i32
    }
}

/// How attributes are interpolated across a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Interpolation {
    /// Perspective-correct (GLSL `smooth`).
    Perspective,
    /// Screen-space linear (GLSL `noperspective`), the seed's Gouraud scanline formulas.
    Screen,
}

impl Interpolation {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Interpolation::Perspective => "perspective",
            Interpolation::Screen => "screen",
        }
    }

    pub(crate) fn parse(s: &str) -> Option<Interpolation> {
        [Interpolation::Perspective, Interpolation::Screen]
            .into_iter()
            .find(|m| m.name() == s)
    }
}

/// The shading model and the switches of the lighting equation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Flat, Gouraud, Phong or unlit.
    pub shading: Shading,
    /// Perspective-correct or in screen space.
    pub interpolation: Interpolation,
    pub(crate) global_ambient: Color,
    pub(crate) local_viewer: bool,
    /// Whether back faces are lit with the flipped normal.
    pub two_sided: bool,
    /// What the render writes (`render --term`; not a scene-file key).
    pub term: Term,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            shading: Shading::Phong,
            interpolation: Interpolation::Perspective,
            global_ambient: [0.2, 0.2, 0.2, 1.0],
            local_viewer: true,
            two_sided: false,
            term: Term::Full,
        }
    }
}

/// A light's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightKind {
    /// Light from a direction (w = 0), not attenuated.
    Directional,
    /// Light from a point, in every direction.
    Point,
    /// Light from a point, in a cone.
    Spot,
}

impl LightKind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            LightKind::Directional => "directional",
            LightKind::Point => "point",
            LightKind::Spot => "spot",
        }
    }
}

/// A light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// Unit vector: the way the light travels (directional, spot).
    pub direction: Vec3,
    /// World position (point, spot).
    pub position: Vec3,
    /// Its ambient color (a_light, a_i in the equation).
    pub ambient: Color,
    /// Its diffuse color (d_i).
    pub diffuse: Color,
    /// Its specular color (s_i).
    pub specular: Color,
    /// Constant, linear, quadratic (point, spot).
    pub(crate) attenuation: [f32; 3],
    /// Cone half-angle in degrees (spot).
    pub(crate) cutoff: f32,
    /// Spot exponent.
    pub(crate) exponent: f32,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            kind: LightKind::Directional,
            direction: Vec3::new(0.0, 0.0, -1.0),
            position: Vec3::ZERO,
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: [1.0, 1.0, 1.0, 1.0],
            specular: [1.0, 1.0, 1.0, 1.0],
            attenuation: [1.0, 0.0, 0.0],
            cutoff: 45.0,
            exponent: 0.0,
        }
    }
}

/// OpenGL's default material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Ambient reflectance (a_mat).
    pub ambient: Color,
    /// Diffuse reflectance (d_mat); its alpha is the fragment's.
    pub diffuse: Color,
    /// Specular reflectance (s_mat).
    pub specular: Color,
    /// Emission (e_mat).
    pub emission: Color,
    /// The specular exponent (S), 0 to 128.
    pub shininess: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.8, 0.8, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }
}

/// An object: a mesh, its material and its placement.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Where its mesh comes from (a built-in shape or an OBJ file).
    pub mesh: MeshSource,
    /// Name of a scene material; overrides an OBJ's MTL materials.
    pub material: Option<String>,
    pub(crate) translate: Vec3,
    /// Degrees about X, then Y, then Z.
    pub(crate) rotate: Vec3,
    pub(crate) scale: Vec3,
}

impl Object {
    pub(crate) fn new(mesh: MeshSource) -> Object {
        Object {
            mesh,
            material: None,
            translate: Vec3::ZERO,
            rotate: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }

    /// model = T * Rz * Ry * Rx * S
    pub(crate) fn model_matrix(&self) -> Mat4 {
        let r = self.rotate * (std::f32::consts::PI / 180.0);
        Mat4::from_translation(self.translate)
            * Mat4::from_rotation_z(r.z)
            * Mat4::from_rotation_y(r.y)
            * Mat4::from_rotation_x(r.x)
            * Mat4::from_scale(self.scale)
    }
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            image: ImageDesc::default(),
            camera: Camera::default(),
            lighting: Lighting::default(),
            lights: Vec::new(),
            materials: Vec::new(),
            objects: Vec::new(),
            animation: Default::default(),
            base_dir: PathBuf::from("."),
            provenance: Provenance::default(),
            expect: None,
            confine: None,
        }
    }
}

/// The built-in default scene (also shipped as examples/default.toml).
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../examples/default.toml");

impl Scene {
    /// The scene `litmus` renders with no arguments.
    pub fn builtin_default() -> Scene {
        format::parse_str(
            DEFAULT_SCENE_TOML,
            "examples/default.toml",
            PathBuf::from("."),
        )
        .expect("the embedded default scene is valid (tested)")
    }

    pub(crate) fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|(n, _)| n == name)
    }
}

/// One draw: a mesh with one material and one transform.
#[derive(Clone, Debug)]
pub struct Draw {
    /// The mesh.
    pub mesh: Arc<Mesh>,
    /// Index of the scene object this draw belongs to.
    pub object: usize,
    /// Index into `Prepared::materials`.
    pub material: usize,
    /// Object to world.
    pub model: Mat4,
    /// Inverse transpose of the model's upper 3x3: transforms normals.
    pub normal_matrix: Mat3,
}

/// A scene ready to draw: meshes loaded, every material resolved to an index.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The scene.
    pub scene: Scene,
    /// Scene materials first (in file order), then OBJ materials, then the default material.
    pub materials: Vec<Material>,
    /// Each object's draw, in the scene's order.
    pub draws: Vec<Draw>,
}

impl Prepared {
    /// Triangles over every draw.
    pub fn triangle_count(&self) -> usize {
        self.draws.iter().map(|d| d.mesh.triangle_count()).sum()
    }

    /// The same meshes under another state of the same scene (an animation frame): transforms
    /// and scene materials come from `scene`, meshes and OBJ materials stay.
    pub(crate) fn with_scene(&self, scene: &Scene) -> Result<Prepared> {
        if scene.objects.len() != self.scene.objects.len()
            || scene.materials.len() != self.scene.materials.len()
        {
            return Err(Error::runtime(
                "internal: an animation frame changed the scene's objects or materials",
            ));
        }
        let mut p = Prepared {
            scene: scene.clone(),
            materials: self.materials.clone(),
            draws: self.draws.clone(),
        };
        for (i, (_, m)) in scene.materials.iter().enumerate() {
            p.materials[i] = *m;
        }
        for d in &mut p.draws {
            let model = scene.objects[d.object].model_matrix();
            let normal_matrix = Mat3::from_mat4(model).inverse().transpose();
            if !normal_matrix.is_finite() {
                return Err(Error::input(format!(
                    "object[{}]: the transform becomes singular",
                    d.object
                )));
            }
            d.model = model;
            d.normal_matrix = normal_matrix;
        }
        Ok(p)
    }

    /// An input error if the materials use every 8-bit alpha (see MAX_ALPHAS), naming the
    /// material, or the object whose OBJ materials, that went past it.
    pub(crate) fn check_alphas(&self) -> Result<()> {
        let Some(i) = alpha_overflow(&self.materials) else {
            return Ok(());
        };
        let place = match self.scene.materials.get(i) {
            Some((name, _)) => (
                self.scene.provenance.material(i),
                format!("material.{name}.diffuse"),
            ),
            None => {
                let o = self
                    .draws
                    .iter()
                    .find(|d| d.material == i)
                    .map_or(0, |d| d.object);
                (self.scene.provenance.object(o), format!("object[{o}].mesh"))
            }
        };
        let (origin, key) = place;
        Err(origin.error(&key, format!(
            "the materials' alphas (diffuse's 4th value, in 8 bits) take all 256 values: at most {MAX_ALPHAS} may differ, since litmus tells a covered pixel from the background by an alpha no material writes (give two materials the same alpha)"
        )))
    }
}

/// Every file the scene reads: its OBJ meshes and their MTL files (not the scene file itself).
pub fn named_files(scene: &Scene) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for o in &scene.objects {
        if let MeshSource::Obj(p) = &o.mesh {
            for f in mesh::obj_files(&scene.base_dir.join(p), scene.confine.as_ref()) {
                if !out.contains(&f) {
                    out.push(f);
                }
            }
        }
    }
    out
}

/// Generate or load every mesh and resolve materials.
pub fn prepare(scene: &Scene) -> Result<Prepared> {
    let mut materials: Vec<Material> = scene.materials.iter().map(|(_, m)| *m).collect();
    let mut default_index = None;
    let mut draws = Vec::new();
    for (i, object) in scene.objects.iter().enumerate() {
        let model = object.model_matrix();
        let normal_matrix = Mat3::from_mat4(model).inverse().transpose();
        let origin = scene.provenance.object(i);
        if !normal_matrix.is_finite() {
            return Err(origin.error(
                &format!("object[{i}]"),
                "the transform is singular (zero scale?)",
            ));
        }
        let override_material = match &object.material {
            Some(name) => Some(scene.material_index(name).ok_or_else(|| {
                origin.error(
                    &format!("object[{i}].material"),
                    format!("no material named `{name}`"),
                )
            })?),
            None => None,
        };
        let parts = mesh::load(&object.mesh, &scene.base_dir, scene.confine.as_ref())
            .map_err(|e| origin.within(e, &format!("object[{i}].mesh")))?;
        for part in parts {
            let material = match (override_material, part.material) {
                (Some(m), _) => m,
                (None, Some(m)) => {
                    materials.push(m);
                    materials.len() - 1
                }
                (None, None) => *default_index.get_or_insert_with(|| {
                    materials.push(Material::default());
                    materials.len() - 1
                }),
            };
            draws.push(Draw {
                mesh: Arc::new(part.mesh),
                object: i,
                material,
                model,
                normal_matrix,
            });
        }
    }
    if materials.is_empty() {
        materials.push(Material::default());
    }
    let triangles: usize = draws.iter().map(|d| d.mesh.triangle_count()).sum();
    if triangles >= crate::memory::TRIM_AFTER_TRIANGLES {
        crate::memory::return_freed_memory();
    }
    Ok(Prepared {
        scene: scene.clone(),
        materials,
        draws,
    })
}

/// At most this many distinct 8-bit alphas among a scene's materials, for `check` and
/// `conform`, which tell a covered pixel from the background by an alpha no material writes
/// (check::coverage_sentinel); a render has no such limit.
pub(crate) const MAX_ALPHAS: usize = 255;

/// The first of `materials` whose alpha is distinct alpha number MAX_ALPHAS + 1.
fn alpha_overflow(materials: &[Material]) -> Option<usize> {
    let mut seen = [false; 256];
    let mut distinct = 0;
    for (i, m) in materials.iter().enumerate() {
        let a = usize::from(crate::pixels::unorm8(m.diffuse[3]));
        if !seen[a] {
            seen[a] = true;
            distinct += 1;
            if distinct > MAX_ALPHAS {
                return Some(i);
            }
        }
    }
    None
}
