//! `litmus explain`'s text: one pixel's explanation (pixel.rs) as a worked example of the
//! lecture's formulas, for the command line and for the viewer's explained pixel alike. Only
//! formatting: the model (src/cpu, src/model) computes, this writes it down.

use std::fmt::Write as _;

use super::pixel::{PixelExplanation, Shade};
use super::terms::Terms;

/// The device's pixel shown beside the model's.
pub struct DevicePixel {
    /// The device's name.
    pub name: String,
    /// The device's pixel (R, G, B, A).
    pub pixel: [u8; 4],
    /// Why the explanation follows other rules than the device's, if it does.
    pub note: Option<String>,
}

/// The device's pixel minus the model's, per channel.
pub fn channel_difference(a: [u8; 4], b: [u8; 4]) -> [i16; 4] {
    [0, 1, 2, 3].map(|c| a[c] as i16 - b[c] as i16)
}

fn v3(v: [f32; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}

fn v4(v: [f32; 4]) -> String {
    format!("({:.4}, {:.4}, {:.4}, {:.4})", v[0], v[1], v[2], v[3])
}

/// The explanation as text: the pixel, its coverage, geometry, shading and equation, and the
/// device's pixel beside the model's.
pub fn text(
    e: &PixelExplanation,
    name: &str,
    scene: &crate::scene::Scene,
    device: Option<&DevicePixel>,
) -> String {
    let mut s = String::new();
    let (w, h) = (scene.image.width, scene.image.height);
    let _ = writeln!(
        s,
        "pixel ({}, {}) of {name}, {w}x{h}, {} shading; its centre is at ({}.5, {}.5)\n",
        e.x,
        e.y,
        scene.lighting.shading.name(),
        e.x,
        e.y
    );
    coverage(&mut s, e);
    if let Some(g) = &e.geometry {
        geometry(&mut s, g);
    }
    shade(&mut s, e);
    let c = e.color;
    let _ = writeln!(
        s,
        "\nThe fragment writes {}; UNORM8 round(c * 255) = {:?}",
        v4(c),
        e.rgba8
    );
    match device {
        Some(d) => {
            let _ = writeln!(
                s,
                "device ({}): {:?}   model: {:?}   difference: {:?}",
                d.name,
                d.pixel,
                e.rgba8,
                channel_difference(d.pixel, e.rgba8)
            );
            if let Some(n) = &d.note {
                let _ = writeln!(s, "note: {n}");
            }
        }
        None => {
            let _ = writeln!(s, "model: {:?} (no device: --no-device)", e.rgba8);
        }
    }
    s
}

/// The winner's snapped vertices and the weights of the pixel centre.
fn geometry(s: &mut String, g: &super::pixel::Geometry) {
    let _ = writeln!(
        s,
        "\nThe winner in window space, snapped to 1/{} pixel (x right, y down; z depth; 1/w):",
        1u32 << g.subpixel_bits
    );
    for (i, v) in g.vertices.iter().enumerate() {
        let _ = writeln!(
            s,
            "  v{i} ({:.6}, {:.6})  z {:.6}  1/w {:.6}",
            v[0], v[1], v[2], v[3]
        );
    }
    let b = g.barycentric;
    let p = g.perspective;
    let _ = writeln!(
        s,
        "Weights of the centre: barycentric (b0, b1, b2) = ({:.6}, {:.6}, {:.6})",
        b[0], b[1], b[2]
    );
    let _ = writeln!(
        s,
        "  perspective-correct b_i/w_i / sum = ({:.6}, {:.6}, {:.6}){}",
        p[0],
        p[1],
        p[2],
        if g.perspective_correct {
            "  <- used"
        } else {
            "  (screen-space interpolation uses the barycentric ones)"
        }
    );
}

/// How the mode got the color: the equation at the pixel, the vertices or the provoking vertex.
fn shade(s: &mut String, e: &PixelExplanation) {
    match &e.shade {
        Some(Shade::Phong {
            interpolated_normal,
            terms,
        }) => {
            let _ = writeln!(
                s,
                "\nPhong: lit here. Interpolated normal {} (length {:.6}), renormalized:",
                v3(*interpolated_normal),
                glam::Vec3::from(*interpolated_normal).length()
            );
            equation(s, terms);
        }
        Some(Shade::Gouraud {
            vertex_colors,
            corners,
        }) => {
            let _ = writeln!(s, "\nGouraud: lit at the vertices, colors interpolated.");
            for (i, c) in vertex_colors.iter().enumerate() {
                let _ = writeln!(s, "  color at v{i} {}", v4(*c));
            }
            for (i, t) in corners.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "\nThe equation at corner {i} of the triangle (before clipping):"
                );
                equation(s, t);
            }
        }
        Some(Shade::Flat { terms }) => {
            let _ = writeln!(
                s,
                "\nFlat: lit once, at the provoking vertex v0 with the face normal:"
            );
            equation(s, terms);
        }
        Some(Shade::Unlit { diffuse }) => {
            let _ = writeln!(s, "\nUnlit: the diffuse color {}", v4(*diffuse));
        }
        None => {
            let _ = writeln!(
                s,
                "\nNo triangle covers the centre: the background {}",
                v4(e.background)
            );
        }
    }
}

fn coverage(s: &mut String, e: &PixelExplanation) {
    let _ = writeln!(
        s,
        "Triangles covering the centre, in submission order (depth test LESS, buffer cleared to 1.0):"
    );
    if e.candidates.is_empty() {
        let _ = writeln!(s, "  none");
    }
    for (i, c) in e.candidates.iter().enumerate() {
        let piece = if c.piece > 0 {
            format!(" (clipped piece {})", c.piece)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "  object {} triangle {}{piece}, {}: depth {:.9} {} {:.9}: {}",
            c.object,
            c.triangle,
            if c.front {
                "front-facing"
            } else {
                "back-facing"
            },
            c.depth,
            if c.passed { "<" } else { ">=" },
            c.held,
            match (c.passed, Some(i) == e.winner) {
                (true, true) => "passes, and is what the pixel shows",
                (true, false) => "passes, later covered by a nearer one",
                _ => "fails the depth test",
            }
        );
    }
}

/// One line of the equation: `label = (x, y, z)`.
fn row(s: &mut String, label: &str, v: [f32; 3]) {
    let _ = writeln!(s, "{label} = {}", v3(v));
}

/// The seed's equation with this point's numbers.
fn equation(s: &mut String, t: &Terms) {
    let _ = writeln!(s, "  p = {}   n = {}", v3(t.p), v3(t.n));
    let _ = writeln!(s, "  v = {} (toward the eye)", v3(t.v));
    row(s, "  emissive        e_mat              ", t.emissive);
    row(s, "  global ambient  a_global * a_mat   ", t.global_ambient);
    for l in &t.lights {
        let _ = writeln!(s, "  light {} ({}):", l.index, l.kind);
        let _ = writeln!(
            s,
            "    l = {}{}  h = normalize(l + v) = {}",
            v3(l.l),
            if l.d > 0.0 {
                format!(" (d = {:.4})", l.d)
            } else {
                String::new()
            },
            v3(l.h)
        );
        let _ = writeln!(
            s,
            "    n.l = {:.6}   n.h = {:.6}   S = {}",
            l.n_dot_l, l.n_dot_h, t.shininess
        );
        let _ = writeln!(
            s,
            "    attenuation 1/(k0 + k1 d + k2 d^2) = {:.6}",
            l.attenuation
        );
        match (l.spot_cos, l.spot_cos_cutoff) {
            (Some(c), Some(cut)) => {
                let _ = writeln!(
                    s,
                    "    spot: -l.s = {c:.6} {} cos(cutoff) = {cut:.6}: factor {:.6}",
                    if c >= cut { ">=" } else { "<" },
                    l.spot
                );
            }
            _ => {
                let _ = writeln!(s, "    spot factor 1 (not a spot light)");
            }
        }
        row(s, "    ambient   a_i * a_mat                ", l.ambient);
        row(s, "    diffuse   max(n.l,0) * d_i * d_mat   ", l.diffuse);
        row(
            s,
            "    specular  f * max(n.h,0)^S * s_i * s_mat",
            l.specular,
        );
        row(
            s,
            "    att * spot * (ambient + diffuse + specular)",
            l.contribution,
        );
    }
    let _ = writeln!(s, "  sum = {}", v3(t.sum));
    let _ = writeln!(
        s,
        "  clamped to [0, 1], with the diffuse alpha: {}",
        v4(t.color)
    );
}
