//! Term images (`render --term`): each quantity of the equation alone, on both backends, agreeing
//! as full renders do, and holding the values the seed's formulas give by hand.

use crate::common;

use litmus::scene::{Shading, Term};

fn with(toml: &str, shading: Shading, term: Term) -> litmus::scene::Prepared {
    let mut s = common::scene(toml);
    s.lighting.shading = shading;
    s.lighting.term = term;
    litmus::scene::prepare(&s).unwrap()
}

/// GPU (validation on) and CPU images of one term.
fn both(
    toml: &str,
    shading: Shading,
    term: Term,
) -> (litmus::pixels::Rgba8, litmus::pixels::Rgba8) {
    let p = with(toml, shading, term);
    (common::render_prepared(&p), litmus::cpu::render(&p))
}

const DEFAULT: &str = include_str!("../../examples/default.toml");
/// examples/default.toml's background, (0.04, 0.04, 0.06), in 8 bits.
const BACKGROUND: [u8; 4] = [10, 10, 15, 255];

/// Every term in every lit mode on the default scene: coverage identical, more than 99.99% of
/// the pixels identical (measured: 99.991-100%, but for Gouraud's normal image, 95.98%), and
/// every pixel but one matched within 2 levels by a pixel at most 1 away in the other image
/// (CTS's position-deviation compare). The one: where the model and lavapipe give a pixel on a
/// shared edge to different triangles (the agreement matrix's 99.996%), which the flat normal
/// image shows as a jump (1 pixel of 149,756, 6 levels).
#[test]
fn every_term_agrees_between_the_backends() {
    for term in Term::ALL {
        for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            let (gpu, cpu) = both(DEFAULT, shading, term);
            let m = litmus::metrics::compare(
                &gpu,
                &cpu,
                &litmus::metrics::Coverage::Background(BACKGROUND),
            )
            .unwrap();
            let what = format!("{} {}", term.name(), shading.name());
            assert_eq!(m.coverage_mismatches, 0, "{what}");
            let deviating = litmus::conform::position_deviation_failures(&gpu, &cpu, 2, 1)
                + litmus::conform::position_deviation_failures(&cpu, &gpu, 2, 1);
            assert!(
                deviating <= 1,
                "{what}: {deviating} pixels deviate: {}",
                m.report()
            );
            // Gouraud's normal image interpolates the steepest gradients of any (a colour
            // channel per normal component, across the spheres' small triangles): there the
            // model's plane evaluation lands 1 level from llvmpipe's on 4% of the pixels.
            let least = match (term, shading) {
                (Term::Normal, Shading::Gouraud) => 95.0,
                _ => 99.99,
            };
            assert!(
                m.covered_identical_percent() > least,
                "{what}: {}",
                m.report()
            );
            assert!(m.covered_both > 100_000, "{what}: the objects are drawn");
        }
    }
}

/// The terms add up to the picture: emissive + ambient + diffuse + specular = full, channel by
/// channel, wherever the sum is not clamped (each image is rounded once, so within 2 levels).
/// Phong's, that is, which clamps once per pixel. Gouraud clamps each vertex's sum before
/// interpolating, so near a vertex that saturated its terms add up to more than its picture
/// (the first pixel this test met: 249 against 246).
#[test]
fn the_terms_add_up_to_the_full_image() {
    let shading = Shading::Phong;
    {
        let image = |t| litmus::cpu::render(&with(DEFAULT, shading, t));
        let full = image(Term::Full);
        let parts = [Term::Emissive, Term::Ambient, Term::Diffuse, Term::Specular].map(image);
        let mut checked = 0;
        for (x, y, f) in common::pixels(&full) {
            let sum: Vec<u32> = (0..3)
                .map(|c| parts.iter().map(|p| p.get(x, y)[c] as u32).sum())
                .collect();
            if f == BACKGROUND || f[..3].contains(&255) || sum.iter().any(|&v| v > 250) {
                continue; // not covered; clamped, or nearly
            }
            for c in 0..3 {
                assert!(
                    sum[c].abs_diff(f[c] as u32) <= 2,
                    "{} at {x},{y}: terms sum to {sum:?}, full is {f:?}",
                    shading.name()
                );
            }
            checked += 1;
        }
        assert!(checked > 100_000, "{checked} pixels checked");
    }
}

/// A plane facing +Z under a directional light from 60 degrees off the normal: n.l = cos 60 =
/// 0.5 everywhere, the normal image is (0.5, 0.5, 1.0), diffuse is 0.5 * d_light * d_mat,
/// emissive is e_mat, ambient is a_global * a_mat, and an orthographic camera makes depth
/// (distance - near) / (far - near).
#[test]
fn terms_hold_the_values_the_formulas_give() {
    let toml = "[image]\nwidth = 16\nheight = 16\n\
        [camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\northo_height = 4.0\nnear = 1.0\nfar = 9.0\n\
        [lighting]\nglobal_ambient = [0.4, 0.4, 0.4, 1]\n\
        [[light]]\ntype = \"directional\"\ndirection = [0, -0.8660254, -0.5]\ndiffuse = [1, 1, 1, 1]\nspecular = [0, 0, 0, 1]\nambient = [0, 0, 0, 1]\n\
        [material.m]\nambient = [0.5, 0.25, 1.0, 1]\ndiffuse = [0.8, 0.6, 0.4, 1]\nemission = [0.1, 0.2, 0.3, 1]\nspecular = [0, 0, 0, 1]\n\
        [[object]]\nmesh = { plane = { divisions = 1 } }\nrotate = [90, 0, 0]\nscale = 4.0\nmaterial = \"m\"\n";
    let u = common::unorm;
    let expect = [
        (Term::NDotL, [u(0.5); 3]),
        (Term::Normal, [u(0.5), u(0.5), 255]),
        (Term::Diffuse, [u(0.4), u(0.3), u(0.2)]),
        (Term::Emissive, [u(0.1), u(0.2), u(0.3)]),
        (Term::Ambient, [u(0.2), u(0.1), u(0.4)]),
        (Term::Depth, [u(0.5); 3]),
    ];
    for (term, rgb) in expect {
        for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            let (gpu, cpu) = both(toml, shading, term);
            for (name, img) in [("gpu", &gpu), ("cpu", &cpu)] {
                let px = img.get(8, 8);
                for c in 0..3 {
                    assert!(
                        px[c].abs_diff(rgb[c]) <= 1,
                        "{} {} {name}: {px:?}, expected {rgb:?}",
                        term.name(),
                        shading.name()
                    );
                }
            }
        }
    }
}
