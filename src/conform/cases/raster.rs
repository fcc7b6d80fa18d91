//! The built-in suite's rasterization cases: shared edges, slivers, sub-pixel and huge
//! triangles, extreme image sizes, edge placement, clipping at all six planes, depth order.

use super::*;

pub(super) fn raster_cases(out: &mut Vec<Case>) {
    edge_cases(out);
    size_cases(out);
    placement_cases(out);
    clip_cases(out);
    depth_cases(out);
}

/// Shared edges, slivers and sub-pixel triangles.
fn edge_cases(out: &mut Vec<Case>) {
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
}

/// Fans of many triangles, huge triangles, and extreme image sizes.
fn size_cases(out: &mut Vec<Case>) {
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
}

/// Edges at fractional positions: where coverage lands.
fn placement_cases(out: &mut Vec<Case>) {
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
}

/// Geometry crossing each of the six clip planes, lit.
fn clip_cases(out: &mut Vec<Case>) {
    let camera = |near: Option<f32>, far: Option<f32>| {
        let d = Camera::default();
        Camera {
            eye: Vec3::new(0.0, 0.0, 4.0),
            near: near.unwrap_or(d.near),
            far: far.unwrap_or(d.far),
            ..d
        }
    };
    let clips = [
        ("left", camera(None, None), Vec3::new(-2.2, 0.0, 0.0)),
        ("right", camera(None, None), Vec3::new(2.2, 0.0, 0.0)),
        ("top", camera(None, None), Vec3::new(0.0, 1.6, 0.0)),
        ("bottom", camera(None, None), Vec3::new(0.0, -1.6, 0.0)),
        ("near", camera(Some(3.2), None), Vec3::ZERO),
        ("far", camera(None, Some(3.6)), Vec3::ZERO),
    ];
    for (plane, camera, place) in clips {
        for mode in MODES {
            out.push(lit(
                format!("litmus.raster.clip.{plane}.{}", mode.name()),
                mode,
                |s| {
                    s.camera = camera;
                    s.lighting.two_sided = true;
                    s.lights.push(light_of(LightKind::Point));
                    s.materials.push(("m".into(), material()));
                    s.objects.push(Object {
                        translate: place,
                        ..sphere()
                    });
                },
            ));
        }
    }
}

/// Depth order and intersecting surfaces.
fn depth_cases(out: &mut Vec<Case>) {
    // Depth: nearer objects win whatever the order they are drawn in; intersecting surfaces
    // meet along a curve where rounding may choose either, within a pixel.
    let near = Object {
        translate: Vec3::new(0.3, 0.2, 1.0),
        scale: Vec3::splat(0.5),
        ..object(MeshSource::Cube, "m")
    };
    let far = Object {
        material: Some("n".into()),
        ..sphere()
    };
    let second = Material {
        diffuse: rgb(0.2, 0.5, 0.8),
        specular: gray(0.5),
        shininess: 10.0,
        ..Material::default()
    };
    let around = Method::PositionDeviation {
        threshold: 2,
        radius: 1,
    };
    let depth = [
        (
            "front_to_back",
            vec![near.clone(), far.clone()],
            Method::Threshold(2),
        ),
        (
            "back_to_front",
            vec![far.clone(), near],
            Method::Threshold(2),
        ),
        (
            "intersecting",
            vec![
                far.clone(),
                Object {
                    translate: Vec3::new(0.8, 0.3, 0.2),
                    scale: Vec3::splat(0.8),
                    ..far.clone()
                },
            ],
            around,
        ),
        (
            "nested",
            vec![
                far.clone(),
                Object {
                    scale: Vec3::splat(0.85),
                    rotate: Vec3::new(30.0, 30.0, 0.0),
                    ..object(MeshSource::Cube, "n")
                },
            ],
            around,
        ),
    ];
    for (tag, objects, method) in depth {
        for mode in MODES {
            let mut c = lit(
                format!("litmus.raster.depth.{tag}.{}", mode.name()),
                mode,
                |s| {
                    s.lights.push(key_light());
                    s.materials.push(("m".into(), material()));
                    s.materials.push(("n".into(), second));
                    s.objects = objects.clone();
                },
            );
            c.method = method;
            out.push(c);
        }
    }
}
