//! The conformance suite, generated from the tables below: each group is a loop over a few
//! parameters, and each case is a complete scene file (print one with `litmus conform --show`),
//! a compare method, and what it needs of the device.

use super::Method;

mod lighting;
mod raster;
use super::selftest::{self, SelfTest};
use lighting::lighting_cases;
use raster::raster_cases;

#[derive(Clone, Debug)]
pub struct Case {
    /// Hierarchical, dot-separated, e.g. `litmus.lighting.spot.cutoff_30.gouraud`.
    pub name: String,
    /// The scene file.
    pub scene: String,
    /// Files the scene refers to (OBJ, MTL), written next to it: (file name, contents).
    pub files: Vec<(&'static str, String)>,
    pub method: Method,
    /// The largest image side the case needs (checked against maxImageDimension2D: Skip).
    pub needs_image_side: u32,
    pub selftest: Option<SelfTest>,
    /// A deadline of the case's own, when shorter than `--timeout`: only the self-test hang has
    /// one, so the runner's timeout is tested without a short limit on real cases.
    pub timeout: Option<std::time::Duration>,
    /// A user suite's case (conform --suite): its scene file and what its `[expect]` says.
    pub user: Option<super::suite::UserCase>,
    /// A probe of another case (`litmus grade`): that case's scene with its inputs changed.
    pub probe: Option<super::probe::Probe>,
}

const MODES: [&str; 3] = ["flat", "gouraud", "phong"];

const IMAGE: &str = "[image]\nwidth = 96\nheight = 72\nbackground = [0.05, 0.05, 0.1]\n";
const CAMERA: &str = "[camera]\neye = [0.0, 0.8, 4.5]\ntarget = [0.0, 0.0, 0.0]\n";
const SPHERE: &str =
    "[[object]]\nmesh = { sphere = { stacks = 16, slices = 32 } }\nmaterial = \"m\"\n";
const MATERIAL: &str = "[material.m]\nambient = [0.2, 0.15, 0.1]\ndiffuse = [0.7, 0.45, 0.3]\nspecular = [0.8, 0.8, 0.8]\nshininess = 24.0\n";
const KEY_LIGHT: &str = "[[light]]\ntype = \"directional\"\ndirection = [-0.4, -0.5, -0.77]\n";

fn lighting(shading: &str, extra: &str) -> String {
    format!("[lighting]\nshading = \"{shading}\"\nglobal_ambient = [0.15, 0.15, 0.15]\n{extra}")
}

fn case(name: String, scene: String, method: Method) -> Case {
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

fn lit(
    name: String,
    shading: &str,
    lighting_extra: &str,
    lights: &str,
    material: &str,
    objects: &str,
) -> Case {
    let scene = format!(
        "{IMAGE}{CAMERA}{}{lights}{material}{objects}",
        lighting(shading, lighting_extra)
    );
    case(name, scene, Method::Threshold(2))
}

/// A spot light, a point light and a directional light, by name.
fn light_of(kind: &str) -> &'static str {
    match kind {
        "directional" => KEY_LIGHT,
        "point" => {
            "[[light]]\ntype = \"point\"\nposition = [1.5, 2.0, 2.5]\nattenuation = [1.0, 0.05, 0.01]\n"
        }
        _ => {
            "[[light]]\ntype = \"spot\"\nposition = [0.5, 3.0, 3.0]\ndirection = [-0.12, -0.7, -0.7]\ncutoff = 25.0\nexponent = 8.0\n"
        }
    }
}

fn shading_cases(out: &mut Vec<Case>) {
    let meshes = [
        (
            "sphere",
            "mesh = { sphere = { stacks = 10, slices = 20 } }\n",
        ),
        (
            "torus",
            "mesh = { torus = { rings = 24, sides = 12, minor_radius = 0.35 } }\nrotate = [60, 0, 0]\n",
        ),
        (
            "cube",
            "mesh = { cube = {} }\nrotate = [25, 35, 0]\nscale = 0.8\n",
        ),
        (
            "plane",
            "mesh = { plane = { divisions = 5 } }\nrotate = [60, 20, 0]\nscale = 1.3\n",
        ),
    ];
    for mode in ["flat", "gouraud", "phong", "unlit"] {
        for interp in ["perspective", "screen"] {
            for (mesh, obj) in meshes {
                let objects = format!("[[object]]\nmaterial = \"m\"\n{obj}");
                let extra = format!("interpolation = \"{interp}\"\n");
                out.push(lit(
                    format!("litmus.shading.{mode}.{interp}.{mesh}"),
                    mode,
                    &extra,
                    light_of("point"),
                    MATERIAL,
                    &objects,
                ));
            }
        }
    }
}

const QUAD_OBJ: &str =
    "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl a\nf 1 2 3 4\n";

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
    let point = "[[light]]\ntype = \"point\"\nposition = [0.3, 0.4, 1.5]\n";
    for (tag, mtl) in mtls {
        let scene = format!(
            "{IMAGE}[camera]\neye = [0, 0, 3]\n{}{point}[[object]]\nmesh = \"quad.obj\"\n",
            lighting("phong", "")
        );
        let mut c = case(
            format!("litmus.material.mtl.{tag}.phong"),
            scene,
            Method::Threshold(2),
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
    for (tag, obj) in objs {
        for mode in MODES {
            let scene = format!(
                "{IMAGE}[camera]\neye = [1.2, 1.5, 3.5]\n{}{KEY_LIGHT}[[object]]\nmesh = \"shape.obj\"\nrotate = [0, 20, 0]\n",
                lighting(mode, "")
            );
            let mut c = case(
                format!("litmus.material.obj.{tag}.{mode}"),
                scene,
                Method::Threshold(2),
            );
            c.files = vec![("shape.obj", obj.clone()), ("m.mtl", mtl.to_string())];
            out.push(c);
        }
    }
}

/// A triangle in window coordinates.
type Tri = [(f32, f32); 3];

/// Triangles given in window coordinates (pixels, y down), drawn unlit through an orthographic
/// camera that maps world x, y onto the image. As an OBJ file, so it is an ordinary scene.
fn window_scene(width: u32, height: u32, tris: &[Tri], shading: &str) -> (String, String) {
    let mut obj = String::new();
    for (i, t) in tris.iter().enumerate() {
        for (x, y) in t {
            obj += &format!("v {x} {y} 0\n");
        }
        obj += &format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    let (cx, cy) = (width as f32 / 2.0, height as f32 / 2.0);
    let scene = format!(
        "[image]\nwidth = {width}\nheight = {height}\nbackground = [0.05, 0.05, 0.1]\n\
         [camera]\neye = [{cx}, {cy}, -10.0]\ntarget = [{cx}, {cy}, 0.0]\nup = [0.0, -1.0, 0.0]\northo_height = {height}.0\n\
         [lighting]\nshading = \"{shading}\"\ntwo_sided = true\n\
         [[light]]\ndirection = [0.0, 0.0, 1.0]\n\
         [material.m]\ndiffuse = [0.9, 0.6, 0.3]\n\
         [[object]]\nmesh = \"tris.obj\"\nmaterial = \"m\"\n"
    );
    (scene, obj)
}

fn window_case(name: String, w: u32, h: u32, tris: &[Tri], method: Method) -> Case {
    let (scene, obj) = window_scene(w, h, tris, "unlit");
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
    let bug = include_str!("../../examples/bugs/lavapipe-noperspective-clip.toml");
    out.push(case(
        "litmus.bug.noperspective_clip.near".into(),
        bug.to_string(),
        Method::Threshold(2),
    ));
    let borders = bug
        .replace("eye = [0.0, 0.3, 3.0]", "eye = [0.0, 2.0, 3.0]")
        .replace("near = 0.5", "near = 0.1");
    out.push(case(
        "litmus.bug.noperspective_clip.borders".into(),
        borders,
        Method::Threshold(2),
    ));
}

/// The built-in cases and those of the user's suites (`--suite`), sorted by name; without
/// `builtin`, the suites' alone. `blessing`: references may be missing (about to be written).
pub fn collect(
    suites: &[std::path::PathBuf],
    builtin: bool,
    blessing: bool,
) -> crate::Result<Vec<Case>> {
    let mut out = if builtin { all() } else { Vec::new() };
    out.extend(super::suite::load(suites, blessing)?);
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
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

    /// The case's scene, read as the worker renders it: a built-in case's files written to
    /// `scratch` beside it, a user case's file from its own folder.
    pub fn load(&self, scratch: &std::path::Path) -> crate::Result<crate::scene::Scene> {
        use crate::error::Error;
        if let Some(u) = &self.user {
            return super::suite::read_scene(&u.file, &u.suite);
        }
        let dir = scratch.join(&self.name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| Error::runtime(format!("{}: {e}", dir.display())))?;
        for (file, text) in &self.files {
            std::fs::write(dir.join(file), text)
                .map_err(|e| Error::runtime(format!("{}: {e}", dir.join(file).display())))?;
        }
        crate::scene::format::parse_str(&self.scene, &self.name, dir)
    }
}

/// Every built-in case, sorted by name.
pub fn all() -> Vec<Case> {
    let mut out = Vec::new();
    lighting_cases(&mut out);
    shading_cases(&mut out);
    material_cases(&mut out);
    raster_cases(&mut out);
    bug_cases(&mut out);
    if selftest::enabled() {
        // They take an ordinary Phong sphere case's scene and method.
        let scene = format!(
            "{IMAGE}{CAMERA}{}{KEY_LIGHT}{MATERIAL}{SPHERE}",
            lighting("phong", "")
        );
        out.extend(selftest::cases(&case(
            String::new(),
            scene,
            Method::Threshold(2),
        )));
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}
