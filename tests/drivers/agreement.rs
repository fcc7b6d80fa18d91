//! GPU (lavapipe) against the CPU reference model on a matrix of scenes:
//! shading mode x light type x shininess x viewer x sidedness, for geometry fully inside the view,
//! crossing the near plane, and crossing the image borders. Validation is on throughout.
//!
//! Agreement required in every scene: identical coverage, at least 99.9% of covered pixels
//! identical in every channel, none more than 2 levels apart.
//!
//! `cargo test` draws every 7th scene of the 720 (103 scenes: 7 is prime to every axis's
//! length, so each value of each axis is drawn); the second tier (`cargo test -- --ignored`,
//! which CI runs) draws all 720, with docs/guide.md's figures asserted.

use crate::common;

use std::sync::Arc;

use litmus::check::check_with;
use litmus::gpu::{Context, DeviceChoice, RenderDesc, Renderer, ValidationLog};
use litmus::judge::Judge;
use litmus::scene::{Prepared, Shading};

const GEOMETRY: [(&str, &str); 3] = [
    (
        "inside",
        "[camera]
        eye = [0, 1.5, 6]
        target = [0, 0, 0]
        [[object]]
        mesh = { sphere = { stacks = 12, slices = 24 } }
        translate = [-1.2, 0, 0]
        [[object]]
        mesh = { cube = {} }
        translate = [1.3, 0, 0]
        rotate = [20, 30, 0]
        scale = 0.7
        [[object]]
        mesh = { plane = { divisions = 4 } }
        translate = [0, -1, 0]
        scale = 2.2",
    ),
    (
        "near_plane",
        "[camera]
        eye = [0, 0.3, 3]
        target = [0, 0, 0]
        near = 0.5
        [[object]]
        mesh = { sphere = { stacks = 16, slices = 32 } }
        translate = [0.9, 0, 2.6]
        [[object]]
        mesh = { plane = { divisions = 6 } }
        translate = [0, -0.6, 0]
        scale = 8
        [[object]]
        mesh = { torus = { rings = 24, sides = 12, minor_radius = 0.3 } }
        rotate = [70, 0, 0]",
    ),
    (
        "borders",
        "[camera]
        eye = [0, 0, 5]
        [[object]]
        mesh = { sphere = { stacks = 12, slices = 24 } }
        translate = [-2.4, 1.2, 0]
        scale = 1.2
        [[object]]
        mesh = { torus = { rings = 32, sides = 12, minor_radius = 0.35 } }
        rotate = [90, 0, 0]
        scale = 2.6
        [[object]]
        mesh = { cube = {} }
        translate = [2.6, -1.4, 0.5]
        rotate = [10, 40, 0]",
    ),
];

const LIGHTS: [(&str, &str); 3] = [
    (
        "directional",
        "type = \"directional\"\ndirection = [-0.3, -0.5, -0.8]",
    ),
    (
        "point",
        "type = \"point\"\nposition = [1.5, 2.0, 2.5]\nattenuation = [1.0, 0.05, 0.01]",
    ),
    (
        "spot",
        "type = \"spot\"\nposition = [0.5, 3.0, 3.0]\ndirection = [-0.1, -0.7, -0.7]\ncutoff = 32\nexponent = 10",
    ),
];

// The figures docs/guide.md gives for the matrix on lavapipe, asserted below.
/// Pixels covered on both backends, summed over the 720 scenes.
const COVERED_PIXELS: u64 = 8_783_280;
/// Of those, the share with identical colours (documented: 99.997%).
const IDENTICAL_PERCENT: f64 = 99.997;
/// The worst scene's share of identical pixels (documented: 99.94%; measured 99.9605%, 99.9473%
/// while the vertex stage summed its products in lavapipe's order but the window positions were
/// not yet rounded as lavapipe rounds them, which moved which pixels of the lighting round one
/// level apart).
const WORST_SCENE_PERCENT: f64 = 99.94;
/// The largest channel difference anywhere (documented: 1 level of 255).
const MAX_DIFF: u8 = 1;
// The same figures on SwiftShader, in its own profile (docs/guide.md).
/// Measured 8,782,560 (lavapipe's differ: other snapping, 4 subpixel bits instead of 8).
const SS_COVERED_PIXELS: u64 = 8_782_560;
/// Measured 99.9960%.
const SS_IDENTICAL_PERCENT: f64 = 99.995;
/// Measured 99.6615%.
const SS_WORST_SCENE_PERCENT: f64 = 99.6;
const SS_MAX_DIFF: u8 = 1;

const SHININESS: [f32; 5] = [0.0, 1.0, 10.0, 50.0, 128.0];

/// Which scenes of the matrix a test draws: every `stride`-th in the loops' order.
#[derive(Clone, Copy)]
struct Sample {
    stride: usize,
    /// The number of scenes that gives.
    scenes: usize,
}

const WHOLE: Sample = Sample {
    stride: 1,
    scenes: 720,
};
const EVERY_7TH: Sample = Sample {
    stride: 7,
    scenes: 103,
};

// The sample's figures, as the whole matrix's above (measured, asserted by the tier-1 tests).
/// lavapipe: covered pixels of the 103 scenes.
const SAMPLE_COVERED_PIXELS: u64 = 1_251_895;
/// Measured 99.9970% (the worst scene, 99.9605%, is in the sample).
const SAMPLE_IDENTICAL_PERCENT: f64 = 99.996;
/// SwiftShader: measured 1,251,789 covered, 99.9918% identical.
const SS_SAMPLE_COVERED_PIXELS: u64 = 1_251_789;
const SS_SAMPLE_IDENTICAL_PERCENT: f64 = 99.991;

fn scene_text(
    geometry: &str,
    light: &str,
    shading: Shading,
    shininess: f32,
    local_viewer: bool,
    two_sided: bool,
) -> String {
    format!(
        "[image]
        width = 160
        height = 120
        background = [0.1, 0.1, 0.15]
        [lighting]
        shading = \"{}\"
        global_ambient = [0.15, 0.15, 0.15]
        local_viewer = {local_viewer}
        two_sided = {two_sided}
        [[light]]
        {light}
        diffuse = [0.9, 0.85, 0.8]
        specular = [1.0, 1.0, 1.0]
        ambient = [0.05, 0.05, 0.05]
        [material.m]
        ambient = [0.25, 0.2, 0.15]
        diffuse = [0.7, 0.45, 0.3]
        specular = [0.9, 0.9, 0.9]
        shininess = {shininess}
        {}",
        shading.name(),
        geometry.replace("[[object]]", "[[object]]\nmaterial = \"m\"")
    )
}

/// The clip planes (bits as in `cpu::clip::outcode`) that some triangle of the scene straddles.
fn straddled_planes(p: &Prepared) -> u32 {
    let s = &p.scene;
    let vp = s
        .camera
        .projection(s.image.width as f32 / s.image.height as f32)
        * s.camera.view();
    let mut planes = 0;
    for d in &p.draws {
        for t in 0..d.mesh.triangle_count() {
            let tri = d.mesh.corners(t);
            let codes = tri.map(|v| {
                litmus::cpu::clip::outcode(
                    vp * (d.model * glam::Vec3::from(v.position).extend(1.0)),
                )
            });
            if codes[0] & codes[1] & codes[2] == 0 {
                planes |= codes[0] | codes[1] | codes[2];
            }
        }
    }
    planes
}

#[test]
fn the_matrix_geometry_crosses_what_it_claims_to() {
    let planes: Vec<u32> = GEOMETRY
        .iter()
        .map(|(_, g)| {
            straddled_planes(&common::prepared(&scene_text(
                g,
                LIGHTS[0].1,
                Shading::Phong,
                1.0,
                true,
                false,
            )))
        })
        .collect();
    assert_eq!(planes[0], 0, "inside: nothing needs clipping");
    assert_ne!(
        planes[1] & (1 << 4),
        0,
        "near_plane: triangles cross the near plane (z = 0)"
    );
    assert_eq!(
        planes[2] & 0b1111,
        0b1111,
        "borders: triangles cross all four image borders"
    );
}

/// What the matrix gave on one device.
struct Figures {
    scenes: usize,
    covered: u64,
    identical: u64,
    worst_percent: f64,
    worst_diff: u8,
    coverage_mismatches: u64,
    /// Under the spec's bounds: pixels the spec leaves open, summed.
    open: u64,
    /// Scenes outside the documented bounds, with their figures.
    failures: Vec<String>,
    /// Scenes also drawn with the generic pipelines (compared byte for byte).
    generic_compared: usize,
}

impl Figures {
    fn percent(&self) -> f64 {
        100.0 * self.identical as f64 / self.covered as f64
    }
}

/// Render the sample's scenes on `device` and check each against the model (with the device's
/// profile), with the validation layer on.
fn run_matrix(
    sample: Sample,
    device: DeviceChoice,
    max_diff: u8,
    worst_scene_percent: f64,
) -> Figures {
    run_matrix_judged(sample, device, Judge::Auto, max_diff, worst_scene_percent)
}

/// The matrix judged as `judge` says: under the spec's bounds a scene fails when the device is
/// outside them (with `max_diff` levels of tolerance), whatever the raw figures.
fn run_matrix_judged(
    sample: Sample,
    device: DeviceChoice,
    judge: Judge,
    max_diff: u8,
    worst_scene_percent: f64,
) -> Figures {
    let log = Arc::new(ValidationLog::default());
    let ctx = Arc::new(Context::new(true, &device, log.clone()).expect("Vulkan context"));
    let mut f = Figures {
        scenes: 0,
        covered: 0,
        identical: 0,
        worst_percent: 100.0,
        worst_diff: 0,
        coverage_mismatches: 0,
        open: 0,
        failures: Vec::new(),
        generic_compared: 0,
    };
    // One renderer for the matrix: each geometry reloads its meshes, the pipelines stay (one per
    // shading mode and light configuration). Beside it, with the Auto judge, the generic
    // pipelines, whose images must be byte-identical to the specialized ones.
    let first = common::prepared(&scene_text(
        GEOMETRY[0].1,
        LIGHTS[0].1,
        Shading::Phong,
        1.0,
        true,
        false,
    ));
    let desc = RenderDesc {
        width: first.scene.image.width,
        height: first.scene.image.height,
        slots: 1,
        depth: false,
        hdr: false,
        generic: false,
    };
    let generic_desc = RenderDesc {
        generic: true,
        ..desc
    };
    let mut renderer = Renderer::new(ctx.clone(), &first, &desc).expect("renderer");
    let mut generic = (judge == Judge::Auto)
        .then(|| Renderer::new(ctx.clone(), &first, &generic_desc).expect("generic renderer"));
    let mut index = 0;
    for (gname, geometry) in GEOMETRY {
        let base = common::prepared(&scene_text(
            geometry,
            LIGHTS[0].1,
            Shading::Phong,
            1.0,
            true,
            false,
        ));
        renderer.load(&base, &desc).expect("load");
        if let Some(g) = &mut generic {
            g.load(&base, &generic_desc).expect("load");
        }
        for shading in Shading::ALL {
            for (lname, light) in LIGHTS {
                for shininess in SHININESS {
                    for local_viewer in [true, false] {
                        for two_sided in [false, true] {
                            index += 1;
                            if (index - 1) % sample.stride != 0 {
                                continue;
                            }
                            let p = common::prepared(&scene_text(
                                geometry,
                                light,
                                shading,
                                shininess,
                                local_viewer,
                                two_sided,
                            ));
                            // Same meshes as the renderer's: keep its Arcs, take this scene's settings.
                            let frame = Prepared {
                                scene: p.scene.clone(),
                                materials: p.materials.clone(),
                                draws: base.draws.clone(),
                            };
                            let checked = check_with(&mut renderer, &frame, judge).expect("render");
                            let m = checked.metrics.clone();
                            let name = format!(
                                "{gname}.{lname}.{}.shininess_{shininess}.{}.{}",
                                shading.name(),
                                if local_viewer { "local" } else { "infinite" },
                                if two_sided { "two_sided" } else { "one_sided" }
                            );
                            if let Some(g) = &mut generic {
                                // (check_with renders with a sentinel background: render both here.)
                                let image = g.render(&frame).expect("generic render").image;
                                let special = renderer.render(&frame).expect("render").image;
                                f.generic_compared += 1;
                                if image.pixels != special.pixels {
                                    f.failures.push(format!(
                                        "{name}: the generic pipeline's image differs from the specialized one's"
                                    ));
                                }
                            }
                            f.scenes += 1;
                            f.covered += m.covered_both;
                            f.identical += m.covered_identical;
                            f.worst_percent = f.worst_percent.min(m.covered_identical_percent());
                            f.worst_diff = f.worst_diff.max(m.max_diff);
                            f.coverage_mismatches += m.coverage_mismatches;
                            assert!(
                                m.covered_both > 1000,
                                "{name}: too little covered ({})",
                                m.covered_both
                            );
                            if let Some(b) = checked.bounds(max_diff) {
                                f.open += b.uncertain;
                                if !b.holds(max_diff) {
                                    f.failures.push(format!("{name}: {b:?}"));
                                }
                            } else if m.coverage_mismatches != 0
                                || m.max_diff > max_diff
                                || m.covered_identical_percent() < worst_scene_percent
                            {
                                f.failures.push(format!(
                                    "{name}: {} coverage mismatches, {:.3}% identical, max difference {}",
                                    m.coverage_mismatches,
                                    m.covered_identical_percent(),
                                    m.max_diff
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
    let device = ctx.device_name().to_string();
    drop(renderer);
    drop(generic);
    drop(ctx);
    assert_eq!(log.count(), 0, "validation messages: {:?}", log.messages());
    eprintln!(
        "agreement on {device} ({judge:?}): {} scenes, {} covered pixels, {} coverage mismatches, {} open pixels, {:.4}% identical, worst scene {:.4}%, max difference {}",
        f.scenes,
        f.covered,
        f.coverage_mismatches,
        f.open,
        f.percent(),
        f.worst_percent,
        f.worst_diff
    );
    assert_eq!(index, 720, "the whole matrix");
    assert_eq!(f.scenes, sample.scenes);
    if judge == Judge::Auto {
        assert_eq!(f.generic_compared, f.scenes, "every scene drawn both ways");
    }
    assert!(
        f.failures.is_empty(),
        "{} of {} scenes on {device} disagree (documented: coverage identical, every scene at least {worst_scene_percent}% identical, at most {max_diff} level(s) apart):\n{}",
        f.failures.len(),
        f.scenes,
        f.failures.join("\n")
    );
    f
}

#[test]
fn gpu_and_cpu_agree_on_a_sample_of_the_matrix() {
    let f = run_matrix(EVERY_7TH, common::lavapipe(), MAX_DIFF, WORST_SCENE_PERCENT);
    assert_eq!(f.covered, SAMPLE_COVERED_PIXELS, "covered pixels");
    assert!(
        f.percent() >= SAMPLE_IDENTICAL_PERCENT,
        "{:.4}%",
        f.percent()
    );
}

#[test]
#[ignore = "tier 2 (CI): all 720 scenes, lavapipe, exact and generic pipelines"]
fn gpu_and_cpu_agree_on_the_scene_matrix() {
    let f = run_matrix(WHOLE, common::lavapipe(), MAX_DIFF, WORST_SCENE_PERCENT);
    // docs/guide.md's figures, asserted: a regression from any of them fails here.
    assert_eq!(
        f.covered, COVERED_PIXELS,
        "covered pixels (coverage is the model's)"
    );
    assert!(
        f.percent() >= IDENTICAL_PERCENT,
        "{:.4}% of covered pixels identical, documented {IDENTICAL_PERCENT}%",
        f.percent()
    );
}

/// The spec's bounds hold on both drivers without their exact profiles: the verdict litmus
/// gives a driver it does not know.
fn spec_bounds_hold_on_both_drivers(sample: Sample) {
    if !common::require_swiftshader() {
        return;
    }
    for device in [common::lavapipe(), common::swiftshader()] {
        let f = run_matrix_judged(sample, device, Judge::Spec, 2, 0.0);
        assert!(f.failures.is_empty());
        // The bounds must stay narrow to mean anything. Measured: 2.5% of the covered pixels
        // open at lavapipe's 8 subpixel bits, 30.4% at SwiftShader's 4 (these small images
        // are mostly edges at a sixteenth of a pixel); tests/drivers/mutants.rs shows what they catch.
        assert!(
            (f.open as f64) < 0.35 * f.covered as f64,
            "{} of {} pixels open",
            f.open,
            f.covered
        );
    }
}

#[test]
fn both_drivers_are_inside_the_spec_bounds_on_a_sample_of_the_matrix() {
    spec_bounds_hold_on_both_drivers(EVERY_7TH);
}

#[test]
#[ignore = "tier 2 (CI): all 720 scenes, both drivers, judged by the spec's bounds"]
fn both_drivers_are_inside_the_spec_bounds_on_the_scene_matrix() {
    spec_bounds_hold_on_both_drivers(WHOLE);
}

#[test]
fn swiftshader_and_its_model_agree_on_a_sample_of_the_matrix() {
    if !common::require_swiftshader() {
        return;
    }
    let f = run_matrix(
        EVERY_7TH,
        common::swiftshader(),
        SS_MAX_DIFF,
        SS_WORST_SCENE_PERCENT,
    );
    assert_eq!(f.covered, SS_SAMPLE_COVERED_PIXELS, "covered pixels");
    assert!(
        f.percent() >= SS_SAMPLE_IDENTICAL_PERCENT,
        "{:.4}%",
        f.percent()
    );
}

#[test]
#[ignore = "tier 2 (CI): all 720 scenes, SwiftShader, exact and generic pipelines"]
fn swiftshader_and_its_model_agree_on_the_scene_matrix() {
    if !common::require_swiftshader() {
        return;
    }
    let f = run_matrix(
        WHOLE,
        common::swiftshader(),
        SS_MAX_DIFF,
        SS_WORST_SCENE_PERCENT,
    );
    // Same geometry, SwiftShader's own rules: its coverage differs from lavapipe's.
    assert_eq!(
        f.covered, SS_COVERED_PIXELS,
        "covered pixels on SwiftShader"
    );
    assert!(
        f.percent() >= SS_IDENTICAL_PERCENT,
        "{:.4}% of covered pixels identical on SwiftShader, documented {SS_IDENTICAL_PERCENT}%",
        f.percent()
    );
}

/// Screen-space interpolation on both backends, for geometry that needs no clipping: lavapipe
/// 22.3 loses noperspective attributes on clipped triangles (docs/rasterization.md, "A lavapipe
/// bug litmus found"), so clipped geometry is checked against the model's own invariants below.
#[test]
fn screen_space_interpolation_agrees_without_clipping() {
    let log = Arc::new(ValidationLog::default());
    let ctx =
        Arc::new(Context::new(true, &common::lavapipe(), log.clone()).expect("Vulkan context"));
    let (gname, geometry) = GEOMETRY[0];
    let text = |shading: Shading, light: &str, shininess: f32| {
        scene_text(geometry, light, shading, shininess, true, false)
            .replace("[lighting]", "[lighting]\ninterpolation = \"screen\"")
    };
    let base = common::prepared(&text(Shading::Gouraud, LIGHTS[0].1, 1.0));
    assert_eq!(straddled_planes(&base), 0);
    let desc = RenderDesc {
        width: base.scene.image.width,
        height: base.scene.image.height,
        slots: 1,
        depth: false,
        hdr: false,
        generic: false,
    };
    let mut renderer = Renderer::new(ctx.clone(), &base, &desc).expect("renderer");
    let mut scenes = 0;
    for shading in [Shading::Gouraud, Shading::Phong] {
        for (lname, light) in LIGHTS {
            for shininess in SHININESS {
                let p = common::prepared(&text(shading, light, shininess));
                assert_eq!(
                    p.scene.lighting.interpolation,
                    litmus::scene::Interpolation::Screen
                );
                let frame = Prepared {
                    scene: p.scene.clone(),
                    materials: p.materials.clone(),
                    draws: base.draws.clone(),
                };
                let m = check_with(&mut renderer, &frame, Judge::Auto)
                    .expect("render")
                    .metrics;
                let name = format!(
                    "{gname}.{lname}.{}.shininess_{shininess}.screen",
                    shading.name()
                );
                assert_eq!(m.coverage_mismatches, 0, "{name}: {}", m.report());
                assert!(
                    m.max_diff <= 2 && m.covered_identical_percent() >= 99.9,
                    "{name}: {}",
                    m.report()
                );
                scenes += 1;
            }
        }
    }
    drop(renderer);
    drop(ctx);
    assert_eq!(scenes, 30);
    assert_eq!(log.count(), 0, "validation messages: {:?}", log.messages());
}

/// Clipping with screen-space interpolation keeps a constant attribute constant in the model,
/// at the near plane and at the image borders (the case lavapipe 22.3 gets wrong).
#[test]
fn clipped_screen_space_attributes_stay_exact_in_the_model() {
    let bug = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/bugs/lavapipe-noperspective-clip.toml"
    ))
    .unwrap();
    for (tag, text) in [
        ("near plane", bug.clone()),
        (
            "borders",
            bug.replace("eye = [0.0, 0.3, 3.0]", "eye = [0.0, 2.0, 3.0]")
                .replace("near = 0.5", "near = 0.1"),
        ),
    ] {
        let p = common::prepared(&text);
        let planes = straddled_planes(&p);
        assert_ne!(planes, 0, "{tag}: the scene must need clipping");
        for shading in [Shading::Gouraud, Shading::Phong] {
            let mut q = p.clone();
            q.scene.lighting.shading = shading;
            let img = litmus::cpu::render(&q);
            let floor = [
                common::unorm(0.4),
                common::unorm(0.26),
                common::unorm(0.17),
                255,
            ];
            let covered: Vec<[u8; 4]> = common::pixels(&img)
                .map(|(_, _, c)| c)
                .filter(|c| *c != [0, 0, 0, 255])
                .collect();
            assert!(covered.len() > 4000, "{tag}: {} covered", covered.len());
            assert!(
                covered.iter().all(|c| *c == floor),
                "{tag} {}: a clipped pixel lost the floor color",
                shading.name()
            );
        }
    }
}
