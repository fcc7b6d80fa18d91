//! A `Scene` written back as a scene file (`litmus view`'s `S`): every value the renderer uses,
//! so `litmus render` of the file draws the same frame. Numbers are written as the f64 of their
//! f32 (`0.10000000149011612`), which reads back to the very same f32; the format's reader
//! (format.rs) is the other half, and the tests read every written file back.

use std::fmt::Write;
use std::path::Path;

use crate::error::Result;

use super::expect::{Expect, Method};
use super::{
    Camera, Color, ImageDesc, Light, LightKind, Lighting, Material, MeshSource, Object, Projection,
    Scene,
};

/// A number that reads back to exactly `x`: the shortest decimal that does (`0.1`), or where
/// the reader's f64 step would round that differently, the f64 of the f32 (NaN and the
/// infinities as TOML spells them, for the reader to refuse by name).
pub(crate) fn num(x: f32) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    let short = format!("{x:?}");
    let s = if short.parse::<f64>().is_ok_and(|back| back as f32 == x) {
        short
    } else {
        format!("{}", x as f64)
    };
    // TOML floats need a point (or an exponent).
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("nan") {
        s
    } else {
        format!("{s}.0")
    }
}

/// What `x` written with `places` decimals reads back as (`rounded(0.12345, 3)` is 0.123 as
/// an f32): the values of tables that were once spelled that way, and the fuzz reducer's
/// rounding.
pub(crate) fn rounded(x: f64, places: usize) -> f32 {
    format!("{x:.places$}")
        .parse::<f64>()
        .map_or(x as f32, |v| v as f32)
}

/// A TOML array of numbers.
pub(crate) fn list(v: &[f32]) -> String {
    let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// A color: RGB when its alpha is the reader's default of 1.
fn color(c: &Color) -> String {
    if c[3] == 1.0 { list(&c[..3]) } else { list(c) }
}

fn vec3(v: glam::Vec3) -> String {
    list(&v.to_array())
}

/// A TOML basic string.
pub(crate) fn string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `scene` as the reader reads its file: checked, defaulted and normalized as a scene file is,
/// its OBJ files resolved against `base_dir`. How scenes made in code (the builder, the
/// built-in cases, the gallery) are checked: the reader is the one place that knows the rules.
pub(crate) fn read_back(scene: &Scene, file: &str, base_dir: std::path::PathBuf) -> Result<Scene> {
    let text = write(scene, "", Keys::Changed, |p| p.display().to_string());
    super::format::parse_str(&text, file, base_dir)
}

/// A table key: bare where TOML allows (`brass`), quoted otherwise (`"a b"`).
fn key(name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare { name.to_string() } else { string(name) }
}

/// Which keys a written file spells out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Keys {
    /// Every key, defaults too: the file says everything the renderer uses, whatever later
    /// defaults become (`litmus view`'s saves).
    All,
    /// The keys whose values differ from the defaults (scene/mod.rs): the file a person reads
    /// (`conform --show`, a fuzz finding, a built scene).
    Changed,
}

/// The tables being written: `key = value` lines, those equal to their default left out when
/// only the changed keys are asked for.
struct Out {
    text: String,
    keys: Keys,
}

impl Out {
    fn table(&mut self, header: &str) {
        let _ = write!(self.text, "\n{header}\n");
    }

    /// `key = value`, unless only changed keys are written and it is spelled as the default
    /// is (by its spelling, so -0.0 is not 0.0: the file reads back to the very value).
    fn key<T>(&mut self, key: &str, value: T, default: T, spell: impl Fn(&T) -> String) {
        let written = spell(&value);
        if self.keys == Keys::All || written != spell(&default) {
            let _ = writeln!(self.text, "{key} = {written}");
        }
    }

    fn always(&mut self, key: &str, value: String) {
        let _ = writeln!(self.text, "{key} = {value}");
    }
}

/// The scene as a scene file, every key written. OBJ meshes and reference images are named by
/// `path`'s answer (an absolute path, so the file can be read from anywhere). The animation is
/// not written: the file holds the one frame shown.
pub(crate) fn to_toml(scene: &Scene, header: &str, path: impl Fn(&Path) -> String) -> String {
    write(scene, header, Keys::All, path)
}

/// The scene as a scene file, with `keys` as asked; the header's lines as comments. The
/// `[expect]` table is written when the scene has one.
pub(crate) fn write(
    scene: &Scene,
    header: &str,
    keys: Keys,
    path: impl Fn(&Path) -> String,
) -> String {
    let mut t = Out {
        text: String::new(),
        keys,
    };
    for line in header.lines() {
        let _ = writeln!(t.text, "# {line}");
    }
    let (i, di) = (&scene.image, ImageDesc::default());
    t.table("[image]");
    t.always("width", i.width.to_string());
    t.always("height", i.height.to_string());
    t.key("background", i.background, di.background, color);
    let (c, dc) = (&scene.camera, Camera::default());
    t.table("[camera]");
    t.key("eye", c.eye, dc.eye, |v| vec3(*v));
    t.key("target", c.target, dc.target, |v| vec3(*v));
    t.key("up", c.up, dc.up, |v| vec3(*v));
    match c.projection {
        Projection::Perspective { fov_y } => {
            let default = match dc.projection {
                Projection::Perspective { fov_y } => fov_y,
                Projection::Orthographic { .. } => f32::NAN,
            };
            t.key("fov_y", fov_y, default, |x| num(*x));
        }
        Projection::Orthographic { height } => t.always("ortho_height", num(height)),
    }
    t.key("near", c.near, dc.near, |x| num(*x));
    t.key("far", c.far, dc.far, |x| num(*x));
    let (l, dl) = (&scene.lighting, Lighting::default());
    t.table("[lighting]");
    t.key("shading", l.shading, dl.shading, |s| string(s.name()));
    t.key("interpolation", l.interpolation, dl.interpolation, |s| {
        string(s.name())
    });
    t.key("global_ambient", l.global_ambient, dl.global_ambient, color);
    t.key(
        "local_viewer",
        l.local_viewer,
        dl.local_viewer,
        bool::to_string,
    );
    t.key("two_sided", l.two_sided, dl.two_sided, bool::to_string);
    for light in &scene.lights {
        write_light(&mut t, light);
    }
    let dm = Material::default();
    for (name, m) in &scene.materials {
        t.table(&format!("[material.{}]", key(name)));
        t.key("ambient", m.ambient, dm.ambient, color);
        t.key("diffuse", m.diffuse, dm.diffuse, color);
        t.key("specular", m.specular, dm.specular, color);
        t.key("emission", m.emission, dm.emission, color);
        t.key("shininess", m.shininess, dm.shininess, |x| num(*x));
    }
    for o in &scene.objects {
        write_object(&mut t, o, &scene.base_dir, &path);
    }
    if let Some(e) = &scene.expect {
        write_expect(&mut t, e, &path);
    }
    t.text
}

/// One `[[light]]` table: the keys its kind takes.
fn write_light(t: &mut Out, light: &Light) {
    let d = Light::default();
    t.table("[[light]]");
    t.key("type", light.kind, d.kind, |k| string(k.name()));
    if matches!(light.kind, LightKind::Directional | LightKind::Spot) {
        t.key("direction", light.direction, d.direction, |v| vec3(*v));
    }
    if matches!(light.kind, LightKind::Point | LightKind::Spot) {
        t.key("position", light.position, d.position, |v| vec3(*v));
        t.key("attenuation", light.attenuation, d.attenuation, |a| list(a));
    }
    if light.kind == LightKind::Spot {
        t.key("cutoff", light.cutoff, d.cutoff, |x| num(*x));
        t.key("exponent", light.exponent, d.exponent, |x| num(*x));
    }
    t.key("ambient", light.ambient, d.ambient, color);
    t.key("diffuse", light.diffuse, d.diffuse, color);
    t.key("specular", light.specular, d.specular, color);
}

/// One `[[object]]` table; an OBJ mesh named by `path`.
fn write_object(t: &mut Out, o: &Object, base_dir: &Path, path: &impl Fn(&Path) -> String) {
    let mesh = match &o.mesh {
        MeshSource::Obj(p) => string(&path(&base_dir.join(p))),
        MeshSource::Sphere { stacks, slices } => {
            format!("{{ sphere = {{ stacks = {stacks}, slices = {slices} }} }}")
        }
        MeshSource::Plane { divisions } => {
            format!("{{ plane = {{ divisions = {divisions} }} }}")
        }
        MeshSource::Cube => "{ cube = {} }".to_string(),
        MeshSource::Torus {
            rings,
            sides,
            minor_radius,
        } => format!(
            "{{ torus = {{ rings = {rings}, sides = {sides}, minor_radius = {} }} }}",
            num(*minor_radius)
        ),
    };
    t.table("[[object]]");
    t.always("mesh", mesh);
    if let Some(m) = &o.material {
        t.always("material", string(m));
    }
    let d = Object::new(MeshSource::Cube);
    t.key("translate", o.translate, d.translate, |v| vec3(*v));
    t.key("rotate", o.rotate, d.rotate, |v| vec3(*v));
    // A uniform scale as one number, as people write it.
    t.key("scale", o.scale, d.scale, |v| {
        if v.x == v.y && v.x == v.z {
            num(v.x)
        } else {
            vec3(*v)
        }
    });
}

/// A compare's keys: `compare`, and `threshold` and `radius` where it takes them.
fn write_method(t: &mut Out, m: Method) {
    let name = match m {
        Method::Exact => "exact",
        Method::Threshold(_) => "threshold",
        Method::PositionDeviation { .. } => "position-deviation",
        Method::Coverage => "coverage",
    };
    t.always("compare", string(name));
    match m {
        Method::Threshold(level) => t.always("threshold", level.to_string()),
        Method::PositionDeviation { threshold, radius } => {
            t.always("threshold", threshold.to_string());
            t.always("radius", radius.to_string());
        }
        Method::Exact | Method::Coverage => {}
    }
}

/// The `[expect]` table and its `requires` and `reference`.
fn write_expect(t: &mut Out, e: &Expect, path: &impl Fn(&Path) -> String) {
    t.table("[expect]");
    if let (Some(m), None) = (e.method, &e.reference) {
        write_method(t, m);
    }
    let r = &e.requires;
    if !r.features.is_empty() || !r.limits.is_empty() || r.image_side != 0 {
        t.table("[expect.requires]");
        if !r.features.is_empty() {
            let names: Vec<String> = r.features.iter().map(|f| string(f)).collect();
            t.always("features", format!("[{}]", names.join(", ")));
        }
        if r.image_side != 0 {
            t.always("image_side", r.image_side.to_string());
        }
        if !r.limits.is_empty() {
            t.table("[expect.requires.limits]");
            for (name, least) in &r.limits {
                t.always(name, least.to_string());
            }
        }
    }
    if let Some(reference) = &e.reference {
        t.table("[expect.reference]");
        t.always("image", string(&path(&reference.path)));
        write_method(t, reference.method);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_to_the_same_f32() {
        for x in [0.1f32, 1.0, -0.0, 3.4e38, 1e-30, 0.57, 128.0, 7.2] {
            let s = num(x);
            let back: f64 = s.parse().unwrap();
            assert_eq!((back as f32).to_bits(), x.to_bits(), "{x} -> {s}");
            assert!(s.contains(['.', 'e']), "{s} is a TOML float");
        }
    }

    #[test]
    fn the_default_scene_reads_back_as_itself() {
        let scene = Scene::builtin_default();
        let text = to_toml(&scene, "a test", |p| p.display().to_string());
        let back = super::super::format::parse_str(&text, "back.toml", scene.base_dir.clone())
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back.image, scene.image);
        assert_eq!(back.camera, scene.camera);
        assert_eq!(back.lighting, scene.lighting);
        assert_eq!(back.lights, scene.lights);
        assert_eq!(back.materials, scene.materials);
        assert_eq!(back.objects, scene.objects);
        assert!(text.starts_with("# a test\n"));
    }

    #[test]
    fn the_changed_keys_and_expect_read_back_as_the_same_scene() {
        use crate::scene::expect::Requires;
        let mut scene = Scene::builtin_default();
        scene.materials.push(("a b".into(), Material::default()));
        scene.expect = Some(Expect {
            method: Some(Method::PositionDeviation {
                threshold: 3,
                radius: 1,
            }),
            requires: Requires {
                features: vec!["depthBounds".into()],
                limits: vec![("maxImageDimension2D".into(), 4096)],
                image_side: 2048,
            },
            reference: None,
        });
        let text = write(&scene, "two\nlines", Keys::Changed, |p| {
            p.display().to_string()
        });
        assert!(text.starts_with("# two\n# lines\n"), "{text}");
        // Bare keys where TOML allows, quoted otherwise; a default left out.
        assert!(text.contains("\n[material.\"a b\"]\n"), "{text}");
        assert!(text.contains("\n[material.brass]\n"), "{text}");
        assert!(
            !text.contains("\nup = "),
            "the default up is not written: {text}"
        );
        assert!(
            text.contains(
                "[expect]\ncompare = \"position-deviation\"\nthreshold = 3\nradius = 1\n"
            ),
            "{text}"
        );
        let back = super::super::format::parse_str(&text, "back.toml", scene.base_dir.clone())
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back.camera, scene.camera);
        assert_eq!(back.lighting, scene.lighting);
        assert_eq!(back.lights, scene.lights);
        // (The reader lists materials by name: TOML's tables are sorted.)
        let mut materials = scene.materials.clone();
        materials.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(back.materials, materials);
        assert_eq!(back.objects, scene.objects);
        assert_eq!(back.expect, scene.expect);
        // -0.0 is spelled, not taken for the default 0.0.
        let mut signed = Scene::default();
        signed.camera.target.x = -0.0;
        let text = write(&signed, "", Keys::Changed, |p| p.display().to_string());
        assert!(text.contains("target = [-0.0, 0.0, 0.0]"), "{text}");
    }
}
