//! The lighting equation at one point, every intermediate value kept: what `litmus explain`
//! prints. Built from the very functions of `model/lighting.rs`, in the same order, so its sum is the
//! model's color bit for bit (unit-tested against `unclamped`).

use glam::Vec3;

use crate::model::lighting::{
    Environment, LightParams, MaterialParams, ambient, attenuation, diffuse, emissive, specular,
    spot, to_light,
};
use crate::scene::LightKind;

/// One light's part of the sum.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LightTerms {
    /// The light's index in the scene.
    pub index: usize,
    /// Its kind: `directional`, `point` or `spot`.
    pub kind: &'static str,
    /// Unit vector toward the light.
    pub(crate) l: [f32; 3],
    /// Distance to the light (0 for a directional light).
    pub(crate) d: f32,
    /// normalize(l + v), Blinn's half vector.
    pub(crate) h: [f32; 3],
    pub(crate) n_dot_l: f32,
    pub(crate) n_dot_h: f32,
    /// 1 / (k0 + k1 d + k2 d^2), 1 for directional lights.
    pub(crate) attenuation: f32,
    /// The spot factor, 1 for other lights.
    pub(crate) spot: f32,
    /// -l . s against cos(cutoff), spot lights only.
    pub(crate) spot_cos: Option<f32>,
    pub(crate) spot_cos_cutoff: Option<f32>,
    /// a_i * a_mat
    pub ambient: [f32; 3],
    /// max(n.l, 0) * d_i * d_mat
    pub diffuse: [f32; 3],
    /// f * max(n.h, 0)^S * s_i * s_mat
    pub specular: [f32; 3],
    /// attenuation * spot * (ambient + diffuse + specular)
    pub(crate) contribution: [f32; 3],
}

/// The equation at one point.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Terms {
    pub(crate) p: [f32; 3],
    pub(crate) n: [f32; 3],
    pub(crate) v: [f32; 3],
    /// e_mat
    pub(crate) emissive: [f32; 3],
    /// a_global * a_mat
    pub(crate) global_ambient: [f32; 3],
    /// Each enabled light's part.
    pub lights: Vec<LightTerms>,
    /// The sum before the clamp.
    pub(crate) sum: [f32; 3],
    /// clamp(sum, 0, 1), with the diffuse alpha.
    pub(crate) color: [f32; 4],
    /// The specular exponent S.
    pub shininess: f32,
}

fn kind_name(k: LightKind) -> &'static str {
    match k {
        LightKind::Directional => "directional",
        LightKind::Point => "point",
        LightKind::Spot => "spot",
    }
}

/// Half vector as `specular` forms it (zero when l + v is).
fn half(l: Vec3, v: Vec3) -> Vec3 {
    let lv = l + v;
    let len = lv.length();
    if len > 0.0 { lv / len } else { Vec3::ZERO }
}

fn light_terms(
    index: usize,
    light: &LightParams,
    m: &MaterialParams,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> (LightTerms, Vec3) {
    let (l, d) = to_light(light, p);
    let (att, sp) = (attenuation(light, d), spot(light, l));
    let scale = att * sp;
    let (a, df, s) = (
        ambient(m, light.ambient),
        diffuse(m, l, n, light.diffuse),
        specular(m, l, n, v, light.specular),
    );
    let contribution = scale * (a + df + s);
    let h = half(l, v);
    let is_spot = light.kind == LightKind::Spot;
    let t = LightTerms {
        index,
        kind: kind_name(light.kind),
        l: l.to_array(),
        d,
        h: h.to_array(),
        n_dot_l: n.dot(l),
        n_dot_h: h.dot(n),
        attenuation: att,
        spot: sp,
        spot_cos: is_spot.then(|| (-l).dot(light.direction)),
        spot_cos_cutoff: is_spot.then_some(light.spot_cos_cutoff),
        ambient: a.to_array(),
        diffuse: df.to_array(),
        specular: s.to_array(),
        contribution: contribution.to_array(),
    };
    (t, contribution)
}

/// The equation at world position `p`, unit normal `n`, toward-the-eye `v`, every term kept.
/// `sum` is `lighting::unclamped` exactly: the same operations in the same order.
pub fn explain(env: &Environment, m: &MaterialParams, p: Vec3, n: Vec3, v: Vec3) -> Terms {
    let e = emissive(m);
    let g = ambient(m, env.global_ambient);
    let mut sum = e + g;
    let mut lights = Vec::new();
    for (i, light) in env.lights.iter().enumerate() {
        let (t, c) = light_terms(i, light, m, p, n, v);
        sum += c;
        lights.push(t);
    }
    Terms {
        p: p.to_array(),
        n: n.to_array(),
        v: v.to_array(),
        emissive: e.to_array(),
        global_ambient: g.to_array(),
        lights,
        sum: sum.to_array(),
        color: sum
            .clamp(Vec3::ZERO, Vec3::ONE)
            .extend(m.diffuse.w)
            .to_array(),
        shininess: m.shininess,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lighting::unclamped;

    /// On the default scene's lights and materials, at many points and normals: the explained
    /// sum is the model's, bit for bit.
    #[test]
    fn the_explained_sum_is_the_models() {
        let scene = crate::scene::Scene::builtin_default();
        let env = Environment::from_scene(&scene);
        let mut k = 0u32;
        for (_, mat) in &scene.materials {
            let m = MaterialParams::from(mat);
            for i in 0..500 {
                k = k.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let f = |s: u32| ((k >> s) & 1023) as f32 / 512.0 - 1.0;
                let p = Vec3::new(f(0) * 3.0, f(10) * 2.0, f(20) * 3.0);
                let n = Vec3::new(f(3), f(13), f(23) + 0.01).normalize();
                let v = env.view_vector(p);
                let t = explain(&env, &m, p, n, v);
                assert_eq!(t.sum, unclamped(&env, &m, p, n, v).to_array(), "point {i}");
                assert_eq!(t.lights.len(), scene.lights.len());
            }
        }
    }
}
