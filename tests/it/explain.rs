//! `litmus explain` through the command line, against values computed here by hand from the
//! seed's formulas (in f64, not by the model's functions), and against the device's pixel.

use std::path::Path;

use crate::common::temp_dir;
use serde_json::Value;

fn explain(dir: &Path, scene: &str, pixel: &str, extra: &[&str]) -> Value {
    std::fs::write(dir.join("s.toml"), scene).unwrap();
    let o = crate::common::litmus()
        .args([
            "explain", "s.toml", "--pixel", pixel, "--json", "--device", "llvmpipe",
        ])
        .args(extra)
        .current_dir(dir)
        .env("LITMUS_VALIDATE", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "", "nothing on stderr");
    serde_json::from_slice(&o.stdout).expect("stdout is the JSON alone")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn vec3(v: &Value) -> [f64; 3] {
    [f(&v[0]), f(&v[1]), f(&v[2])]
}

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 2e-5 * want.abs().max(1.0),
        "{what}: {got}, by hand {want}"
    );
}

fn close3(what: &str, got: &Value, want: [f64; 3]) {
    let g = vec3(got);
    for c in 0..3 {
        close(&format!("{what}[{c}]"), g[c], want[c]);
    }
}

fn norm(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// An orthographic camera on +Z looking at the origin, 4 world units over 64 pixels: pixel
/// (X, Y)'s centre is at world ((X + 0.5 - 32) / 16, (32 - Y - 0.5) / 16) on the z = 0 plane.
const CAMERA: &str = "[image]\nwidth = 64\nheight = 64\n\
    [camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\northo_height = 4.0\nnear = 1.0\nfar = 9.0\n";

fn centre(x: u32, y: u32) -> [f64; 3] {
    [
        (x as f64 + 0.5 - 32.0) / 16.0,
        (32.0 - y as f64 - 0.5) / 16.0,
        0.0,
    ]
}

/// The device drew what the model explains.
fn device_agrees(v: &Value) {
    assert_eq!(
        v["device"]["difference"],
        serde_json::json!([0, 0, 0, 0]),
        "{}",
        v["device"]
    );
    assert_eq!(v["device"]["rgba8"], v["model"]["rgba8"]);
}

#[test]
fn a_plane_under_a_point_light() {
    let dir = temp_dir("explain-point");
    let scene = format!(
        "{CAMERA}[lighting]\nglobal_ambient = [0.1, 0.1, 0.1, 1]\n\
         [[light]]\ntype = \"point\"\nposition = [0.5, 0.25, 2]\nattenuation = [1, 0.5, 0.25]\n\
         ambient = [0.05, 0.05, 0.05, 1]\ndiffuse = [0.9, 0.8, 0.7, 1]\nspecular = [1, 1, 1, 1]\n\
         [material.m]\nambient = [0.2, 0.3, 0.4, 1]\ndiffuse = [0.5, 0.6, 0.7, 1]\nspecular = [0.4, 0.4, 0.4, 1]\nshininess = 10\nemission = [0.01, 0.02, 0.03, 1]\n\
         [[object]]\nmesh = {{ plane = {{ divisions = 1 }} }}\nrotate = [90, 0, 0]\nscale = 4.0\nmaterial = \"m\"\n"
    );
    let (x, y) = (37, 29);
    let v = explain(&dir, &scene, &format!("{x},{y}"), &[]);
    device_agrees(&v);
    let m = &v["model"];
    assert_eq!(m["shade"]["shading"], "phong");
    let t = &m["shade"]["terms"];
    // By hand: the point, the normal, the view and light vectors, then each term.
    let p = centre(x, y);
    close3("p", &t["p"], p);
    close3("n", &t["n"], [0.0, 0.0, 1.0]);
    let vv = norm([-p[0], -p[1], 5.0 - p[2]]);
    close3("v", &t["v"], vv);
    let to_light = [0.5 - p[0], 0.25 - p[1], 2.0];
    let d = dot(to_light, to_light).sqrt();
    let l = norm(to_light);
    let lt = &t["lights"][0];
    close("d", f(&lt["d"]), d);
    close3("l", &lt["l"], l);
    let n_dot_l = l[2];
    close("n.l", f(&lt["n_dot_l"]), n_dot_l);
    let h = norm([l[0] + vv[0], l[1] + vv[1], l[2] + vv[2]]);
    close3("h", &lt["h"], h);
    close("n.h", f(&lt["n_dot_h"]), h[2]);
    let att = 1.0 / (1.0 + 0.5 * d + 0.25 * d * d);
    close("attenuation", f(&lt["attenuation"]), att);
    close("spot", f(&lt["spot"]), 1.0);
    let (a_mat, d_mat, s_mat) = ([0.2, 0.3, 0.4], [0.5, 0.6, 0.7], [0.4; 3]);
    let (a_l, d_l) = ([0.05; 3], [0.9, 0.8, 0.7]);
    let spec = h[2].powf(10.0);
    let mut sum = [0.0; 3];
    for c in 0..3 {
        sum[c] = [0.01, 0.02, 0.03][c]
            + 0.1 * a_mat[c]
            + att * (a_l[c] * a_mat[c] + n_dot_l * d_l[c] * d_mat[c] + spec * s_mat[c]);
    }
    close3("emissive", &t["emissive"], [0.01, 0.02, 0.03]);
    close3("global ambient", &t["global_ambient"], [0.02, 0.03, 0.04]);
    close3("ambient", &lt["ambient"], [0.01, 0.015, 0.02]);
    close3(
        "diffuse",
        &lt["diffuse"],
        [0, 1, 2].map(|c| n_dot_l * d_l[c] * d_mat[c]),
    );
    close3("specular", &lt["specular"], [spec * 0.4; 3]);
    close3("sum", &t["sum"], sum);
    let unorm = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u64;
    for c in 0..3 {
        assert_eq!(m["rgba8"][c].as_u64(), Some(unorm(sum[c])), "channel {c}");
    }
    // The geometry: one candidate, the weights sum to 1, and with an orthographic camera (all
    // w = 1) the perspective-correct weights are the barycentric ones.
    assert_eq!(m["candidates"].as_array().unwrap().len(), 1);
    let g = &m["geometry"];
    let b = vec3(&g["barycentric"]);
    close("sum of weights", b.iter().sum(), 1.0);
    close3("perspective weights", &g["perspective"], b);
}

#[test]
fn a_spot_cone_edge() {
    let dir = temp_dir("explain-spot");
    // A spot 2 above the plane pointing straight at it, cutoff 20 degrees: its cone meets the
    // plane in a circle of radius 2 tan 20 = 0.728 = 11.6 pixels around pixel (32, 32).
    let scene = format!(
        "{CAMERA}[lighting]\nglobal_ambient = [0, 0, 0, 1]\n\
         [[light]]\ntype = \"spot\"\nposition = [0, 0, 2]\ndirection = [0, 0, -1]\ncutoff = 20\nexponent = 4\n\
         diffuse = [1, 1, 1, 1]\nspecular = [0, 0, 0, 1]\nambient = [0, 0, 0, 1]\n\
         [[object]]\nmesh = {{ plane = {{ divisions = 1 }} }}\nrotate = [90, 0, 0]\nscale = 4.0\n"
    );
    let cos_cut = 20f64.to_radians().cos();
    let mut inside = 0;
    let mut outside = 0;
    for x in 40..48 {
        let v = explain(&dir, &scene, &format!("{x},31"), &[]);
        device_agrees(&v);
        let lt = &v["model"]["shade"]["terms"]["lights"][0];
        let p = centre(x, 31);
        let l = norm([-p[0], -p[1], 2.0]);
        // -l . s with s = (0, 0, -1): l_z.
        close("-l.s", f(&lt["spot_cos"]), l[2]);
        close("cos(cutoff)", f(&lt["spot_cos_cutoff"]), cos_cut);
        if l[2] >= cos_cut + 1e-6 {
            inside += 1;
            close("spot factor", f(&lt["spot"]), l[2].powf(4.0));
            assert!(f(&lt["diffuse"][0]) > 0.0);
        } else if l[2] < cos_cut - 1e-6 {
            outside += 1;
            assert_eq!(f(&lt["spot"]), 0.0, "pixel {x}: outside the cone");
            assert_eq!(vec3(&lt["contribution"]), [0.0; 3]);
            assert_eq!(v["model"]["rgba8"], serde_json::json!([0, 0, 0, 255]));
        }
    }
    assert!(
        inside >= 2 && outside >= 2,
        "the row crosses the edge: {inside} in, {outside} out"
    );
}

#[test]
fn a_back_face_with_two_sided_lighting() {
    let dir = temp_dir("explain-back");
    // The plane's normal points away from the camera (rotate -90: +Y to -Z); the light is on
    // the camera's side, so only the back is lit.
    let scene = |two_sided: bool| {
        format!(
            "{CAMERA}[lighting]\nglobal_ambient = [0, 0, 0, 1]\ntwo_sided = {two_sided}\n\
             [[light]]\ntype = \"directional\"\ndirection = [0, 0, -1]\ndiffuse = [1, 1, 1, 1]\nspecular = [0, 0, 0, 1]\nambient = [0, 0, 0, 1]\n\
             [material.m]\ndiffuse = [0.5, 0.5, 0.5, 1]\nambient = [0, 0, 0, 1]\n\
             [[object]]\nmesh = {{ plane = {{ divisions = 1 }} }}\nrotate = [-90, 0, 0]\nscale = 4.0\nmaterial = \"m\"\n"
        )
    };
    let v = explain(&dir, &scene(true), "20,20", &[]);
    device_agrees(&v);
    let m = &v["model"];
    assert_eq!(m["candidates"][0]["front"], false, "seen from behind");
    let t = &m["shade"]["terms"];
    close3("n, flipped toward the viewer", &t["n"], [0.0, 0.0, 1.0]);
    close("n.l", f(&t["lights"][0]["n_dot_l"]), 1.0);
    close3("diffuse", &t["lights"][0]["diffuse"], [0.5; 3]);
    assert_eq!(m["rgba8"], serde_json::json!([128, 128, 128, 255]));
    // One-sided: the back is lit with the front's normal, which faces away: n.l = -1, dark.
    let v = explain(&dir, &scene(false), "20,20", &[]);
    device_agrees(&v);
    let t = &v["model"]["shade"]["terms"];
    close3("n, as the mesh has it", &t["n"], [0.0, 0.0, -1.0]);
    close("n.l", f(&t["lights"][0]["n_dot_l"]), -1.0);
    assert_eq!(v["model"]["rgba8"], serde_json::json!([0, 0, 0, 255]));
}

/// Two planes over one pixel: the far one drawn last fails the depth test and is listed; the
/// text form reads as the worked example; flat and Gouraud say how they got their color.
#[test]
fn depth_losers_are_listed_and_every_mode_explains_itself() {
    let dir = temp_dir("explain-depth");
    let scene = format!(
        "{CAMERA}[[light]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n\
         [[object]]\nmesh = {{ plane = {{ divisions = 1 }} }}\nrotate = [90, 0, 0]\ntranslate = [0, 0, 1]\n\
         [[object]]\nmesh = {{ plane = {{ divisions = 1 }} }}\nrotate = [90, 0, 0]\nscale = 2.0\n"
    );
    let v = explain(&dir, &scene, "32,32", &[]);
    device_agrees(&v);
    let c = v["model"]["candidates"].as_array().unwrap();
    assert_eq!(c.len(), 2, "{c:?}");
    assert_eq!(
        (c[0]["object"].as_u64(), c[0]["passed"].as_bool()),
        (Some(0), Some(true))
    );
    assert_eq!(
        (c[1]["object"].as_u64(), c[1]["passed"].as_bool()),
        (Some(1), Some(false))
    );
    close("near plane depth", f(&c[0]["depth"]), (4.0 - 1.0) / 8.0);
    close("far plane depth", f(&c[1]["depth"]), (5.0 - 1.0) / 8.0);
    assert_eq!(v["model"]["winner"], 0);
    for (shading, kind) in [("flat", "flat"), ("gouraud", "gouraud"), ("unlit", "unlit")] {
        let v = explain(&dir, &scene, "32,32", &["--shading", shading]);
        device_agrees(&v);
        assert_eq!(v["model"]["shade"]["shading"], kind);
    }
    let v = explain(&dir, &scene, "32,32", &["--shading", "gouraud"]);
    assert_eq!(v["model"]["shade"]["corners"].as_array().unwrap().len(), 3);
    // The text form.
    let o = crate::common::litmus()
        .args([
            "explain", "s.toml", "--pixel", "32,32", "--device", "llvmpipe",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "pixel (32, 32) of s.toml, 64x64, phong shading",
        "object 1 triangle ",
        "fails the depth test",
        "perspective-correct",
        "diffuse   max(n.l,0) * d_i * d_mat",
        "UNORM8 round(c * 255)",
        "difference: [0, 0, 0, 0]",
    ] {
        assert!(text.contains(needle), "lacks `{needle}`:\n{text}");
    }
    // Mistakes.
    let o = crate::common::litmus()
        .args(["explain", "s.toml", "--pixel", "64,0", "--no-device"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .starts_with("litmus: error: --pixel 64,0: outside the 64x64 image")
    );
}
