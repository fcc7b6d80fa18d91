//! A `Scene` written back as a scene file (`litmus view`'s `S`): every value the renderer uses,
//! so `litmus render` of the file draws the same frame. Numbers are written as the f64 of their
//! f32 (`0.10000000149011612`), which reads back to the very same f32; the format's reader
//! (format.rs) is the other half, and the tests read every written file back.

use std::fmt::Write;
use std::path::Path;

use super::{Color, LightKind, MeshSource, Projection, Scene};

/// A number that reads back to exactly `x` (NaN and the infinities as TOML spells them, for the
/// reader to refuse by name).
pub(crate) fn num(x: f32) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    let s = format!("{}", x as f64);
    // TOML floats need a point (or an exponent).
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("nan") {
        s
    } else {
        format!("{s}.0")
    }
}

/// A TOML array of numbers.
pub(crate) fn list(v: &[f32]) -> String {
    let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn color(c: &Color) -> String {
    list(c)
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

/// The scene as a scene file. OBJ meshes are named by `mesh_path`'s answer (an absolute path,
/// so the file can be read from anywhere). The animation and `[expect]` are not written: the
/// file holds the one frame shown.
pub fn to_toml(scene: &Scene, header: &str, mesh_path: impl Fn(&Path) -> String) -> String {
    let mut t = String::new();
    for line in header.lines() {
        let _ = writeln!(t, "# {line}");
    }
    let i = &scene.image;
    let _ = writeln!(
        t,
        "\n[image]\nwidth = {}\nheight = {}\nbackground = {}",
        i.width,
        i.height,
        color(&i.background)
    );
    let c = &scene.camera;
    let _ = writeln!(
        t,
        "\n[camera]\neye = {}\ntarget = {}\nup = {}",
        vec3(c.eye),
        vec3(c.target),
        vec3(c.up)
    );
    match c.projection {
        Projection::Perspective { fov_y } => {
            let _ = writeln!(t, "fov_y = {}", num(fov_y));
        }
        Projection::Orthographic { height } => {
            let _ = writeln!(t, "ortho_height = {}", num(height));
        }
    }
    let _ = writeln!(t, "near = {}\nfar = {}", num(c.near), num(c.far));
    let l = &scene.lighting;
    let _ = writeln!(
        t,
        "\n[lighting]\nshading = {}\ninterpolation = {}\nglobal_ambient = {}\nlocal_viewer = {}\ntwo_sided = {}",
        string(l.shading.name()),
        string(l.interpolation.name()),
        color(&l.global_ambient),
        l.local_viewer,
        l.two_sided
    );
    for light in &scene.lights {
        write_light(&mut t, light);
    }
    for (name, m) in &scene.materials {
        let _ = writeln!(
            t,
            "\n[material.{}]\nambient = {}\ndiffuse = {}\nspecular = {}\nemission = {}\nshininess = {}",
            string(name),
            color(&m.ambient),
            color(&m.diffuse),
            color(&m.specular),
            color(&m.emission),
            num(m.shininess)
        );
    }
    for o in &scene.objects {
        write_object(&mut t, o, &scene.base_dir, &mesh_path);
    }
    t
}

/// One `[[light]]` table: the keys its kind takes.
fn write_light(t: &mut String, light: &super::Light) {
    let _ = writeln!(t, "\n[[light]]\ntype = {}", string(light.kind.name()));
    if matches!(light.kind, LightKind::Directional | LightKind::Spot) {
        let _ = writeln!(t, "direction = {}", vec3(light.direction));
    }
    if matches!(light.kind, LightKind::Point | LightKind::Spot) {
        let _ = writeln!(
            t,
            "position = {}\nattenuation = {}",
            vec3(light.position),
            list(&light.attenuation)
        );
    }
    if light.kind == LightKind::Spot {
        let _ = writeln!(
            t,
            "cutoff = {}\nexponent = {}",
            num(light.cutoff),
            num(light.exponent)
        );
    }
    let _ = writeln!(
        t,
        "ambient = {}\ndiffuse = {}\nspecular = {}",
        color(&light.ambient),
        color(&light.diffuse),
        color(&light.specular)
    );
}

/// One `[[object]]` table; an OBJ mesh named by `mesh_path`.
fn write_object(
    t: &mut String,
    o: &super::Object,
    base_dir: &Path,
    mesh_path: &impl Fn(&Path) -> String,
) {
    let mesh = match &o.mesh {
        MeshSource::Obj(p) => string(&mesh_path(&base_dir.join(p))),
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
    let _ = writeln!(t, "\n[[object]]\nmesh = {mesh}");
    if let Some(m) = &o.material {
        let _ = writeln!(t, "material = {}", string(m));
    }
    let _ = writeln!(
        t,
        "translate = {}\nrotate = {}\nscale = {}",
        vec3(o.translate),
        vec3(o.rotate),
        vec3(o.scale)
    );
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
}
