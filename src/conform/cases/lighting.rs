//! The built-in suite's lighting cases: every term, attenuation, spotlights, shininess, the
//! viewer, two-sided lighting, many lights, colors.

use super::*;

pub(super) fn lighting_cases(out: &mut Vec<Case>) {
    term_cases(out);
    attenuation_cases(out);
    spot_cases(out);
    specular_cases(out);
    two_sided_cases(out);
    light_count_cases(out);
    color_cases(out);
}

/// Each term of the equation alone and together, and the angle of incidence.
fn term_cases(out: &mut Vec<Case>) {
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
}

/// Point-light attenuation: each coefficient alone, and the light at several distances.
fn attenuation_cases(out: &mut Vec<Case>) {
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
}

/// Spotlights: the cutoff, the cone aimed off the quad, the exponent.
fn spot_cases(out: &mut Vec<Case>) {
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
}

/// The shininess from 0 to 128, and the local and infinite viewer.
fn specular_cases(out: &mut Vec<Case>) {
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
}

/// Two-sided lighting seen from inside a sphere.
fn two_sided_cases(out: &mut Vec<Case>) {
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
}

/// One to sixteen lights at once.
fn light_count_cases(out: &mut Vec<Case>) {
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
}

/// Colored lights and the global ambient light.
fn color_cases(out: &mut Vec<Case>) {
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
