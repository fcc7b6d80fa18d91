//! Packing a prepared scene into the GPU's uniform blocks and push constants (`layout.rs`):
//! pure functions, no device, unit-tested below. The values come from the lighting model's
//! `Environment` (src/model), so both backends light with the same numbers.

use super::layout::{self, FrameUniforms, MaterialUniforms, ObjectPush};
use crate::model::lighting::{Environment, LightParams};
use crate::scene::{Draw, LightKind, Material, Prepared};

/// The per-frame uniform block for a prepared scene drawn at `width` x `height`.
pub(crate) fn frame_uniforms(frame: &Prepared, width: u32, height: u32) -> FrameUniforms {
    let s = &frame.scene;
    let env = Environment::from_scene(s);
    let mut lights = [layout::Light::default(); layout::MAX_LIGHTS];
    for (dst, l) in lights.iter_mut().zip(&env.lights) {
        *dst = light_uniforms(l);
    }
    FrameUniforms {
        view: s.camera.view().to_cols_array_2d(),
        projection: s
            .camera
            .projection(width as f32 / height as f32)
            .to_cols_array_2d(),
        eye: env.eye.extend(1.0).to_array(),
        viewer_axis: env.viewer_axis.extend(0.0).to_array(),
        global_ambient: s.lighting.global_ambient,
        config_index: 0,
        _pad0: 0,
        _pad1: 0,
        _pad2: 0,
        config: [
            [
                env.lights.len() as i32,
                env.local_viewer as i32,
                env.two_sided as i32,
                0,
            ],
            [0; 4],
        ],
        lights,
    }
}

/// One light as GLSL's `struct Light` holds it.
pub(crate) fn light_uniforms(l: &LightParams) -> layout::Light {
    layout::Light {
        position: l.position.extend(1.0).to_array(),
        direction: l.direction.extend(0.0).to_array(),
        ambient: l.ambient.extend(1.0).to_array(),
        diffuse: l.diffuse.extend(1.0).to_array(),
        specular: l.specular.extend(1.0).to_array(),
        attenuation: l.attenuation.extend(0.0).to_array(),
        spot_cos_cutoff: l.spot_cos_cutoff,
        spot_exponent: l.spot_exponent,
        kind: match l.kind {
            LightKind::Directional => layout::LIGHT_DIRECTIONAL,
            LightKind::Point => layout::LIGHT_POINT,
            LightKind::Spot => layout::LIGHT_SPOT,
        },
        _pad0: 0,
    }
}

/// A material's uniform block.
pub(crate) fn material_uniforms(m: &Material) -> MaterialUniforms {
    MaterialUniforms {
        ambient: m.ambient,
        diffuse: m.diffuse,
        specular: m.specular,
        emission: m.emission,
        shininess: m.shininess,
        ..Default::default()
    }
}

/// A draw's push constants: the model matrix and the normal matrix (mat3 columns padded).
pub(crate) fn object_push(d: &Draw) -> ObjectPush {
    let n = d.normal_matrix;
    ObjectPush {
        model: d.model.to_cols_array_2d(),
        normal_matrix: [
            n.x_axis.extend(0.0).to_array(),
            n.y_axis.extend(0.0).to_array(),
            n.z_axis.extend(0.0).to_array(),
        ],
    }
}

/// Every material's block, `stride` bytes apart, into `dst` (the mapped uniform buffer).
pub(crate) fn write_materials(dst: &mut [u8], stride: usize, materials: &[Material]) {
    for (i, m) in materials.iter().enumerate() {
        let u = material_uniforms(m);
        dst[i * stride..i * stride + size_of::<MaterialUniforms>()]
            .copy_from_slice(bytemuck::bytes_of(&u));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{self, Light, Scene};
    use glam::Vec3;

    fn prepared(lights: Vec<Light>) -> Prepared {
        let mut s = Scene {
            lights,
            ..Scene::default()
        };
        s.lighting.local_viewer = false;
        s.lighting.two_sided = true;
        scene::prepare(&s).expect("the default scene prepares")
    }

    #[test]
    fn frame_block_carries_the_lights_in_order_and_the_flags() {
        let spot = Light {
            kind: LightKind::Spot,
            position: Vec3::new(1.0, 2.0, 3.0),
            direction: Vec3::new(0.0, -1.0, 0.0),
            cutoff: 60.0,
            exponent: 8.0,
            ..Light::default()
        };
        let p = prepared(vec![Light::default(), spot]);
        let u = frame_uniforms(&p, 200, 100);
        assert_eq!(u.config_index, 0);
        assert_eq!(
            u.config,
            [[2, 0, 1, 0], [0; 4]],
            "count, local viewer, two-sided"
        );
        assert_eq!(u.lights[0].kind, layout::LIGHT_DIRECTIONAL);
        assert_eq!(u.lights[1].kind, layout::LIGHT_SPOT);
        assert_eq!(u.lights[1].position, [1.0, 2.0, 3.0, 1.0]);
        // Directions are vectors (w = 0); the cone travels as its cosine.
        assert_eq!(u.lights[1].direction, [0.0, -1.0, 0.0, 0.0]);
        assert!((u.lights[1].spot_cos_cutoff - 0.5).abs() < 1e-6);
        assert_eq!(u.lights[1].spot_exponent, 8.0);
        // Unused lights are zero.
        assert_eq!(u.lights[2], layout::Light::default());
        // Aspect 2: the projection's x scale is half its y scale.
        assert!((u.projection[0][0] * 2.0 - u.projection[1][1].abs()).abs() < 1e-5);
    }

    #[test]
    fn materials_are_written_at_their_stride() {
        let m = Material {
            shininess: 7.0,
            ..Material::default()
        };
        let mut buf = vec![0xffu8; 3 * 256];
        write_materials(&mut buf, 256, &[Material::default(), m]);
        let second: MaterialUniforms =
            bytemuck::pod_read_unaligned(&buf[256..256 + size_of::<MaterialUniforms>()]);
        assert_eq!(second.shininess, 7.0);
        assert_eq!(second.diffuse, Material::default().diffuse);
        // Past the two blocks nothing is touched.
        assert!(buf[512..].iter().all(|&b| b == 0xff));
    }

    #[test]
    fn push_constants_pad_the_normal_matrix_columns() {
        let model = glam::Mat4::from_scale_rotation_translation(
            Vec3::new(1.0, 2.0, 4.0),
            glam::Quat::from_rotation_y(0.5),
            Vec3::new(3.0, 0.0, -1.0),
        );
        let d = &Draw {
            mesh: std::sync::Arc::new(crate::scene::mesh::plane(1)),
            object: 0,
            material: 0,
            model,
            normal_matrix: glam::Mat3::from_mat4(model).inverse().transpose(),
        };
        let push = object_push(d);
        assert_eq!(push.model, d.model.to_cols_array_2d());
        for c in 0..3 {
            assert_eq!(push.normal_matrix[c][3], 0.0);
            assert_eq!(
                push.normal_matrix[c][..3],
                d.normal_matrix.col(c).to_array()
            );
        }
    }
}
