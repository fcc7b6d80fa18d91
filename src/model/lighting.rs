//! The OpenGL standard lighting model, term by term with the seed's names. Pure functions of the
//! scene's values: no pixels, no devices.
//! Its GLSL twin is shaders/lighting.glsl: keep the two identical, function for function.
//!
//!   color = e_mat + a_global*a_mat
//!         + sum_i att_i * spot_i * ( a_i*a_mat + max(n.l_i,0)*d_i*d_mat + f_i*max(n.h_i,0)^S*s_i*s_mat )
//!
//! All arithmetic is f32, in the same order as the shader, so the two agree to rounding.

use glam::{Vec3, Vec4};

use crate::scene::{self, LightKind};

/// A light as the equation sees it: the values the shader's `Light` struct holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightParams {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// The light's position in world space (unused by a directional light).
    pub position: Vec3,
    /// Unit direction the light travels.
    pub direction: Vec3,
    /// The light's ambient color (a_light, a_i in the equation).
    pub ambient: Vec3,
    /// The light's diffuse color (d_i).
    pub diffuse: Vec3,
    /// The light's specular color (s_i).
    pub specular: Vec3,
    /// k0, k1, k2.
    pub(crate) attenuation: Vec3,
    pub(crate) spot_cos_cutoff: f32,
    pub(crate) spot_exponent: f32,
}

impl From<&scene::Light> for LightParams {
    fn from(l: &scene::Light) -> Self {
        let rgb = |c: [f32; 4]| Vec3::new(c[0], c[1], c[2]);
        LightParams {
            kind: l.kind,
            position: l.position,
            direction: l.direction,
            ambient: rgb(l.ambient),
            diffuse: rgb(l.diffuse),
            specular: rgb(l.specular),
            attenuation: Vec3::from(l.attenuation),
            spot_cos_cutoff: l.cutoff.to_radians().cos(),
            spot_exponent: l.exponent,
        }
    }
}

/// A material as the equation sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialParams {
    /// The material's ambient reflectance (a_mat).
    pub ambient: Vec3,
    /// The material's diffuse reflectance (d_mat); its alpha is the fragment's.
    pub diffuse: Vec4,
    /// The material's specular reflectance (s_mat).
    pub specular: Vec3,
    /// The material's emission (e_mat).
    pub emission: Vec3,
    /// The specular exponent (S).
    pub shininess: f32,
}

impl From<&scene::Material> for MaterialParams {
    fn from(m: &scene::Material) -> Self {
        let rgb = |c: [f32; 4]| Vec3::new(c[0], c[1], c[2]);
        MaterialParams {
            ambient: rgb(m.ambient),
            diffuse: Vec4::from(m.diffuse),
            specular: rgb(m.specular),
            emission: rgb(m.emission),
            shininess: m.shininess,
        }
    }
}

/// Everything the equation reads besides the surface point: the shader's per-frame block.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The eye's position in world space (v points to it for the local viewer).
    pub eye: Vec3,
    /// v for the infinite viewer: the camera's backward axis.
    pub(crate) viewer_axis: Vec3,
    pub(crate) global_ambient: Vec3,
    pub(crate) local_viewer: bool,
    /// Whether back faces are lit with the flipped normal.
    pub two_sided: bool,
    /// The enabled lights.
    pub lights: Vec<LightParams>,
    /// What is evaluated: the whole equation or one term (`render --term`).
    pub term: scene::Term,
}

impl Environment {
    /// The environment of a scene (its global ambient, viewer, two-sided flag and lights).
    pub fn from_scene(s: &scene::Scene) -> Environment {
        let g = s.lighting.global_ambient;
        Environment {
            eye: s.camera.eye,
            viewer_axis: s.camera.backward(),
            global_ambient: Vec3::new(g[0], g[1], g[2]),
            local_viewer: s.lighting.local_viewer,
            two_sided: s.lighting.two_sided,
            lights: s.lights.iter().map(LightParams::from).collect(),
            term: s.lighting.term,
        }
    }

    /// v: toward the eye for the local viewer, the camera's backward axis for the infinite viewer.
    #[inline(always)]
    pub fn view_vector(&self, p: Vec3) -> Vec3 {
        if self.local_viewer {
            (self.eye - p).normalize()
        } else {
            self.viewer_axis
        }
    }
}

/// Emissive: light originating from the object itself.
#[inline(always)]
pub(crate) fn emissive(m: &MaterialParams) -> Vec3 {
    m.emission
}

/// Ambient: undirected light times the ambient material color.
#[inline(always)]
pub(crate) fn ambient(m: &MaterialParams, a_light: Vec3) -> Vec3 {
    a_light * m.ambient
}

/// Diffuse: Lambert's cosine law, max(l.n, 0) * I_D * C_D.
#[inline(always)]
pub(crate) fn diffuse(m: &MaterialParams, l: Vec3, n: Vec3, i_d: Vec3) -> Vec3 {
    l.dot(n).max(0.0) * i_d * m.diffuse.truncate()
}

/// Specular: Blinn-Phong, f * max(h.n, 0)^S * I_s * C_s with h = normalize(l + v).
/// f = 1 only where n.l > 0; S = 0 gives a factor of 1 there (pow(0, 0) is never evaluated).
#[inline(always)]
pub(crate) fn specular(m: &MaterialParams, l: Vec3, n: Vec3, v: Vec3, i_s: Vec3) -> Vec3 {
    if n.dot(l) <= 0.0 {
        return Vec3::ZERO;
    }
    let s = m.shininess;
    let mut factor = 1.0;
    if s != 0.0 {
        let lv = l + v;
        let len = lv.length();
        let hn = if len > 0.0 {
            (lv / len).dot(n).max(0.0)
        } else {
            0.0
        };
        factor = if hn > 0.0 { hn.powf(s) } else { 0.0 };
    }
    factor * i_s * m.specular
}

/// The unit vector from p toward the light, and the distance (0 for a directional light).
#[inline(always)]
pub(crate) fn to_light(light: &LightParams, p: Vec3) -> (Vec3, f32) {
    match light.kind {
        LightKind::Directional => (-light.direction, 0.0),
        _ => {
            let to_light = light.position - p;
            let d = to_light.length();
            (to_light / d, d)
        }
    }
}

/// 1 / (k0 + k1*d + k2*d^2) for point and spot lights, 1 for directional lights.
#[inline(always)]
pub(crate) fn attenuation(light: &LightParams, d: f32) -> f32 {
    if light.kind == LightKind::Directional {
        return 1.0;
    }
    let k = light.attenuation;
    1.0 / (k.x + k.y * d + k.z * d * d)
}

/// max(-l.s, 0)^exponent inside the cone (-l.s >= cos(cutoff)), 0 outside; 1 for other lights.
#[inline(always)]
pub(crate) fn spot(light: &LightParams, l: Vec3) -> f32 {
    if light.kind != LightKind::Spot {
        return 1.0;
    }
    let c = (-l).dot(light.direction);
    if c < light.spot_cos_cutoff {
        return 0.0;
    }
    if light.spot_exponent == 0.0 {
        return 1.0;
    }
    let c = c.max(0.0);
    if c > 0.0 {
        c.powf(light.spot_exponent)
    } else {
        0.0
    }
}

/// The whole model at world position p with unit normal n; v is the unit vector toward the eye.
/// RGB clamped to [0, 1]; alpha is the material's diffuse alpha.
#[inline(always)]
pub fn light_and_material(
    env: &Environment,
    m: &MaterialParams,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec4 {
    (unclamped(env, m, p, n, v).clamp(Vec3::ZERO, Vec3::ONE)).extend(m.diffuse.w)
}

/// The sum before the final clamp (for HDR output and for tests of single terms).
// The model's functions are always inlined: the CPU model calls them per fragment (Phong) from
// its tile loop, where being one function with it is worth a sixth of the frame.
#[inline(always)]
pub(crate) fn unclamped(env: &Environment, m: &MaterialParams, p: Vec3, n: Vec3, v: Vec3) -> Vec3 {
    if env.term != scene::Term::Full {
        return one_term(env, m, p, n, v);
    }
    let mut color = emissive(m) + ambient(m, env.global_ambient);
    for light in &env.lights {
        let (l, d) = to_light(light, p);
        let scale = attenuation(light, d) * spot(light, l);
        color += scale
            * (ambient(m, light.ambient)
                + diffuse(m, l, n, light.diffuse)
                + specular(m, l, n, v, light.specular));
    }
    color
}

/// One term of the sum alone (`render --term`), the same selection as the shader's SPEC_TERM.
/// Out of line: the whole equation's loop above stays as small as it was.
#[inline(never)]
fn one_term(env: &Environment, m: &MaterialParams, p: Vec3, n: Vec3, v: Vec3) -> Vec3 {
    use scene::Term;
    let term = env.term;
    if term == Term::Normal {
        return n * 0.5 + 0.5;
    }
    let mut color = match term {
        Term::Emissive => emissive(m),
        Term::Ambient => ambient(m, env.global_ambient),
        _ => Vec3::ZERO,
    };
    for light in &env.lights {
        let (l, d) = to_light(light, p);
        if term == Term::NDotL {
            return Vec3::splat(l.dot(n).max(0.0));
        }
        let scale = attenuation(light, d) * spot(light, l);
        color += scale
            * match term {
                Term::Ambient => ambient(m, light.ambient),
                Term::Diffuse => diffuse(m, l, n, light.diffuse),
                Term::Specular => specular(m, l, n, v, light.specular),
                _ => Vec3::ZERO,
            };
    }
    color
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat() -> MaterialParams {
        MaterialParams::from(&scene::Material::default())
    }

    fn env(lights: Vec<LightParams>) -> Environment {
        Environment {
            eye: Vec3::new(0.0, 0.0, 5.0),
            viewer_axis: Vec3::Z,
            global_ambient: Vec3::ZERO,
            local_viewer: true,
            two_sided: false,
            lights,
            term: scene::Term::Full,
        }
    }

    #[test]
    fn shininess_zero_gives_full_specular_where_lit() {
        let mut m = mat();
        m.specular = Vec3::ONE;
        let l = Vec3::new(0.0, 0.6, 0.8);
        assert_eq!(specular(&m, l, Vec3::Z, Vec3::X, Vec3::ONE), Vec3::ONE);
        assert_eq!(specular(&m, -l, Vec3::Z, Vec3::X, Vec3::ONE), Vec3::ZERO);
    }

    #[test]
    fn quadratic_attenuation_at_distance_two_is_a_quarter() {
        let light = LightParams::from(&scene::Light {
            kind: LightKind::Point,
            attenuation: [0.0, 0.0, 1.0],
            ..Default::default()
        });
        assert_eq!(attenuation(&light, 2.0), 0.25);
    }

    #[test]
    fn spot_is_zero_outside_the_cone() {
        let light = LightParams::from(&scene::Light {
            kind: LightKind::Spot,
            direction: Vec3::new(0.0, -1.0, 0.0),
            cutoff: 30.0,
            ..Default::default()
        });
        // l points from the surface to the light; the light travels along -Y.
        assert_eq!(spot(&light, Vec3::Y), 1.0);
        let outside = Vec3::new(40f32.to_radians().sin(), 40f32.to_radians().cos(), 0.0);
        assert_eq!(spot(&light, outside), 0.0);
    }

    #[test]
    fn diffuse_follows_lamberts_law() {
        let light = LightParams::from(&scene::Light {
            direction: Vec3::new(0.0, -0.6, -0.8),
            ..Default::default()
        });
        let c = light_and_material(&env(vec![light]), &mat(), Vec3::ZERO, Vec3::Z, Vec3::Z);
        assert!((c.x - 0.8 * 0.8).abs() < 1e-6, "{c}");
        assert_eq!(c.w, 1.0);
    }
}
