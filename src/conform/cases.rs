//! The conformance suite, generated from the tables below: each group is a loop over a few
//! parameters, and each case is a complete scene file (print one with `litmus conform --show`),
//! a compare method, and what it needs of the device.

use super::Method;
use super::selftest::{self, SelfTest};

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

fn lighting_cases(out: &mut Vec<Case>) {
    let terms = [
        (
            "emissive",
            "[material.m]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nemission = [0.35, 0.6, 0.2]\n",
        ),
        (
            "ambient",
            "[material.m]\nambient = [0.6, 0.4, 0.3]\ndiffuse = [0, 0, 0]\n",
        ),
        (
            "diffuse",
            "[material.m]\nambient = [0, 0, 0]\ndiffuse = [0.7, 0.45, 0.3]\n",
        ),
        (
            "specular",
            "[material.m]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nspecular = [0.9, 0.9, 0.9]\nshininess = 20.0\n",
        ),
        (
            "all",
            "[material.m]\nambient = [0.2, 0.15, 0.1]\ndiffuse = [0.7, 0.45, 0.3]\nspecular = [0.8, 0.8, 0.8]\nemission = [0.05, 0.02, 0.0]\nshininess = 24.0\n",
        ),
    ];
    for (term, material) in terms {
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.term.{term}.{mode}"),
                mode,
                "",
                KEY_LIGHT,
                material,
                SPHERE,
            ));
        }
    }
    for angle in [0, 30, 60, 89] {
        let a = (angle as f32).to_radians();
        let light = format!(
            "[[light]]\ntype = \"directional\"\ndirection = [0.0, {:.6}, {:.6}]\n",
            -a.sin(),
            -a.cos()
        );
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.directional.angle_{angle}.{mode}"),
                mode,
                "",
                &light,
                MATERIAL,
                SPHERE,
            ));
        }
    }
    for (tag, k) in [
        ("constant", "[2.0, 0.0, 0.0]"),
        ("linear", "[0.0, 0.5, 0.0]"),
        ("quadratic", "[0.0, 0.0, 0.25]"),
        ("mixed", "[0.5, 0.2, 0.05]"),
    ] {
        let light =
            format!("[[light]]\ntype = \"point\"\nposition = [1.0, 1.0, 2.0]\nattenuation = {k}\n");
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.point.attenuation_{tag}.{mode}"),
                mode,
                "",
                &light,
                MATERIAL,
                SPHERE,
            ));
        }
    }
    for d in ["1.5", "2", "3", "5"] {
        let light = format!(
            "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, {d}]\nattenuation = [0.2, 0.1, 0.1]\n"
        );
        for mode in MODES {
            out.push(lit(
                format!(
                    "litmus.lighting.point.distance_{}.{mode}",
                    d.replace('.', "_")
                ),
                mode,
                "",
                &light,
                MATERIAL,
                SPHERE,
            ));
        }
    }
    // Spots shine straight at a quad facing the camera: the cone's footprint is a disc.
    let quad = "[[object]]\nmesh = { plane = { divisions = 12 } }\nmaterial = \"m\"\nrotate = [90, 0, 0]\nscale = 2.0\n";
    for cutoff in [5, 10, 20, 30, 45, 60, 90] {
        let light = format!(
            "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.0]\ndirection = [0.0, 0.0, -1.0]\ncutoff = {cutoff}.0\n"
        );
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.spot.cutoff_{cutoff}.{mode}"),
                mode,
                "",
                &light,
                MATERIAL,
                quad,
            ));
        }
    }
    // The spot aimed past the quad's centre: the cone's edge crosses it.
    for off in [0, 15, 30] {
        let a = (off as f32).to_radians();
        let light = format!(
            "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.0]\ndirection = [{:.6}, 0.0, {:.6}]\ncutoff = 20.0\nexponent = 2.0\n",
            a.sin(),
            -a.cos()
        );
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.spot.off_axis_{off}.{mode}"),
                mode,
                "",
                &light,
                MATERIAL,
                quad,
            ));
        }
    }
    for exponent in [0, 1, 4, 16, 64, 128] {
        let light = format!(
            "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.5]\ndirection = [0.0, 0.0, -1.0]\ncutoff = 50.0\nexponent = {exponent}.0\n"
        );
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.spot.exponent_{exponent}.{mode}"),
                mode,
                "",
                &light,
                MATERIAL,
                quad,
            ));
        }
    }
    for s in [0, 1, 2, 5, 10, 20, 50, 100, 128] {
        let material = format!(
            "[material.m]\nambient = [0.1, 0.1, 0.1]\ndiffuse = [0.5, 0.3, 0.2]\nspecular = [0.9, 0.9, 0.9]\nshininess = {s}.0\n"
        );
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.shininess.s_{s}.{mode}"),
                mode,
                "",
                KEY_LIGHT,
                &material,
                SPHERE,
            ));
        }
    }
    for (viewer, flag) in [("local", "true"), ("infinite", "false")] {
        for kind in ["directional", "point", "spot"] {
            for mode in MODES {
                let extra = format!("local_viewer = {flag}\n");
                out.push(lit(
                    format!("litmus.lighting.viewer.{viewer}.{kind}.{mode}"),
                    mode,
                    &extra,
                    light_of(kind),
                    MATERIAL,
                    SPHERE,
                ));
            }
        }
    }
    // The camera inside a large sphere sees its back faces; the lights are inside too.
    let inside = "[[object]]\nmesh = { sphere = { stacks = 16, slices = 32 } }\nmaterial = \"m\"\nscale = 6.0\n";
    for (sided, flag) in [("off", "false"), ("on", "true")] {
        for kind in ["directional", "point", "spot"] {
            for mode in MODES {
                let extra = format!("two_sided = {flag}\n");
                let light = light_of(kind).replace(
                    "direction = [-0.4, -0.5, -0.77]",
                    "direction = [0.4, 0.5, 0.77]",
                );
                out.push(lit(
                    format!("litmus.lighting.two_sided.{sided}.{kind}.{mode}"),
                    mode,
                    &extra,
                    &light,
                    MATERIAL,
                    inside,
                ));
            }
        }
    }
    for count in [1, 2, 4, 8, 16] {
        let mut lights = String::new();
        for i in 0..count {
            let a = std::f32::consts::TAU * i as f32 / count as f32;
            let (s, c) = a.sin_cos();
            let color = format!(
                "diffuse = [{:.3}, {:.3}, {:.3}]\nspecular = [0.3, 0.3, 0.3]\n",
                0.3 + 0.2 * c.abs(),
                0.25,
                0.3 + 0.2 * s.abs()
            );
            lights += &match i % 3 {
                0 => format!(
                    "[[light]]\ntype = \"directional\"\ndirection = [{:.4}, -0.5, {:.4}]\n{color}",
                    -c * 0.6,
                    -0.6 - 0.2 * s
                ),
                1 => format!(
                    "[[light]]\ntype = \"point\"\nposition = [{:.4}, 1.5, {:.4}]\nattenuation = [1.0, 0.1, 0.02]\n{color}",
                    2.5 * c,
                    2.5 + s
                ),
                _ => format!(
                    "[[light]]\ntype = \"spot\"\nposition = [{:.4}, 2.5, 2.5]\ndirection = [{:.4}, -0.7, -0.7]\ncutoff = 35.0\nexponent = 4.0\n{color}",
                    c,
                    -c * 0.3
                ),
            };
        }
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.lights.count_{count}.{mode}"),
                mode,
                "",
                &lights,
                MATERIAL,
                SPHERE,
            ));
        }
    }
    for (tag, c) in [
        ("red", "[1.0, 0.1, 0.1]"),
        ("green", "[0.1, 1.0, 0.1]"),
        ("blue", "[0.1, 0.1, 1.0]"),
        ("white", "[1.0, 1.0, 1.0]"),
    ] {
        let light =
            format!("{KEY_LIGHT}diffuse = {c}\nspecular = {c}\nambient = [0.05, 0.05, 0.05]\n");
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.color.{tag}.{mode}"),
                mode,
                "",
                &light,
                MATERIAL,
                SPHERE,
            ));
        }
    }
    for (tag, g) in [("0", "0.0"), ("0_25", "0.25"), ("0_5", "0.5"), ("1", "1.0")] {
        for mode in MODES {
            let scene = format!(
                "{IMAGE}{CAMERA}[lighting]\nshading = \"{mode}\"\nglobal_ambient = [{g}, {g}, {g}]\n{KEY_LIGHT}{MATERIAL}{SPHERE}"
            );
            out.push(case(
                format!("litmus.lighting.global_ambient.{tag}.{mode}"),
                scene,
                Method::Threshold(2),
            ));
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

fn raster_cases(out: &mut Vec<Case>) {
    for n in [8, 16, 32] {
        for (jt, jitter) in [("0", 0.0), ("1", 1.0)] {
            out.push(window_case(
                format!("litmus.raster.shared_edge.grid_{n}.jitter_{jt}"),
                80,
                80,
                &grid(4.0, 4.0, 70.0, n, jitter * 70.0 / n as f32 * 0.4),
                Method::Exact,
            ));
        }
    }
    let slivers: [(&str, Vec<Tri>); 3] = [
        (
            "horizontal",
            vec![
                [(1.0, 3.2), (1.0, 3.6), (79.0, 3.9)],
                [(2.0, 30.5), (2.0, 30.55), (78.0, 30.5)],
            ],
        ),
        (
            "vertical",
            vec![
                [(5.3, 1.0), (5.6, 1.0), (5.9, 59.0)],
                [(40.5, 2.0), (40.52, 2.0), (40.5, 58.0)],
            ],
        ),
        (
            "diagonal",
            vec![
                [(8.0, 8.0), (8.3, 8.1), (70.0, 55.0)],
                [(70.0, 5.0), (70.2, 5.2), (10.0, 50.0)],
            ],
        ),
    ];
    for (tag, tris) in slivers {
        out.push(window_case(
            format!("litmus.raster.sliver.{tag}"),
            80,
            60,
            &tris,
            Method::Exact,
        ));
    }
    let sub = |dx: f32, dy: f32, s: f32| -> Vec<Tri> {
        (0..40)
            .map(|i| {
                let x = 2.0 + (i % 10) as f32 * 7.0 + dx;
                let y = 3.0 + (i / 10) as f32 * 12.0 + dy;
                [(x, y), (x, y + s), (x + s, y)]
            })
            .collect()
    };
    for (tag, tris) in [
        ("centred", sub(0.3, 0.3, 0.5)),
        ("between_centres", sub(0.6, 0.6, 0.3)),
        ("on_edges", sub(0.5, 0.5, 0.25)),
    ] {
        out.push(window_case(
            format!("litmus.raster.subpixel.{tag}"),
            80,
            60,
            &tris,
            Method::Exact,
        ));
    }
    for n in [8, 37] {
        let ring: Vec<(f32, f32)> = (0..n)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / n as f32;
                (32.0 + 27.3 * a.cos(), 32.0 + 27.3 * a.sin())
            })
            .collect();
        let tris: Vec<Tri> = (0..n)
            .map(|i| [(32.0, 32.0), ring[(i + 1) % n], ring[i]])
            .collect();
        out.push(window_case(
            format!("litmus.raster.fan.n_{n}"),
            64,
            64,
            &tris,
            Method::Exact,
        ));
    }
    for (tag, big) in [("1e3", 1.0e3f32), ("1e4", 1.0e4), ("1e6", 1.0e6)] {
        let tris = [
            [(-big, -big), (-big, 2.0 * big), (3.0 * big, -big)],
            [(25.0, -big), (26.0, big), (70.0, 20.0)],
        ];
        out.push(window_case(
            format!("litmus.raster.huge.{tag}"),
            50,
            40,
            &tris,
            Method::Exact,
        ));
    }
    for (w, h) in [
        (1, 1),
        (1, 7),
        (13, 1),
        (97, 61),
        (257, 129),
        (640, 480),
        (16384, 1),
        (32768, 1),
    ] {
        let tris = grid(-0.3, -0.2, w.max(h) as f32 + 0.7, 4, 0.0);
        out.push(window_case(
            format!("litmus.raster.size.{w}x{h}"),
            w,
            h,
            &tris,
            Method::Exact,
        ));
    }
    // Where edges land: a quad and a triangle with edges at fractional positions, well inside a
    // 640x480 image. A vertex off by a third of a pixel moves whole columns and rows of
    // coverage, beyond any driver's snapping freedom (docs/conformance.md, "Sensitivity").
    let (l, r, t, b) = (100.37f32, 500.81f32, 80.23f32, 400.66f32);
    let tris = [
        [(l, t), (l, b), (r, b)],
        [(l, t), (r, b), (r, t)],
        [(540.2, 30.9), (610.45, 450.1), (520.6, 460.3)],
    ];
    out.push(window_case(
        "litmus.raster.position.edges_640x480".into(),
        640,
        480,
        &tris,
        Method::Exact,
    ));
    // Geometry crossing each of the six clip planes, lit.
    let clips = [
        (
            "left",
            "[camera]\neye = [0, 0, 4]\n",
            "translate = [-2.2, 0, 0]\n",
        ),
        (
            "right",
            "[camera]\neye = [0, 0, 4]\n",
            "translate = [2.2, 0, 0]\n",
        ),
        (
            "top",
            "[camera]\neye = [0, 0, 4]\n",
            "translate = [0, 1.6, 0]\n",
        ),
        (
            "bottom",
            "[camera]\neye = [0, 0, 4]\n",
            "translate = [0, -1.6, 0]\n",
        ),
        ("near", "[camera]\neye = [0, 0, 4]\nnear = 3.2\n", ""),
        ("far", "[camera]\neye = [0, 0, 4]\nfar = 3.6\n", ""),
    ];
    for (plane, camera, place) in clips {
        for mode in MODES {
            let scene = format!(
                "{IMAGE}{camera}{}{}{MATERIAL}[[object]]\nmesh = {{ sphere = {{ stacks = 16, slices = 32 }} }}\nmaterial = \"m\"\n{place}",
                lighting(mode, "two_sided = true\n"),
                light_of("point")
            );
            out.push(case(
                format!("litmus.raster.clip.{plane}.{mode}"),
                scene,
                Method::Threshold(2),
            ));
        }
    }
    // Depth: nearer objects win whatever the order they are drawn in; intersecting surfaces
    // meet along a curve where rounding may choose either, within a pixel.
    let near = "[[object]]\nmesh = { cube = {} }\nmaterial = \"m\"\ntranslate = [0.3, 0.2, 1.0]\nscale = 0.5\n";
    let far = "[[object]]\nmesh = { sphere = { stacks = 16, slices = 32 } }\nmaterial = \"n\"\n";
    let second =
        "[material.n]\ndiffuse = [0.2, 0.5, 0.8]\nspecular = [0.5, 0.5, 0.5]\nshininess = 10\n";
    let depth = [
        (
            "front_to_back",
            format!("{near}{far}"),
            Method::Threshold(2),
        ),
        (
            "back_to_front",
            format!("{far}{near}"),
            Method::Threshold(2),
        ),
        (
            "intersecting",
            format!(
                "{far}[[object]]\nmesh = {{ sphere = {{ stacks = 16, slices = 32 }} }}\nmaterial = \"n\"\ntranslate = [0.8, 0.3, 0.2]\nscale = 0.8\n"
            ),
            Method::PositionDeviation {
                threshold: 2,
                radius: 1,
            },
        ),
        (
            "nested",
            format!(
                "{far}[[object]]\nmesh = {{ cube = {{}} }}\nmaterial = \"n\"\nscale = 0.85\nrotate = [30, 30, 0]\n"
            ),
            Method::PositionDeviation {
                threshold: 2,
                radius: 1,
            },
        ),
    ];
    for (tag, objects, method) in depth {
        for mode in MODES {
            let mut c = lit(
                format!("litmus.raster.depth.{tag}.{mode}"),
                mode,
                "",
                KEY_LIGHT,
                &format!("{MATERIAL}{second}"),
                &objects,
            );
            c.method = method;
            out.push(c);
        }
    }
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
