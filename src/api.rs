//! The library's public surface: a scene (loaded, or built in code), a device to render it on
//! (a Vulkan device, or the CPU reference model), an image, the compare, the conformance cases
//! and an animation's frames. Everything here is a thin layer over the modules the command line
//! uses, so the library and `litmus` render the same bytes; the crate page (`src/lib.rs`) teaches
//! the path with an example.

use std::path::Path;
use std::sync::Arc;

use crate::backend::{Backend, GpuOptions, Session};
use crate::error::{Error, Result};
use crate::gpu::{DeviceChoice, ValidationLog};
use crate::scene;

pub use crate::scene::{Shading, Term};

pub use crate::pixels::Rgba8 as Image;

/// A scene: image size, camera, lighting, lights, materials and objects, checked as `litmus
/// render` checks a scene file (every range, every name, the defaults of docs/scene-format.md).
#[derive(Clone, Debug)]
pub struct Scene {
    inner: scene::Scene,
}

impl Default for Scene {
    /// The scene `litmus` renders with no arguments (examples/default.toml).
    fn default() -> Scene {
        Scene {
            inner: scene::Scene::builtin_default(),
        }
    }
}

impl Scene {
    /// A scene from the text of a scene file. Relative mesh paths resolve against the current
    /// directory.
    ///
    /// ```
    /// let scene = litmus::Scene::from_toml("[image]\nwidth = 32\nheight = 24\n")?;
    /// assert_eq!((scene.width(), scene.height()), (32, 24));
    /// // Mistakes are errors that name the key and what was expected.
    /// let e = litmus::Scene::from_toml("[material.m]\nshininess = -3\n").unwrap_err();
    /// assert!(e.to_string().contains("material.m.shininess: expected a number in 0..=128, found -3"));
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn from_toml(text: &str) -> Result<Scene> {
        Scene::from_toml_named(text, "<string>")
    }

    fn from_toml_named(text: &str, name: &str) -> Result<Scene> {
        let inner = scene::format::parse_str(text, name, ".".into())?;
        Ok(Scene { inner })
    }

    /// A scene file; its relative mesh paths resolve against its folder. The file is read as
    /// the command line reads one (a regular file or a pipe, of bounded size).
    ///
    /// ```
    /// let scene = litmus::Scene::load("examples/default.toml")?;
    /// assert_eq!((scene.width(), scene.height()), (640, 480));
    /// let e = litmus::Scene::load("no/such.toml").unwrap_err();
    /// assert!(e.to_string().starts_with("no/such.toml: cannot read the scene file"), "{e}");
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let inner = scene::format::load(path.as_ref())?;
        Ok(Scene { inner })
    }

    /// A scene built in code; see [`SceneBuilder`].
    pub fn builder() -> SceneBuilder {
        SceneBuilder::default()
    }

    /// The image width in pixels.
    pub fn width(&self) -> u32 {
        self.inner.image.width
    }

    /// The image height in pixels.
    pub fn height(&self) -> u32 {
        self.inner.image.height
    }

    /// The shading mode.
    pub fn shading(&self) -> Shading {
        self.inner.lighting.shading
    }

    /// The same scene at another image size (`litmus render --size`).
    pub fn with_size(mut self, width: u32, height: u32) -> Result<Scene> {
        if !(1..=scene::format::MAX_IMAGE_SIDE as u32).contains(&width)
            || !(1..=scene::format::MAX_IMAGE_SIDE as u32).contains(&height)
        {
            return Err(Error::input(format!(
                "size {width}x{height}: each side must be in 1..={}",
                scene::format::MAX_IMAGE_SIDE
            )));
        }
        self.inner.image.width = width;
        self.inner.image.height = height;
        Ok(self)
    }

    /// Set one number by the path `litmus dump --sweep` takes, e.g. `material.m.shininess`,
    /// `light.0.position.1` or `camera.fov_y` (docs/scene-format.md lists them); the value is
    /// checked against the key's range.
    ///
    /// ```
    /// let mut scene = litmus::Scene::default();
    /// scene.set("material.brass.shininess", 64.0)?;
    /// assert!(scene.set("material.tin.shininess", 64.0).is_err(), "no such material");
    /// assert!(scene.set("material.brass.shininess", 500.0).is_err(), "out of range");
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn set(&mut self, path: &str, value: f32) -> Result<()> {
        scene::animate::set(&mut self.inner, path, value)
    }

    /// The scene as a scene file: `Scene::from_toml` of it renders the same image.
    ///
    /// ```
    /// let scene = litmus::Scene::default().with_size(40, 30)?;
    /// let again = litmus::Scene::from_toml(&scene.to_toml())?;
    /// let mut model = litmus::Device::cpu();
    /// assert_eq!(model.render(&scene)?, model.render(&again)?);
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn to_toml(&self) -> String {
        scene::write::to_toml(&self.inner, "", |p| p.display().to_string())
    }

    pub(crate) fn prepared(&self) -> Result<scene::Prepared> {
        scene::prepare(&self.inner)
    }
}

/// Builds a [`Scene`] in code. The values are written as a scene file (scene/write.rs) and read
/// back by the scene-file loader, so a built scene is checked and defaulted exactly as a file
/// is (a value left unset takes the file format's default).
///
/// ```
/// use litmus::{Light, Material, Object, Scene, Shading};
/// let scene = Scene::builder()
///     .size(64, 48)
///     .camera([0.0, 0.5, 4.0], [0.0, 0.0, 0.0])
///     .shading(Shading::Gouraud)
///     .light(Light::point([2.0, 2.0, 3.0]))
///     .material("red", Material::new().diffuse([0.8, 0.1, 0.1]).specular([1.0; 3]).shininess(40.0))
///     .object(Object::sphere(16, 32).material("red"))
///     .build()?;
/// assert_eq!(scene.shading(), Shading::Gouraud);
/// # Ok::<(), litmus::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    inner: scene::Scene,
}

impl Default for SceneBuilder {
    fn default() -> Self {
        SceneBuilder {
            inner: scene::Scene {
                // OBJ paths are written as given, for the reader to resolve.
                base_dir: std::path::PathBuf::new(),
                ..scene::Scene::default()
            },
        }
    }
}

/// Methods that each set one field of the scene value they wrap (`self.inner`) and return it,
/// with their docs: `name(args) => field.path = value;`.
macro_rules! setters {
    ($ty:ident { $($(#[$doc:meta])* $name:ident($($arg:ident: $t:ty),*) => $($field:ident).+ = $value:expr;)* }) => {
        impl $ty {
            $(
                $(#[$doc])*
                pub fn $name(mut self, $($arg: $t),*) -> $ty {
                    self.inner.$($field).+ = $value;
                    self
                }
            )*
        }
    };
}

setters! {
    Scene {
        /// The same scene in another shading mode (`litmus render --shading`).
        with_shading(shading: Shading) => lighting.shading = shading;
        /// The same scene drawing one term of the lighting equation alone (`litmus render --term`).
        with_term(term: Term) => lighting.term = term;
    }
}

/// RGB with the reader's alpha of 1.
fn rgba(rgb: [f32; 3]) -> scene::Color {
    [rgb[0], rgb[1], rgb[2], 1.0]
}

impl SceneBuilder {
    /// The image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.inner.image.width = width;
        self.inner.image.height = height;
        self
    }

    /// The background color (RGBA, 0 to 1).
    pub fn background(mut self, rgba: [f32; 4]) -> Self {
        self.inner.image.background = rgba;
        self
    }

    /// Where the camera is and what it looks at.
    pub fn camera(mut self, eye: [f32; 3], target: [f32; 3]) -> Self {
        self.inner.camera.eye = eye.into();
        self.inner.camera.target = target.into();
        self
    }

    /// Add a light (at most 16).
    pub fn light(mut self, light: Light) -> Self {
        self.inner.lights.push(light.inner);
        self
    }

    /// Add a material under `name`, for objects to name.
    pub fn material(mut self, name: &str, material: Material) -> Self {
        self.inner
            .materials
            .push((name.to_string(), material.inner));
        self
    }

    /// Add an object.
    pub fn object(mut self, object: Object) -> Self {
        self.inner.objects.push(object.inner);
        self
    }

    /// The scene file this builder describes: the keys it sets.
    pub fn to_toml(&self) -> String {
        scene::write::write(&self.inner, "", scene::write::Keys::Changed, |p| {
            p.display().to_string()
        })
    }

    /// The scene, checked; an error names the key and what was expected, as for a file (its
    /// place given as `SceneBuilder:LINE:COL` of [`SceneBuilder::to_toml`]'s text).
    pub fn build(&self) -> Result<Scene> {
        Scene::from_toml_named(&self.to_toml(), "SceneBuilder")
    }
}

setters! {
    SceneBuilder {
        /// The vertical field of view in degrees.
        fov_y(degrees: f32) => camera.projection = scene::Projection::Perspective { fov_y: degrees };
        /// The shading mode.
        shading(shading: Shading) => lighting.shading = shading;
        /// The global ambient light (RGB).
        global_ambient(rgb: [f32; 3]) => lighting.global_ambient = rgba(rgb);
        /// A local viewer (the seed's V from each point to the eye) or an infinite one.
        local_viewer(local: bool) => lighting.local_viewer = local;
        /// Two-sided lighting: back faces lit with the reversed normal.
        two_sided(on: bool) => lighting.two_sided = on;
    }
}

/// A light for [`SceneBuilder::light`]: directional, point or spot, with the seed's colors and
/// attenuation.
#[derive(Clone, Debug)]
pub struct Light {
    inner: scene::Light,
}

impl Light {
    fn of(kind: scene::LightKind) -> Light {
        Light {
            inner: scene::Light {
                kind,
                ..scene::Light::default()
            },
        }
    }

    /// A directional light shining along `direction` (from the light).
    pub fn directional(direction: [f32; 3]) -> Light {
        let mut l = Light::of(scene::LightKind::Directional);
        l.inner.direction = direction.into();
        l
    }

    /// A point light at `position`.
    pub fn point(position: [f32; 3]) -> Light {
        let mut l = Light::of(scene::LightKind::Point);
        l.inner.position = position.into();
        l
    }

    /// A spotlight at `position` shining along `direction`, its cone `cutoff` degrees wide
    /// from the axis (0 to 90).
    pub fn spot(position: [f32; 3], direction: [f32; 3], cutoff: f32) -> Light {
        let mut l = Light::of(scene::LightKind::Spot);
        l.inner.position = position.into();
        l.inner.direction = direction.into();
        l.inner.cutoff = cutoff;
        l
    }
}

setters! {
    Light {
        /// The light's ambient color I_a (RGB).
        ambient(rgb: [f32; 3]) => ambient = rgba(rgb);
        /// The light's diffuse color I_d (RGB).
        diffuse(rgb: [f32; 3]) => diffuse = rgba(rgb);
        /// The light's specular color I_s (RGB).
        specular(rgb: [f32; 3]) => specular = rgba(rgb);
        /// Attenuation 1 / (c + l d + q d^2) (point and spot lights).
        attenuation(constant: f32, linear: f32, quadratic: f32) => attenuation = [constant, linear, quadratic];
        /// The spotlight's exponent (0 to 128).
        exponent(exponent: f32) => exponent = exponent;
    }
}

/// A material for [`SceneBuilder::material`]: the seed's C_A, C_D, C_S, emission and
/// shininess S.
#[derive(Clone, Debug, Default)]
pub struct Material {
    inner: scene::Material,
}

impl Material {
    /// A material with the file format's defaults.
    pub fn new() -> Material {
        Material::default()
    }
}

setters! {
    Material {
        /// Ambient reflectance C_A (RGB).
        ambient(rgb: [f32; 3]) => ambient = rgba(rgb);
        /// Diffuse reflectance C_D (RGB); its alpha is the image's.
        diffuse(rgb: [f32; 3]) => diffuse = rgba(rgb);
        /// Specular reflectance C_S (RGB).
        specular(rgb: [f32; 3]) => specular = rgba(rgb);
        /// Emission (RGB).
        emission(rgb: [f32; 3]) => emission = rgba(rgb);
        /// The shininess S, 0 to 128.
        shininess(s: f32) => shininess = s;
    }
}

/// An object for [`SceneBuilder::object`]: a procedural mesh or an OBJ file, a material and a
/// transform.
#[derive(Clone, Debug)]
pub struct Object {
    inner: scene::Object,
}

impl Object {
    fn of(mesh: scene::MeshSource) -> Object {
        Object {
            inner: scene::Object::new(mesh),
        }
    }

    /// A UV sphere of radius 1.
    pub fn sphere(stacks: u32, slices: u32) -> Object {
        Object::of(scene::MeshSource::Sphere { stacks, slices })
    }

    /// A cube of side 2.
    pub fn cube() -> Object {
        Object::of(scene::MeshSource::Cube)
    }

    /// A torus about the Y axis: major radius 1, the tube's radius `minor_radius`.
    pub fn torus(rings: u32, sides: u32, minor_radius: f32) -> Object {
        Object::of(scene::MeshSource::Torus {
            rings,
            sides,
            minor_radius,
        })
    }

    /// A square of side 2 in the XZ plane, facing +Y, cut into `divisions`^2 quads.
    pub fn plane(divisions: u32) -> Object {
        Object::of(scene::MeshSource::Plane { divisions })
    }

    /// A Wavefront OBJ file (with its MTL materials), read when the scene is rendered.
    pub fn obj(path: impl AsRef<Path>) -> Object {
        Object::of(scene::MeshSource::Obj(path.as_ref().to_path_buf()))
    }
}

setters! {
    Object {
        /// The material the object is drawn with.
        material(name: &str) => material = Some(name.to_string());
        /// Move the object.
        translate(by: [f32; 3]) => translate = by.into();
        /// Rotate it (degrees about X, then Y, then Z).
        rotate(degrees: [f32; 3]) => rotate = degrees.into();
        /// Scale it uniformly.
        scale(s: f32) => scale = glam::Vec3::splat(s);
    }
}

/// How to open a [`Device`].
#[derive(Clone, Debug, Default)]
pub struct DeviceOptions {
    /// Run with the Khronos validation layer: any message makes [`Device::close`] fail (the
    /// layer must be installed: `apt-get install vulkan-validationlayers`).
    pub validate: bool,
    /// Which Vulkan device: its index or part of its name as `litmus info` lists them (None:
    /// the first suitable one). A second driver is added to the Vulkan loader with the
    /// environment variable `VK_ADD_DRIVER_FILES`, set before the first device opens.
    pub device: Option<String>,
}

impl DeviceOptions {
    /// The backend's options these ask for.
    fn gpu(&self) -> GpuOptions {
        GpuOptions {
            validate: self.validate,
            device: self
                .device
                .as_deref()
                .map(DeviceChoice::parse)
                .unwrap_or_default(),
            ..GpuOptions::default()
        }
    }
}

/// Something to render on: a Vulkan device, or the CPU reference model. A device keeps its
/// renderer between frames (compiled pipelines, uploaded meshes), so many renders on one
/// device cost little more than their frames.
pub struct Device {
    // Dropped before the log is read in `close` (the renderer, then the context).
    session: Option<Session>,
    log: Arc<ValidationLog>,
}

impl Device {
    /// Open a Vulkan device.
    ///
    /// ```
    /// // With the Khronos validation layer: any message fails `close`.
    /// let options = litmus::DeviceOptions { validate: true, ..Default::default() };
    /// let mut device = litmus::Device::open(&options)?;
    /// let image = device.render(&litmus::Scene::default().with_size(64, 48)?)?;
    /// assert_eq!((image.width, image.height), (64, 48));
    /// device.close()?;
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn open(options: &DeviceOptions) -> Result<Device> {
        let opts = options.gpu();
        Device::with(Backend::Gpu, &opts)
    }

    /// The CPU reference model: the seed's pipeline stages in Rust, on every core.
    ///
    /// ```
    /// let mut model = litmus::Device::cpu();
    /// let image = model.render(&litmus::Scene::default().with_size(32, 24)?)?;
    /// assert_eq!(image.pixels.len(), 32 * 24 * 4);
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn cpu() -> Device {
        Device::with(Backend::Cpu, &GpuOptions::default()).expect("the CPU model opens")
    }

    fn with(backend: Backend, opts: &GpuOptions) -> Result<Device> {
        let log = Arc::new(ValidationLog::default());
        let session = Session::open(backend, opts, &log)?;
        Ok(Device {
            session: Some(session),
            log,
        })
    }

    fn session(&mut self) -> &mut Session {
        self.session.as_mut().expect("open until close")
    }

    /// The device's name (`llvmpipe (LLVM 15.0.6, 256 bits)`), or the CPU model's.
    pub fn name(&self) -> String {
        self.session.as_ref().expect("open").device_name()
    }

    /// Render `scene` at its image size: the bytes `litmus render` writes to its PNG.
    pub fn render(&mut self, scene: &Scene) -> Result<Image> {
        let prepared = scene.prepared()?;
        Ok(self.session().render(&prepared)?.image)
    }

    /// Render `frames` frames of `animation` applied to `scene` in order, handing each to
    /// `each` (frame index, image) as `litmus dump` would write it; an error from `each` stops
    /// the run.
    ///
    /// ```
    /// let scene = litmus::Scene::default().with_size(32, 24)?;
    /// let turn = litmus::Animation::new().orbit(360.0);
    /// let mut sizes = Vec::new();
    /// litmus::Device::cpu().render_frames(&scene, &turn, 4, |i, image| {
    ///     sizes.push((i, image.width));
    ///     Ok(())
    /// })?;
    /// assert_eq!(sizes, [(0, 32), (1, 32), (2, 32), (3, 32)]);
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn render_frames(
        &mut self,
        scene: &Scene,
        animation: &Animation,
        frames: u64,
        mut each: impl FnMut(u64, &Image) -> Result<()>,
    ) -> Result<()> {
        for sweep in &animation.inner.sweeps {
            scene::animate::check_sweep(&scene.inner, sweep)?;
        }
        let base = scene.prepared()?;
        for i in 0..frames {
            let t = animation.inner.frame_t(i, frames);
            let frame =
                base.with_scene(&scene::animate::apply(&scene.inner, &animation.inner, t))?;
            let image = self.session().render(&frame)?.image;
            each(i, &image)?;
        }
        Ok(())
    }

    /// Close the device, then report what the validation layer said (with
    /// [`DeviceOptions::validate`]) and any Vulkan object or allocation left alive: the check
    /// every `litmus` command makes. Dropping a device closes it without the check.
    pub fn close(mut self) -> Result<()> {
        drop(self.session.take());
        crate::backend::check_validation(&self.log)
    }
}

/// What changes from frame to frame in [`Device::render_frames`], as a scene's `[animation]`
/// says it: a camera orbit and sweeps of numbers by path. Frame i of N takes the values at
/// t = i / (N - 1), or at t = i / N for a loop (an orbit of whole turns alone).
#[derive(Clone, Debug, Default)]
pub struct Animation {
    inner: scene::animate::Animation,
}

impl Animation {
    /// No change: every frame the scene itself.
    pub fn new() -> Animation {
        Animation::default()
    }

    /// Orbit the camera `degrees` about its target (about Y) over the run.
    pub fn orbit(mut self, degrees: f32) -> Animation {
        self.inner.camera_orbit = Some(scene::animate::Orbit {
            axis: glam::Vec3::Y,
            degrees,
        });
        self
    }

    /// Sweep the number at `path` (as [`Scene::set`] takes it) linearly from `from` to `to`.
    ///
    /// ```
    /// // The highlight shrinks as the shininess rises: fewer near-white pixels each frame.
    /// use litmus::{Light, Material, Object, Scene};
    /// let scene = Scene::builder()
    ///     .size(64, 48)
    ///     .light(Light::directional([-0.5, -0.55, -0.67]))
    ///     .material("red", Material::new().diffuse([0.6, 0.1, 0.1]).specular([1.0; 3]))
    ///     .object(Object::sphere(24, 48).material("red"))
    ///     .build()?;
    /// let sweep = litmus::Animation::new().sweep("material.red.shininess", 2.0, 128.0);
    /// let mut bright = Vec::new();
    /// litmus::Device::cpu().render_frames(&scene, &sweep, 3, |_, image| {
    ///     bright.push(image.pixels.chunks(4).filter(|p| p[..3].iter().all(|&c| c > 200)).count());
    ///     Ok(())
    /// })?;
    /// assert!(bright[0] > bright[1] && bright[1] > bright[2], "{bright:?}");
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn sweep(mut self, path: &str, from: f32, to: f32) -> Animation {
        self.inner.sweeps.push(scene::animate::Sweep {
            path: path.to_string(),
            from,
            to,
        });
        self
    }
}

/// The figures `litmus compare` prints for two images of the same size.
///
/// ```
/// let scene = litmus::Scene::default().with_size(48, 36)?;
/// let a = litmus::Device::cpu().render(&scene)?;
/// let b = litmus::Device::cpu().render(&scene.clone().with_shading(litmus::Shading::Flat))?;
/// let same = litmus::compare(&a, &a)?;
/// assert_eq!((same.max_diff, same.coverage_mismatches), (0, 0));
/// let differ = litmus::compare(&a, &b)?;
/// assert!(differ.max_diff > 0 && differ.psnr_db.is_finite());
/// println!("{}", differ.report());
/// # Ok::<(), litmus::Error>(())
/// ```
pub fn compare(a: &Image, b: &Image) -> Result<Comparison> {
    // Coverage as the command line judges it: anything not the background's color.
    let background = crate::metrics::guess_background(a);
    crate::metrics::compare(a, b, &crate::metrics::Coverage::Background(background))
}

pub use crate::metrics::Metrics as Comparison;

/// A conformance case's outcome on a device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Rendered as the reference says (the CPU model's image, exact or within the case's
    /// compare).
    Pass,
    /// Rendered differently, or the device failed.
    Fail,
    /// Not supported on this device (a feature or an image size).
    Skip,
}

/// One case run by [`Conformance::run`].
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// The case's name, e.g. `litmus.lighting.spot.cutoff_30.gouraud`.
    pub name: String,
    /// Its status.
    pub status: Status,
    /// The figure it was judged by, or why it failed or was skipped.
    pub detail: String,
}

/// The conformance suite (`litmus conform`) run inside the caller's process: one device and
/// renderer for every case, each judged against the CPU model (exactly for lavapipe and
/// SwiftShader, within the spec's bounds for other drivers), no files written.
pub struct Conformance {
    worker: crate::conform::worker::Worker,
    cases: Vec<crate::conform::cases::Case>,
    /// The files a case's scene names, written for the worker; removed at drop.
    scratch: crate::files::Scratch,
}

impl Conformance {
    /// The built-in cases on the device `options` names; with `suite`, also the cases of a
    /// user suite folder (as `litmus conform --suite DIR`).
    pub fn open(options: &DeviceOptions, suite: Option<&Path>) -> Result<Conformance> {
        let suites: Vec<std::path::PathBuf> = suite.into_iter().map(Path::to_path_buf).collect();
        let cases = crate::conform::selection::collect(&suites, true, false)?;
        let scratch = crate::files::Scratch::new("api")?;
        let desc = crate::conform::worker::WorkerDesc {
            out: scratch.path(),
            images: crate::conform::worker::ImageMode::None,
            judge: crate::judge::Judge::Auto,
            reference: None,
            suites: &suites,
            blessing: false,
            scratch: None,
            diagnose_terms: false,
        };
        let opts = options.gpu();
        let worker = crate::conform::worker::Worker::open(&desc, &opts)?;
        Ok(Conformance {
            worker,
            cases,
            scratch,
        })
    }

    /// The names of every case, sorted.
    pub fn case_names(&self) -> Vec<&str> {
        self.cases.iter().map(|c| c.name.as_str()).collect()
    }

    /// Run the cases whose names match `pattern` (`*` any run of characters, as
    /// `--deqp-case` and `conform --filter` take it), in name order.
    ///
    /// ```
    /// let options = litmus::DeviceOptions { validate: true, ..Default::default() };
    /// let mut suite = litmus::Conformance::open(&options, None)?;
    /// let results = suite.run("litmus.lighting.spot.*.phong")?;
    /// assert!(!results.is_empty());
    /// assert!(results.iter().all(|r| r.status == litmus::Status::Pass), "{results:?}");
    /// suite.close()?;
    /// # Ok::<(), litmus::Error>(())
    /// ```
    pub fn run(&mut self, pattern: &str) -> Result<Vec<CaseResult>> {
        let glob = globset::Glob::new(pattern)
            .map_err(|e| Error::input(format!("{pattern}: not a glob: {e}")))?
            .compile_matcher();
        let mut out = Vec::new();
        for case in self.cases.iter().filter(|c| glob.is_match(&c.name)) {
            let (status, detail) = self.worker.run(case);
            let status = match status {
                crate::conform::status::Status::Pass => Status::Pass,
                crate::conform::status::Status::Skip => Status::Skip,
                _ => Status::Fail,
            };
            out.push(CaseResult {
                name: case.name.clone(),
                status,
                detail,
            });
        }
        if out.is_empty() {
            return Err(Error::input(format!(
                "{pattern}: matches no case (see Conformance::case_names)"
            )));
        }
        Ok(out)
    }

    /// Close the device; an error if the validation layer or the leak check reported anything
    /// outside the cases (each case's own messages fail that case).
    pub fn close(self) -> Result<()> {
        let Conformance {
            worker, scratch, ..
        } = self;
        let done = worker.finish();
        drop(scratch);
        done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_built_scene_is_the_scene_file_it_spells() {
        let built = Scene::builder()
            .size(40, 30)
            .background([0.1, 0.2, 0.3, 1.0])
            .camera([0.0, 1.0, 4.0], [0.0, 0.0, 0.0])
            .fov_y(50.0)
            .shading(Shading::Flat)
            .global_ambient([0.2, 0.2, 0.2])
            .local_viewer(true)
            .two_sided(true)
            .light(Light::spot([1.0, 2.0, 3.0], [0.0, -1.0, 0.0], 30.0).exponent(4.0))
            .light(Light::directional([0.0, 0.0, -1.0]).specular([0.5; 3]))
            .material(
                "a \"quoted\" name",
                Material::new().emission([0.1, 0.0, 0.0]),
            )
            .object(
                Object::torus(12, 8, 0.3)
                    .material("a \"quoted\" name")
                    .scale(0.5),
            )
            .object(
                Object::cube()
                    .rotate([10.0, 20.0, 30.0])
                    .translate([1.0, 0.0, 0.0]),
            );
        let scene = built.build().unwrap();
        let s = &scene.inner;
        assert_eq!((s.image.width, s.image.height), (40, 30));
        assert_eq!(s.image.background, [0.1, 0.2, 0.3, 1.0]);
        assert_eq!(s.lights.len(), 2);
        assert_eq!(s.lights[0].cutoff, 30.0);
        assert_eq!(s.lights[0].exponent, 4.0);
        assert_eq!(s.materials[0].0, "a \"quoted\" name");
        assert_eq!(s.objects.len(), 2);
        assert!(s.lighting.local_viewer && s.lighting.two_sided);
        // The same text through the file loader is the same scene.
        let again = Scene::from_toml(&built.to_toml()).unwrap();
        let mut model = Device::cpu();
        assert_eq!(model.render(&scene).unwrap(), model.render(&again).unwrap());
    }

    #[test]
    fn a_bad_value_is_refused_by_its_key() {
        let e = Scene::builder()
            .material("m", Material::new().shininess(f32::NAN))
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("SceneBuilder:"), "{e}");
        assert!(e.contains("material.m.shininess"), "{e}");
        let e = Scene::builder()
            .light(Light::spot([0.0; 3], [0.0, -1.0, 0.0], 120.0))
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("light[0].cutoff"), "{e}");
        let e = Scene::builder()
            .object(Object::sphere(8, 8).material("none"))
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("no material named `none`"), "{e}");
        assert!(Scene::default().with_size(0, 10).is_err());
    }
}
