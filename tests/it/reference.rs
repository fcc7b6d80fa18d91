//! An independent reference for the lighting model: closed-form values from the lecture's
//! formulas, computed here in f64 without calling litmus's model code (src/model), checked on
//! both backends (the Vulkan device under validation, and the CPU model) to within 1 level.
//!
//! The set-up of most cases: a plane turned to face the camera (n = +Z), filling an
//! orthographic view 4 units high from the eye at (0, 0, 5), so pixel (px, py) of the 64x64
//! image shows the world point ((px + 0.5 - 32) / 16, (32 - py - 0.5) / 16, 0). Phong shading
//! evaluates the model at that point with n exactly +Z.
//!
//!     color = e_mat + a_global * a_mat
//!           + sum_i att_i * spot_i * (a_i * a_mat + max(n.l, 0) * d_i * d_mat
//!                                    + f_i * max(n.h, 0)^S * s_i * s_mat)

use crate::common;

use litmus::pixels::Rgba8;

const SIZE: u32 = 64;
/// World units per pixel: ortho height 4 over 64 pixels.
const UNIT: f64 = 4.0 / 64.0;
const EYE_Z: f64 = 5.0;

type Rgb = [f64; 3];

/// The world point pixel (px, py) shows on the plane z = 0.
fn world(px: u32, py: u32) -> (f64, f64) {
    (
        (px as f64 + 0.5 - SIZE as f64 / 2.0) * UNIT,
        (SIZE as f64 / 2.0 - py as f64 - 0.5) * UNIT,
    )
}

/// The facing plane under `lights` (TOML `[[light]]` tables) with `material` and `lighting`
/// lines, `shading` as given.
fn plane_scene(shading: &str, lighting: &str, lights: &str, material: &str) -> String {
    format!(
        "[image]\nwidth = {SIZE}\nheight = {SIZE}\nbackground = [0, 0, 0, 1]\n\
         [camera]\neye = [0, 0, {EYE_Z}]\ntarget = [0, 0, 0]\northo_height = 4.0\n\
         [lighting]\nshading = \"{shading}\"\n{lighting}\n\
         {lights}\n\
         [material.m]\n{material}\n\
         [[object]]\nmesh = {{ plane = {{ divisions = 8 }} }}\nmaterial = \"m\"\nrotate = [90, 0, 0]\nscale = 3.0\n"
    )
}

/// Both backends' images of a scene: (name, image).
fn both(scene: &str) -> [(&'static str, Rgba8); 2] {
    let p = common::prepared(scene);
    [
        ("gpu", common::render_prepared(&p)),
        ("cpu", litmus::cpu::render(&p)),
    ]
}

fn level(x: f64) -> i32 {
    (x.clamp(0.0, 1.0) * 255.0).round() as i32
}

/// Pixel (px, py) of every backend within 1 level of `expected` in each channel.
fn assert_pixel(images: &[(&str, Rgba8)], px: u32, py: u32, expected: Rgb, what: &str) {
    for (backend, img) in images {
        let got = img.get(px, py);
        for k in 0..3 {
            assert!(
                (got[k] as i32 - level(expected[k])).abs() <= 1,
                "{what}: {backend} pixel ({px}, {py}) channel {k} is {}, the closed form gives {:.5} = level {}",
                got[k],
                expected[k],
                level(expected[k])
            );
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// Pixels spread over the image (centre, halfway out, near the corners).
const PROBES: [(u32, u32); 7] = [
    (32, 32),
    (16, 16),
    (48, 20),
    (8, 56),
    (60, 4),
    (40, 44),
    (2, 30),
];

/// A point light at height h above the plane: n.l = h / d and att = 1 / (k0 + k1 d + k2 d^2),
/// each attenuation coefficient alone, then together; diffuse and global ambient only.
#[test]
fn point_light_over_a_plane_follows_the_cosine_law_and_each_attenuation_coefficient() {
    let (lx, ly, h) = (0.5, -0.25, 1.5);
    let (a_g, a_m, d_l, d_m) = (0.1, 0.5, [1.0, 0.8, 0.6], [0.9, 0.7, 0.5]);
    for (k0, k1, k2) in [
        (1.0, 0.0, 0.0),
        (2.0, 0.0, 0.0),
        (0.0, 0.5, 0.0),
        (0.0, 0.0, 0.25),
        (0.5, 0.25, 0.125),
    ] {
        let scene = plane_scene(
            "phong",
            &format!("global_ambient = [{a_g}, {a_g}, {a_g}]"),
            &format!(
                "[[light]]\ntype = \"point\"\nposition = [{lx}, {ly}, {h}]\nattenuation = [{k0}, {k1}, {k2}]\n\
                 diffuse = [{}, {}, {}]\nspecular = [0, 0, 0]",
                d_l[0], d_l[1], d_l[2]
            ),
            &format!(
                "ambient = [{a_m}, {a_m}, {a_m}]\ndiffuse = [{}, {}, {}]",
                d_m[0], d_m[1], d_m[2]
            ),
        );
        let images = both(&scene);
        for (px, py) in PROBES {
            let (x, y) = world(px, py);
            let d = ((lx - x).powi(2) + (ly - y).powi(2) + h * h).sqrt();
            let n_dot_l = h / d;
            let att = 1.0 / (k0 + k1 * d + k2 * d * d);
            let expected = [0, 1, 2].map(|k| a_g * a_m + att * n_dot_l * d_l[k] * d_m[k]);
            assert_pixel(
                &images,
                px,
                py,
                expected,
                &format!("attenuation [{k0}, {k1}, {k2}]"),
            );
        }
    }
}

/// A spot light straight above the plane, pointing down: at distance r from its foot the angle
/// to its axis is atan(r / h); inside the cone spot = cos(angle)^exponent, outside 0 (and the
/// light's ambient goes with it). Probes 3 degrees inside and outside the cutoff pin the cone's
/// width; exponents 0 and 20 pin the falloff.
#[test]
fn spot_cone_edge_and_exponent_at_known_angles() {
    let h = 2.0;
    let (a_g, a_m, a_l, d_m) = (0.05, 0.4, 0.25, 0.8);
    for cutoff in [20.0f64, 35.0] {
        for exponent in [0.0f64, 20.0] {
            let scene = plane_scene(
                "phong",
                &format!("global_ambient = [{a_g}, {a_g}, {a_g}]"),
                &format!(
                    "[[light]]\ntype = \"spot\"\nposition = [0, 0, {h}]\ndirection = [0, 0, -1]\n\
                     cutoff = {cutoff}\nexponent = {exponent}\nambient = [{a_l}, {a_l}, {a_l}]\nspecular = [0, 0, 0]"
                ),
                &format!("ambient = [{a_m}, {a_m}, {a_m}]\ndiffuse = [{d_m}, {d_m}, {d_m}]"),
            );
            let images = both(&scene);
            // Along the row through the centre: pixel centres at x = (px + 0.5 - 32) / 16.
            for (angle, inside) in [(0.0, true), (cutoff - 3.0, true), (cutoff + 3.0, false)] {
                let r = h * f64::to_radians(angle).tan();
                // The pixel whose centre is nearest r, and its own angle.
                let px = (r / UNIT + 31.5).round() as u32;
                let (x, y) = world(px, 31);
                let d = (x * x + y * y + h * h).sqrt();
                let cos = h / d;
                assert_eq!(
                    cos >= f64::to_radians(cutoff).cos(),
                    inside,
                    "probe at {angle} degrees"
                );
                let spot = if inside { cos.powf(exponent) } else { 0.0 };
                // n.l = cos as well: the light is straight above.
                let v = a_g * a_m + spot * (a_l * a_m + cos * d_m);
                assert_pixel(
                    &images,
                    px,
                    31,
                    [v, v, v],
                    &format!("cutoff {cutoff}, exponent {exponent}, {angle} degrees off axis"),
                );
            }
        }
    }
}

/// Shininess S at a known half-vector angle: infinite viewer (v = +Z) and a directional light
/// at 2a from the normal put h at a from it, so the specular term is cos(a)^S everywhere on the
/// plane. Each S is probed at the angle where cos(a)^S = 0.75 (2a stays below 90 degrees, so the
/// light is in front) and at a fixed 20 degrees, where the exponents give 0.94, 0.54, 0.045 and
/// 0.0004: a wrong exponent fails at one of them. In every shading mode.
#[test]
fn shininess_at_known_half_vector_angles() {
    let (s_l, s_m, a_g, a_m) = ([1.0, 0.9, 0.8], [0.9, 0.9, 0.9], 0.1, 0.3);
    for shininess in [1.0f64, 10.0, 50.0, 128.0] {
        let three_quarters = 0.75f64.powf(1.0 / shininess).acos().to_degrees();
        for a in [three_quarters, 20.0] {
            let two_a = (2.0 * a).to_radians();
            // The light travels toward the plane: direction = -l, l = (sin 2a, 0, cos 2a).
            let dir = [-two_a.sin(), 0.0, -two_a.cos()];
            let n_dot_h = a.to_radians().cos();
            let spec = n_dot_h.powf(shininess);
            // Diffuse material black: ambient and the specular term alone.
            let expected = [0, 1, 2].map(|k| a_g * a_m + spec * s_l[k] * s_m[k]);
            for shading in ["flat", "gouraud", "phong"] {
                let scene = plane_scene(
                    shading,
                    &format!("global_ambient = [{a_g}, {a_g}, {a_g}]\nlocal_viewer = false"),
                    &format!(
                        "[[light]]\ndirection = [{}, {}, {}]\nspecular = [{}, {}, {}]",
                        dir[0], dir[1], dir[2], s_l[0], s_l[1], s_l[2]
                    ),
                    &format!(
                        "ambient = [{a_m}, {a_m}, {a_m}]\ndiffuse = [0, 0, 0]\nspecular = [{}, {}, {}]\nshininess = {shininess}",
                        s_m[0], s_m[1], s_m[2]
                    ),
                );
                let images = both(&scene);
                for (px, py) in PROBES {
                    assert_pixel(
                        &images,
                        px,
                        py,
                        expected,
                        &format!("S = {shininess}, n.h = cos {a:.2} deg, {shading}"),
                    );
                }
            }
        }
    }
}

/// Local viewer: v = normalize(eye - p) changes across the plane, and with it h = normalize(l +
/// v); infinite viewer: v = +Z everywhere. A light along the normal: n.h = 1 with the infinite
/// viewer, less off centre with the local one.
#[test]
fn local_and_infinite_viewer_give_their_half_vectors() {
    let shininess = 30.0;
    let l = [0.0, 0.0, 1.0];
    for local in [true, false] {
        let scene = plane_scene(
            "phong",
            &format!("global_ambient = [0, 0, 0]\nlocal_viewer = {local}"),
            "[[light]]\ndirection = [0, 0, -1]\ndiffuse = [0, 0, 0]",
            &format!(
                "ambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nspecular = [1, 1, 1]\nshininess = {shininess}"
            ),
        );
        let images = both(&scene);
        for (px, py) in PROBES {
            let (x, y) = world(px, py);
            let v = if local {
                normalize([-x, -y, EYE_Z])
            } else {
                [0.0, 0.0, 1.0]
            };
            let h = normalize([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
            let s = dot([0.0, 0.0, 1.0], h).powf(shininess);
            assert_pixel(
                &images,
                px,
                py,
                [s, s, s],
                &format!("local_viewer = {local}"),
            );
        }
        // The corner is far enough off axis for the two viewers to differ by many levels.
        if local {
            let (x, y) = world(60, 4);
            let v = normalize([-x, -y, EYE_Z]);
            let h = normalize([v[0], v[1], v[2] + 1.0]);
            assert!(level(h[2].powf(shininess)) < 255 - 20);
        }
    }
}

/// A light's ambient color counts even where the light does not reach (the light is behind the
/// plane: n.l < 0, so no diffuse and no highlight), scaled by attenuation; global ambient and
/// emission add to it.
#[test]
fn light_ambient_global_ambient_and_emission_add_up() {
    let (e, a_g, a_m, a_l, k0) = (
        [0.1, 0.0, 0.05],
        [0.2, 0.1, 0.0],
        [0.5, 0.8, 1.0],
        [0.6, 0.4, 0.2],
        2.0,
    );
    for shading in ["flat", "gouraud", "phong"] {
        let scene = plane_scene(
            shading,
            &format!("global_ambient = [{}, {}, {}]", a_g[0], a_g[1], a_g[2]),
            &format!(
                "[[light]]\ntype = \"point\"\nposition = [0.3, 0.2, -1.0]\nattenuation = [{k0}, 0, 0]\n\
                 ambient = [{}, {}, {}]",
                a_l[0], a_l[1], a_l[2]
            ),
            &format!(
                "emission = [{}, {}, {}]\nambient = [{}, {}, {}]\ndiffuse = [0.9, 0.9, 0.9]\nspecular = [1, 1, 1]\nshininess = 5",
                e[0], e[1], e[2], a_m[0], a_m[1], a_m[2]
            ),
        );
        let images = both(&scene);
        let expected = [0, 1, 2].map(|k| e[k] + a_g[k] * a_m[k] + a_l[k] * a_m[k] / k0);
        for (px, py) in PROBES {
            assert_pixel(&images, px, py, expected, shading);
        }
    }
}

/// The sphere's pixel under the light: a directional light from the camera's side lights a
/// sphere most where n = l = v; there, with the infinite viewer, h = n too, so the brightest
/// pixel is e + a_g a_m + d_l d_m + s_l s_m (the highlight's peak, any S), and the silhouette
/// gets only the ambient terms (n.l = 0).
#[test]
fn the_sphere_pixel_under_the_light() {
    let scene = "[image]\nwidth = 96\nheight = 96\nbackground = [0, 0, 0, 1]\n\
        [camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\northo_height = 2.5\n\
        [lighting]\nglobal_ambient = [0.1, 0.1, 0.1]\nlocal_viewer = false\n\
        [[light]]\ndirection = [0, 0, -1]\ndiffuse = [0.5, 0.4, 0.3]\nspecular = [0.3, 0.3, 0.3]\n\
        [material.m]\nambient = [0.5, 0.5, 0.5]\ndiffuse = [0.8, 0.8, 0.8]\nspecular = [1, 1, 1]\nshininess = 4\n\
        [[object]]\nmesh = { sphere = { stacks = 64, slices = 128 } }\nmaterial = \"m\"\n";
    let peak = [
        0.05 + 0.5 * 0.8 + 0.3,
        0.05 + 0.4 * 0.8 + 0.3,
        0.05 + 0.3 * 0.8 + 0.3,
    ];
    for (backend, img) in both(scene) {
        let brightest = common::pixels(&img)
            .map(|(_, _, c)| c)
            .max_by_key(|c| c[0] as u32 + c[1] as u32 + c[2] as u32)
            .unwrap();
        for k in 0..3 {
            assert!(
                (brightest[k] as i32 - level(peak[k])).abs() <= 1,
                "{backend}: brightest pixel {brightest:?}, the closed form gives {peak:?}"
            );
        }
        // The centre pixel looks at the point nearest n = l: within a level of the peak too.
        let c = img.get(48, 48);
        for k in 0..3 {
            assert!(
                (c[k] as i32 - level(peak[k])).abs() <= 1,
                "{backend}: centre {c:?}"
            );
        }
    }
}
