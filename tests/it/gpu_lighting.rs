//! The GPU path's pixels against the lighting model, term by term (validation on).

use crate::common::*;
use glam::Vec3;
use litmus::model::lighting::{Environment, MaterialParams, light_and_material};

const BLACK_BG: &str = "[image]\nwidth = 64\nheight = 64\nbackground = [0, 0, 0, 1]\n";

#[test]
fn emission_only_gives_exactly_the_emission_color() {
    let img = render(&format!(
        "{BLACK_BG}
        [lighting]
        global_ambient = [0, 0, 0]
        [[light]]
        direction = [0, 0, -1]
        [material.e]
        ambient = [0, 0, 0]
        diffuse = [0, 0, 0]
        emission = [0.2, 0.6, 0.4]
        [[object]]
        mesh = {{ sphere = {{ stacks = 12, slices = 24 }} }}
        material = \"e\""
    ));
    let mut covered = 0;
    for (x, y, c) in pixels(&img) {
        if c == [0, 0, 0, 255] {
            continue;
        }
        assert_eq!(c, [51, 153, 102, 255], "pixel ({x}, {y})");
        covered += 1;
    }
    // Radius 1 at distance 5, fov 45: projected radius tan(asin(1/5)) / tan(22.5 deg) * 32 px.
    let r = (1.0f32 / 5.0).asin().tan() / 22.5f32.to_radians().tan() * 32.0;
    let area = std::f32::consts::PI * r * r;
    assert!(
        (covered as f32 - area).abs() < 0.05 * area,
        "covered {covered}, expected about {area}"
    );
    assert_eq!(img.get(0, 0), [0, 0, 0, 255]);
    assert_eq!(img.get(32, 32), [51, 153, 102, 255]);
}

#[test]
fn diffuse_quad_follows_lamberts_law() {
    // n = +Z (the plane turned to face the camera); l at 60 degrees from n: n.l = 0.5.
    let (s, c) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
    let img = render(&format!(
        "{BLACK_BG}
        [camera]
        ortho_height = 4.0
        [lighting]
        global_ambient = [0, 0, 0]
        [[light]]
        direction = [0, {}, {}]
        diffuse = [1.0, 0.5, 0.25]
        [material.m]
        ambient = [0, 0, 0]
        diffuse = [0.8, 0.8, 0.6]
        [[object]]
        mesh = {{ plane = {{ divisions = 2 }} }}
        material = \"m\"
        rotate = [90, 0, 0]",
        -s, -c
    ));
    let expected = [
        unorm(0.5 * 1.0 * 0.8),
        unorm(0.5 * 0.5 * 0.8),
        unorm(0.5 * 0.25 * 0.6),
    ];
    assert_eq!(expected, [102, 51, 19]);
    let mut covered = 0;
    for (x, y, p) in pixels(&img) {
        if p == [0, 0, 0, 255] {
            continue;
        }
        covered += 1;
        for k in 0..3 {
            assert!(
                (p[k] as i32 - expected[k] as i32).abs() <= 1,
                "pixel ({x}, {y}) = {p:?}, expected {expected:?}"
            );
        }
    }
    // The 2x2 quad covers the middle half of a 4-unit-high view: 32x32 pixels.
    assert_eq!(covered, 32 * 32);
}

#[test]
fn specular_peak_lands_where_the_half_vector_predicts() {
    let toml = "
        [image]
        width = 256
        height = 256
        [lighting]
        global_ambient = [0, 0, 0]
        [[light]]
        direction = [-0.5, -0.4, -0.75]
        diffuse = [0, 0, 0]
        specular = [0.9, 0.9, 0.9]
        [material.s]
        ambient = [0, 0, 0]
        diffuse = [0, 0, 0]
        specular = [1, 1, 1]
        shininess = 100
        [[object]]
        mesh = { sphere = { stacks = 160, slices = 320 } }
        material = \"s\"";
    let sc = scene(toml);
    let img = render(toml);
    // Solve n = normalize(l + v(p)) on the unit sphere (p = n) by fixed-point iteration.
    let l = -sc.lights[0].direction;
    let mut n = Vec3::Z;
    for _ in 0..100 {
        let v = (sc.camera.eye - n).normalize();
        n = (l + v).normalize();
    }
    let (px, py) = project(&sc, n);
    // Centroid of the brightest pixels.
    let max = pixels(&img).map(|(_, _, c)| c[0]).max().unwrap();
    assert!(max > 200, "highlight too dim: {max}");
    let (mut sx, mut sy, mut count) = (0.0, 0.0, 0.0);
    for (x, y, c) in pixels(&img) {
        if c[0] >= max - 2 {
            sx += x as f32 + 0.5;
            sy += y as f32 + 0.5;
            count += 1.0;
        }
    }
    let (cx, cy) = (sx / count, sy / count);
    let dist = ((cx - px).powi(2) + (cy - py).powi(2)).sqrt();
    assert!(
        dist <= 2.0,
        "peak at ({cx:.1}, {cy:.1}), predicted ({px:.1}, {py:.1}), {dist:.2} px apart"
    );
    // The light comes from +X, +Y: the highlight is right of and above the centre.
    assert!(px > 128.0 && py < 128.0, "predicted ({px}, {py})");
}

#[test]
fn spot_light_cone_and_quadratic_attenuation() {
    let img = render(
        "[image]
        width = 101
        height = 101
        [camera]
        ortho_height = 4.0
        [lighting]
        global_ambient = [0.2, 0.2, 0.2]
        [[light]]
        type = \"spot\"
        position = [0, 0, 2]
        direction = [0, 0, -1]
        cutoff = 20.0
        attenuation = [0, 0, 1]
        [material.m]
        ambient = [0.2, 0.2, 0.2]
        diffuse = [0.8, 0.8, 0.8]
        emission = [0.0, 0.02, 0.0]
        [[object]]
        mesh = { plane = { divisions = 4 } }
        material = \"m\"
        rotate = [90, 0, 0]",
    );
    // Outside the cone: only global ambient * a_mat + emission.
    let outside = [unorm(0.04), unorm(0.06), unorm(0.04)];
    // Cone radius on the plane: 2 * tan(20 deg) = 0.73 units = 18 pixels (25.25 px per unit).
    for (x, y) in [(30, 50), (50, 30), (70, 70), (26, 26)] {
        let p = img.get(x, y);
        assert_eq!(&p[..3], &outside, "pixel ({x}, {y}) outside the cone");
    }
    // The centre, 2 units from the light with attenuation 1/d^2: diffuse 1 * 0.8 / 4 = 0.2.
    let c = img.get(50, 50);
    let inside = [unorm(0.04 + 0.2), unorm(0.06 + 0.2), unorm(0.04 + 0.2)];
    for k in 0..3 {
        assert!(
            (c[k] as i32 - inside[k] as i32).abs() <= 1,
            "centre {c:?}, expected {inside:?}"
        );
    }
}

#[test]
fn world_up_is_image_up_and_world_x_is_image_right() {
    let img = render(
        "[image]
        width = 80
        height = 60
        [camera]
        ortho_height = 6.0
        [material.red]
        emission = [1, 0, 0]
        ambient = [0, 0, 0]
        diffuse = [0, 0, 0]
        [material.green]
        emission = [0, 1, 0]
        ambient = [0, 0, 0]
        diffuse = [0, 0, 0]
        [lighting]
        global_ambient = [0, 0, 0]
        [[object]]
        mesh = { cube = {} }
        material = \"red\"
        translate = [2, 0, 0]
        scale = 0.3
        [[object]]
        mesh = { cube = {} }
        material = \"green\"
        translate = [0, 2, 0]
        scale = 0.3",
    );
    // 10 pixels per unit: red at x = 40 + 20, green at y = 30 - 20 (row 0 is the top).
    assert_eq!(img.get(60, 30), [255, 0, 0, 255]);
    assert_eq!(img.get(40, 10), [0, 255, 0, 255]);
    assert_eq!(img.get(20, 30), [0, 0, 0, 255]);
    assert_eq!(img.get(40, 50), [0, 0, 0, 255]);
}

/// A point light close to a two-triangle quad: per-vertex lighting differs at every corner.
fn quad_scene(shading: &str) -> String {
    format!(
        "{BLACK_BG}
        [camera]
        ortho_height = 3.0
        [lighting]
        shading = \"{shading}\"
        global_ambient = [0, 0, 0]
        [[light]]
        type = \"point\"
        position = [0.7, 0.3, 0.8]
        [material.m]
        ambient = [0, 0, 0]
        diffuse = [0.9, 0.7, 0.5]
        [[object]]
        mesh = {{ plane = {{ divisions = 1 }} }}
        material = \"m\"
        rotate = [90, 0, 0]"
    )
}

#[test]
fn flat_gives_each_triangle_the_color_of_its_first_vertex() {
    let toml = quad_scene("flat");
    let p = prepared(&toml);
    let img = render_prepared(&p);
    let env = Environment::from_scene(&p.scene);
    let m = MaterialParams::from(&p.materials[0]);
    let d = &p.draws[0];
    let mut expected = Vec::new();
    for t in 0..d.mesh.triangle_count() {
        let pos = d
            .model
            .transform_point3(Vec3::from(d.mesh.corners(t)[0].position));
        let n = (d.normal_matrix * d.mesh.face_normal(t)).normalize();
        let c = light_and_material(&env, &m, pos, n, env.view_vector(pos));
        expected.push([unorm(c.x), unorm(c.y), unorm(c.z)]);
    }
    assert_ne!(
        expected[0], expected[1],
        "the test needs the two triangles to differ"
    );
    let mut seen = std::collections::BTreeSet::new();
    for (x, y, c) in pixels(&img) {
        if c == [0, 0, 0, 255] {
            continue;
        }
        seen.insert([c[0], c[1], c[2]]);
        let near = expected
            .iter()
            .any(|e| (0..3).all(|k| (e[k] as i32 - c[k] as i32).abs() <= 1));
        assert!(
            near,
            "pixel ({x}, {y}) = {c:?} is neither triangle's color {expected:?}"
        );
    }
    assert_eq!(
        seen.len(),
        2,
        "flat shading of two triangles gives two colors: {seen:?}"
    );
}

#[test]
fn gouraud_interpolates_and_phong_evaluates_per_fragment() {
    let gouraud = render(&quad_scene("gouraud"));
    let distinct = pixels(&gouraud)
        .map(|(_, _, c)| c)
        .collect::<std::collections::BTreeSet<_>>();
    assert!(
        distinct.len() > 50,
        "gouraud should give a gradient, got {} colors",
        distinct.len()
    );

    // A coarse sphere with the highlight in the middle of a face: Phong shows it, Gouraud misses it.
    let sphere = |shading: &str| {
        format!(
            "{BLACK_BG}
            [lighting]
            shading = \"{shading}\"
            global_ambient = [0, 0, 0]
            [[light]]
            direction = [0, 0, -1]
            diffuse = [0, 0, 0]
            [material.s]
            ambient = [0, 0, 0]
            diffuse = [0, 0, 0]
            specular = [1, 1, 1]
            shininess = 64
            [[object]]
            mesh = {{ sphere = {{ stacks = 3, slices = 6 }} }}
            material = \"s\"
            rotate = [0, 30, 0]"
        )
    };
    let max = |img: &litmus::pixels::Rgba8| pixels(img).map(|(_, _, c)| c[0]).max().unwrap();
    let phong = max(&render(&sphere("phong")));
    let gouraud = max(&render(&sphere("gouraud")));
    assert!(phong >= 200, "phong highlight {phong}");
    assert!(
        gouraud <= 60,
        "gouraud highlight {gouraud}: the vertices are 30 degrees off the peak"
    );
}

#[test]
fn unlit_gives_the_diffuse_color() {
    let img = render(&quad_scene("unlit"));
    let mut covered = 0;
    for (_, _, c) in pixels(&img) {
        if c != [0, 0, 0, 255] {
            assert_eq!(c, [unorm(0.9), unorm(0.7), unorm(0.5), 255]);
            covered += 1;
        }
    }
    assert!(covered > 1000);
}

#[test]
fn two_sided_lights_back_faces_with_the_flipped_normal() {
    // The plane's front (+Y) faces away from the camera below it; the light shines up at it.
    let base = |two_sided: bool| {
        format!(
            "{BLACK_BG}
            [camera]
            eye = [0, -5, 0]
            up = [0, 0, 1]
            ortho_height = 4.0
            [lighting]
            two_sided = {two_sided}
            global_ambient = [0, 0, 0]
            [[light]]
            direction = [0, 1, 0]
            [material.m]
            ambient = [0, 0, 0]
            diffuse = [0.8, 0.4, 0.2]
            [[object]]
            mesh = {{ plane = {{ divisions = 1 }} }}
            material = \"m\""
        )
    };
    // One-sided: n = +Y faces away from the light (which travels +Y): unlit, black.
    assert_eq!(render(&base(false)).get(32, 32), [0, 0, 0, 255]);
    // Two-sided: the back face is lit with -n, which faces the light: full diffuse.
    assert_eq!(
        render(&base(true)).get(32, 32),
        [unorm(0.8), unorm(0.4), unorm(0.2), 255]
    );
}

#[test]
fn same_scene_renders_byte_identical_twice() {
    let a = render(litmus::scene::DEFAULT_SCENE_TOML);
    let b = render(litmus::scene::DEFAULT_SCENE_TOML);
    assert_eq!(a.encode_png().unwrap(), b.encode_png().unwrap());
}

/// `render_only_frame` (what `litmus render` draws with) lets go of the meshes' host copies
/// once the device has them, before the draw: the same bytes as `render`, in each shading mode,
/// and nothing but the caller's own clone still holds the mesh afterwards (so its memory goes).
#[test]
fn a_single_frame_lets_go_of_the_meshes_and_draws_the_same_bytes() {
    let opts = litmus::backend::GpuOptions {
        validate: true,
        ..Default::default()
    };
    for shading in ["flat", "gouraud", "phong"] {
        let kept = prepared(&format!(
            "[image]\nwidth = 80\nheight = 60\n[lighting]\nshading = \"{shading}\"
            [[object]]
            mesh = {{ sphere = {{ stacks = 10, slices = 14 }} }}
            [[object]]
            mesh = {{ cube = {{}} }}
            translate = [1.5, 0, 0]"
        ));
        let meshes: Vec<_> = kept.draws.iter().map(|d| d.mesh.clone()).collect();
        let triangles = kept.triangle_count();
        assert!(triangles > 200, "{triangles}");
        let mut released = kept.clone();
        let (whole, once, holders) =
            litmus::backend::run(litmus::backend::Backend::Gpu, &opts, |s| {
                let whole = s.render(&kept)?.image;
                let once = s.render_only_frame(&mut released)?.image;
                // The renderer still alive, drawn: who holds the meshes now.
                let holders: Vec<usize> = meshes.iter().map(std::sync::Arc::strong_count).collect();
                Ok((whole, once, holders))
            })
            .unwrap();
        assert_eq!(whole, once, "{shading}");
        // The released copy names empty stand-ins; only `kept` and our clones hold the meshes,
        // not the renderer nor its buffers.
        assert_eq!(released.triangle_count(), 0, "{shading}");
        assert_eq!(kept.triangle_count(), triangles, "{shading}");
        assert_eq!(
            holders,
            vec![2; meshes.len()],
            "{shading}: ours and `kept`'s"
        );
    }
}
