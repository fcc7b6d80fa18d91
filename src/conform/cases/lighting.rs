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

/// A lit case of the sphere with material `m` as given, lit by `lights`.
fn sphere_case(name: String, mode: Shading, lights: Vec<Light>, m: Material) -> Case {
    lit(name, mode, |s| {
        s.lights = lights;
        s.materials.push(("m".into(), m));
        s.objects.push(sphere());
    })
}

/// Each term of the equation alone and together, and the angle of incidence.
fn term_cases(out: &mut Vec<Case>) {
    let black = gray(0.0);
    let alone = Material {
        ambient: black,
        diffuse: black,
        ..Material::default()
    };
    let terms = [
        (
            "emissive",
            Material {
                emission: rgb(0.35, 0.6, 0.2),
                ..alone
            },
        ),
        (
            "ambient",
            Material {
                ambient: rgb(0.6, 0.4, 0.3),
                ..alone
            },
        ),
        (
            "diffuse",
            Material {
                diffuse: rgb(0.7, 0.45, 0.3),
                ..alone
            },
        ),
        (
            "specular",
            Material {
                specular: gray(0.9),
                shininess: 20.0,
                ..alone
            },
        ),
        (
            "all",
            Material {
                emission: rgb(0.05, 0.02, 0.0),
                ..material()
            },
        ),
    ];
    for (term, m) in terms {
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.term.{term}.{}", mode.name()),
                mode,
                vec![key_light()],
                m,
            ));
        }
    }
    for angle in [0, 30, 60, 89] {
        let a = (angle as f32).to_radians();
        let light = Light {
            direction: Vec3::new(0.0, decimals(-a.sin(), 6), decimals(-a.cos(), 6)),
            ..super::light(LightKind::Directional)
        };
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.directional.angle_{angle}.{}", mode.name()),
                mode,
                vec![light],
                material(),
            ));
        }
    }
}

/// A point light at `position`, attenuated by `k`.
fn point(position: Vec3, k: [f32; 3]) -> Light {
    Light {
        position,
        attenuation: k,
        ..light(LightKind::Point)
    }
}

/// Point-light attenuation: each coefficient alone, and the light at several distances.
fn attenuation_cases(out: &mut Vec<Case>) {
    for (tag, k) in [
        ("constant", [2.0, 0.0, 0.0]),
        ("linear", [0.0, 0.5, 0.0]),
        ("quadratic", [0.0, 0.0, 0.25]),
        ("mixed", [0.5, 0.2, 0.05]),
    ] {
        let light = point(Vec3::new(1.0, 1.0, 2.0), k);
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.point.attenuation_{tag}.{}", mode.name()),
                mode,
                vec![light],
                material(),
            ));
        }
    }
    for (tag, d) in [("1_5", 1.5), ("2", 2.0), ("3", 3.0), ("5", 5.0)] {
        let light = point(Vec3::new(0.0, 0.0, d), [0.2, 0.1, 0.1]);
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.point.distance_{tag}.{}", mode.name()),
                mode,
                vec![light],
                material(),
            ));
        }
    }
}

/// A spot light at `position` shining along `direction`.
fn spot(position: Vec3, direction: Vec3, cutoff: f32, exponent: f32) -> Light {
    Light {
        position,
        direction,
        cutoff,
        exponent,
        ..light(LightKind::Spot)
    }
}

/// Spotlights: the cutoff, the cone aimed off the quad, the exponent.
fn spot_cases(out: &mut Vec<Case>) {
    // Spots shine straight at a quad facing the camera: the cone's footprint is a disc.
    let quad = Object {
        rotate: Vec3::new(90.0, 0.0, 0.0),
        scale: Vec3::splat(2.0),
        ..object(MeshSource::Plane { divisions: 12 }, "m")
    };
    let on_quad = |name: String, mode: Shading, light: Light| {
        lit(name, mode, |s| {
            s.lights.push(light);
            s.materials.push(("m".into(), material()));
            s.objects.push(quad.clone());
        })
    };
    let default_exponent = Light::default().exponent;
    for cutoff in [5, 10, 20, 30, 45, 60, 90] {
        let light = spot(
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(0.0, 0.0, -1.0),
            cutoff as f32,
            default_exponent,
        );
        for mode in MODES {
            out.push(on_quad(
                format!("litmus.lighting.spot.cutoff_{cutoff}.{}", mode.name()),
                mode,
                light,
            ));
        }
    }
    // The spot aimed past the quad's centre: the cone's edge crosses it.
    for off in [0, 15, 30] {
        let a = (off as f32).to_radians();
        let direction = Vec3::new(decimals(a.sin(), 6), 0.0, decimals(-a.cos(), 6));
        let light = spot(Vec3::new(0.0, 0.0, 2.0), direction, 20.0, 2.0);
        for mode in MODES {
            out.push(on_quad(
                format!("litmus.lighting.spot.off_axis_{off}.{}", mode.name()),
                mode,
                light,
            ));
        }
    }
    for exponent in [0, 1, 4, 16, 64, 128] {
        let light = spot(
            Vec3::new(0.0, 0.0, 2.5),
            Vec3::new(0.0, 0.0, -1.0),
            50.0,
            exponent as f32,
        );
        for mode in MODES {
            out.push(on_quad(
                format!("litmus.lighting.spot.exponent_{exponent}.{}", mode.name()),
                mode,
                light,
            ));
        }
    }
}

/// The shininess from 0 to 128, and the local and infinite viewer.
fn specular_cases(out: &mut Vec<Case>) {
    for s in [0, 1, 2, 5, 10, 20, 50, 100, 128] {
        let m = Material {
            ambient: gray(0.1),
            diffuse: rgb(0.5, 0.3, 0.2),
            specular: gray(0.9),
            shininess: s as f32,
            ..Material::default()
        };
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.shininess.s_{s}.{}", mode.name()),
                mode,
                vec![key_light()],
                m,
            ));
        }
    }
    for (viewer, local) in [("local", true), ("infinite", false)] {
        for kind in KINDS {
            for mode in MODES {
                out.push(lit(
                    format!(
                        "litmus.lighting.viewer.{viewer}.{}.{}",
                        kind.name(),
                        mode.name()
                    ),
                    mode,
                    |s| {
                        s.lighting.local_viewer = local;
                        sphere_lit_by(s, light_of(kind));
                    },
                ));
            }
        }
    }
}

/// Two-sided lighting seen from inside a sphere.
fn two_sided_cases(out: &mut Vec<Case>) {
    // The camera inside a large sphere sees its back faces; the lights are inside too.
    let inside = Object {
        scale: Vec3::splat(6.0),
        ..sphere()
    };
    for (sided, on) in [("off", false), ("on", true)] {
        for kind in KINDS {
            let mut light = light_of(kind);
            if kind == LightKind::Directional {
                // Shining the other way: from behind the camera, onto the inside it sees.
                light.direction = -light.direction;
            }
            for mode in MODES {
                out.push(lit(
                    format!(
                        "litmus.lighting.two_sided.{sided}.{}.{}",
                        kind.name(),
                        mode.name()
                    ),
                    mode,
                    |s| {
                        s.lighting.two_sided = on;
                        s.lights.push(light);
                        s.materials.push(("m".into(), material()));
                        s.objects.push(inside.clone());
                    },
                ));
            }
        }
    }
}

/// One to sixteen lights at once.
fn light_count_cases(out: &mut Vec<Case>) {
    for count in [1, 2, 4, 8, 16] {
        let mut lights = Vec::new();
        for i in 0..count {
            let a = std::f32::consts::TAU * i as f32 / count as f32;
            let (s, c) = a.sin_cos();
            let colored = |l: Light| Light {
                diffuse: rgb(
                    decimals(0.3 + 0.2 * c.abs(), 3),
                    0.25,
                    decimals(0.3 + 0.2 * s.abs(), 3),
                ),
                specular: gray(0.3),
                ..l
            };
            let round = |x: f32| decimals(x, 4);
            lights.push(colored(match i % 3 {
                0 => Light {
                    direction: Vec3::new(round(-c * 0.6), -0.5, round(-0.6 - 0.2 * s)),
                    ..light(LightKind::Directional)
                },
                1 => point(
                    Vec3::new(round(2.5 * c), 1.5, round(2.5 + s)),
                    [1.0, 0.1, 0.02],
                ),
                _ => spot(
                    Vec3::new(round(c), 2.5, 2.5),
                    Vec3::new(round(-c * 0.3), -0.7, -0.7),
                    35.0,
                    4.0,
                ),
            }));
        }
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.lights.count_{count}.{}", mode.name()),
                mode,
                lights.clone(),
                material(),
            ));
        }
    }
}

/// Colored lights and the global ambient light.
fn color_cases(out: &mut Vec<Case>) {
    for (tag, c) in [
        ("red", rgb(1.0, 0.1, 0.1)),
        ("green", rgb(0.1, 1.0, 0.1)),
        ("blue", rgb(0.1, 0.1, 1.0)),
        ("white", gray(1.0)),
    ] {
        let light = Light {
            diffuse: c,
            specular: c,
            ambient: gray(0.05),
            ..key_light()
        };
        for mode in MODES {
            out.push(sphere_case(
                format!("litmus.lighting.color.{tag}.{}", mode.name()),
                mode,
                vec![light],
                material(),
            ));
        }
    }
    for (tag, g) in [("0", 0.0), ("0_25", 0.25), ("0_5", 0.5), ("1", 1.0)] {
        for mode in MODES {
            out.push(lit(
                format!("litmus.lighting.global_ambient.{tag}.{}", mode.name()),
                mode,
                |s| {
                    s.lighting.global_ambient = gray(g);
                    sphere_lit_by(s, key_light());
                },
            ));
        }
    }
}
