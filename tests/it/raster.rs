//! Focused rasterization tests: the CPU model's fill rule on its own, and the same geometry on
//! both backends (coverage identical, validation on).

use crate::common::*;
use litmus::check::with_sentinel;
use litmus::metrics::{Coverage, compare};
use litmus::pixels::Rgba8;
use litmus::scene::mesh::{Mesh, face_normal};
use litmus::scene::{Draw, Material, Prepared, Scene, Vertex};
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3};

/// A scene drawing `tris` (window-ish coordinates: an orthographic camera maps x in [0, w] and
/// y in [0, h] to the image, y down) with an unlit material.
fn window_scene(w: u32, h: u32, tris: &[[Vec3; 3]]) -> Prepared {
    let mut scene = Scene::default();
    scene.image.width = w;
    scene.image.height = h;
    scene.lighting.shading = litmus::scene::Shading::Unlit;
    // Camera at -Z looking toward +Z with up = -Y: world x right, world y down, like the window.
    scene.camera.eye = Vec3::new(w as f32 / 2.0, h as f32 / 2.0, -10.0);
    scene.camera.target = Vec3::new(w as f32 / 2.0, h as f32 / 2.0, 0.0);
    scene.camera.up = Vec3::new(0.0, -1.0, 0.0);
    scene.camera.projection = litmus::scene::Projection::Orthographic { height: h as f32 };
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for t in tris {
        let n = face_normal(t[0], t[1], t[2]).unwrap_or(Vec3::Z);
        let first = vertices.len() as u32;
        for p in t {
            vertices.push(Vertex {
                position: p.to_array(),
                normal: n.to_array(),
            });
        }
        triangles.push([first, first + 1, first + 2]);
    }
    let draw = Draw {
        object: 0,
        mesh: Arc::new(Mesh {
            vertices,
            triangles,
        }),
        material: 0,
        model: Mat4::IDENTITY,
        normal_matrix: Mat3::IDENTITY,
    };
    Prepared {
        scene,
        materials: vec![Material {
            diffuse: [0.9, 0.6, 0.3, 1.0],
            ..Material::default()
        }],
        draws: vec![draw],
    }
}

fn v(x: f32, y: f32) -> Vec3 {
    Vec3::new(x, y, 0.0)
}

/// Both backends: coverage identical, colors identical (unlit).
fn both_agree(p: &Prepared) -> Rgba8 {
    let (q, sentinel) = with_sentinel(p).unwrap();
    let gpu = render_prepared(&q);
    let cpu = litmus::cpu::render(&q);
    let m = compare(&gpu, &cpu, &Coverage::Alpha(sentinel)).unwrap();
    assert_eq!(m.coverage_mismatches, 0, "{}", m.report());
    assert_eq!(m.max_diff, 0, "{}", m.report());
    gpu
}

/// A grid of n x n cells over [x0, x0 + size]^2, each split into two triangles (alternating
/// diagonals), with jittered interior vertices: a closed mesh of many small triangles.
fn grid(x0: f32, y0: f32, size: f32, n: usize, jitter: f32) -> Vec<[Vec3; 3]> {
    let mut pts = vec![vec![Vec3::ZERO; n + 1]; n + 1];
    let mut seed = 12345u32;
    let mut rnd = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
    };
    for (i, row) in pts.iter_mut().enumerate() {
        for (j, p) in row.iter_mut().enumerate() {
            let interior = i > 0 && j > 0 && i < n && j < n;
            let (jx, jy) = if interior {
                (rnd() * jitter, rnd() * jitter)
            } else {
                (0.0, 0.0)
            };
            *p = v(
                x0 + size * j as f32 / n as f32 + jx,
                y0 + size * i as f32 / n as f32 + jy,
            );
        }
    }
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (pts[i][j], pts[i][j + 1], pts[i + 1][j], pts[i + 1][j + 1]);
            if (i + j) % 2 == 0 {
                tris.push([a, c, b]);
                tris.push([b, c, d]);
            } else {
                tris.push([a, c, d]);
                tris.push([a, d, b]);
            }
        }
    }
    tris
}

#[test]
fn a_closed_mesh_covers_every_interior_pixel_exactly_once() {
    // 40x40 cells of about 1.7 pixels: 3,200 triangles, many pixel centres on shared edges.
    let (w, h) = (80, 80);
    let p = window_scene(w, h, &grid(4.0, 4.0, 70.0, 40, 0.9));
    let counts = litmus::cpu::coverage_counts(&p);
    // The square [4, 74]^2 holds pixel centres 4.5 ..= 73.5: columns and rows 4..=73.
    for y in 0..h {
        for x in 0..w {
            let inside = (4..74).contains(&x) && (4..74).contains(&y);
            let c = counts[(y * w + x) as usize];
            assert_eq!(c, inside as u32, "pixel ({x}, {y}) covered {c} times");
        }
    }
    both_agree(&p);
}

#[test]
fn vertices_on_pixel_centres_and_edges_through_them() {
    // Every vertex on a pixel centre: the grid without jitter, cell size 2 pixels.
    let (w, h) = (40, 40);
    let p = window_scene(w, h, &grid(4.5, 4.5, 30.0, 15, 0.0));
    let counts = litmus::cpu::coverage_counts(&p);
    let total: u32 = counts.iter().sum();
    // Centres with 4.5 <= c < 34.5 under the top-left rule: 30 x 30 pixels.
    assert_eq!(total, 30 * 30);
    assert!(counts.iter().all(|&c| c <= 1));
    assert_eq!(
        counts[(4 * w + 4) as usize],
        1,
        "top-left corner centre is in"
    );
    assert_eq!(
        counts[(34 * w + 34) as usize],
        0,
        "bottom-right corner centre is out"
    );
    both_agree(&p);
}

#[test]
fn a_fan_around_one_point_covers_each_pixel_once() {
    let (w, h) = (64, 64);
    let centre = v(32.0, 32.0); // on a pixel corner
    let n = 37;
    let ring: Vec<Vec3> = (0..n)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / n as f32;
            v(32.0 + 27.3 * a.cos(), 32.0 + 27.3 * a.sin())
        })
        .collect();
    // Counter-clockwise on screen (y down) means decreasing angle.
    let tris: Vec<[Vec3; 3]> = (0..n)
        .map(|i| [centre, ring[(i + 1) % n], ring[i]])
        .collect();
    let p = window_scene(w, h, &tris);
    let counts = litmus::cpu::coverage_counts(&p);
    assert!(counts.iter().all(|&c| c <= 1), "a pixel was covered twice");
    for (x, y) in [(31, 31), (32, 31), (31, 32), (32, 32)] {
        assert_eq!(
            counts[(y * w + x) as usize],
            1,
            "pixel ({x}, {y}) next to the centre"
        );
    }
    both_agree(&p);
}

#[test]
fn slivers_and_sub_pixel_triangles() {
    let (w, h) = (48, 32);
    let mut tris = vec![
        // Long thin slivers, nearly horizontal and nearly vertical.
        [v(1.0, 3.2), v(47.0, 3.9), v(1.0, 3.6)],
        [v(5.3, 1.0), v(5.9, 31.0), v(5.6, 1.0)],
        // Diagonal sliver.
        [v(8.0, 8.0), v(40.0, 30.0), v(8.3, 8.1)],
    ];
    // Sub-pixel triangles, some covering a centre, some not.
    for i in 0..12 {
        let x = 12.0 + 2.5 * i as f32;
        tris.push([v(x + 0.3, 12.3), v(x + 0.3, 12.8), v(x + 0.8, 12.3)]);
        tris.push([v(x + 0.6, 20.6), v(x + 0.6, 20.9), v(x + 0.9, 20.6)]);
    }
    let p = window_scene(w, h, &tris);
    let img = both_agree(&p);
    // (12.5, 12.5) lies in the first sub-pixel triangle.
    assert_eq!(img.get(12, 12), [unorm(0.9), unorm(0.6), unorm(0.3), 255]);
    let counts = litmus::cpu::coverage_counts(&p);
    assert_eq!(counts[(12 * w + 12) as usize], 1);
    assert_eq!(
        counts[(20 * w + 12) as usize],
        0,
        "centre (12.5, 20.5) is left of a 0.3-pixel triangle"
    );
}

#[test]
fn very_large_coordinates_are_clipped() {
    let (w, h) = (50, 40);
    let tris = vec![
        [v(-1.0e6, -1.0e6), v(-1.0e6, 2.0e6), v(3.0e6, -1.0e6)],
        [v(25.0, -9.0e5), v(26.0, 9.0e5), v(60.0, 20.0)],
    ];
    let p = window_scene(w, h, &tris);
    let counts = litmus::cpu::coverage_counts(&p);
    assert!(
        counts.iter().all(|&c| c >= 1),
        "the huge triangle covers the whole image"
    );
    both_agree(&p);
}

#[test]
fn tiny_and_odd_image_sizes() {
    for (w, h) in [(1, 1), (1, 7), (13, 1), (97, 61), (65, 129)] {
        let tris = grid(-0.3, -0.2, (w.max(h)) as f32 + 0.7, 5, 0.3);
        let p = window_scene(w, h, &tris);
        let counts = litmus::cpu::coverage_counts(&p);
        assert!(
            counts.iter().all(|&c| c == 1),
            "{w}x{h}: every pixel exactly once: {counts:?}"
        );
        let img = both_agree(&p);
        assert_eq!((img.width, img.height), (w, h));
    }
}

#[test]
fn cpu_render_is_identical_for_any_thread_count() {
    // Every shading mode: each reads other attributes and writes bands of its own.
    for shading in litmus::scene::Shading::ALL {
        let mut p = prepared(litmus::scene::DEFAULT_SCENE_TOML);
        p.scene.lighting.shading = shading;
        p.scene.lighting.two_sided = shading == litmus::scene::Shading::Gouraud;
        let reference = litmus::cpu::render(&p);
        for threads in [1, 2, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let img = pool.install(|| litmus::cpu::render(&p));
            assert!(
                img == reference,
                "{}: {threads} threads gave a different image",
                shading.name()
            );
        }
    }
}
