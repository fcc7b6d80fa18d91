// Your lighting function for litmus: the OpenGL standard lighting model of the lecture
// ("Light and Material"), written by you. `litmus grade THIS_FILE.glsl` checks it term by term
// against litmus's model; `litmus render --shader THIS_FILE.glsl` and `litmus view --shader
// THIS_FILE.glsl` show it. docs/grading.md walks through a grade.
//
//   color = e_mat + a_global*a_mat
//         + sum_i att_i * spot_i * ( a_i*a_mat + max(n.l_i,0)*d_i*d_mat
//                                    + f_i*max(n.h_i,0)^S*s_i*s_mat )
//
// with h_i = normalize(l_i + v) (Blinn's half vector), f_i = 1 where n.l_i > 0 and 0
// elsewhere, att_i = 1/(k0 + k1*d + k2*d^2) for point and spot lights (1 for directional),
// spot_i = max(-l_i.s, 0)^exponent inside the cone (-l_i.s >= cos(cutoff)), 0 outside (1 for
// other lights). The sum is clamped to [0, 1]; the alpha is the material's diffuse alpha.
//
// This file replaces litmus's shaders/lighting.glsl whole: define helpers of any name beside
// the one function litmus calls. It is compiled into the vertex stage (flat and Gouraud
// shading light the vertices) and into the fragment stage (Phong shading lights each pixel).
// `#include "file.glsl"` takes a file beside this one.
//
// What litmus gives you (shaders/layout.glsl, included before this file):
//
//   frame.lights[i]          for i in 0 .. light_count()-1, each a Light:
//     .position.xyz            world position (point and spot lights)
//     .direction.xyz           unit direction the light travels (directional and spot lights)
//     .ambient.rgb             a_i
//     .diffuse.rgb             d_i  (the lecture's I_D)
//     .specular.rgb            s_i  (the lecture's I_s)
//     .attenuation.xyz         k0, k1, k2
//     .spot_cos_cutoff         cos(cutoff), the cosine of the cone's half angle
//     .spot_exponent           the spot exponent
//   light_count()            how many lights there are
//   light_kind(i)            LIGHT_DIRECTIONAL, LIGHT_POINT or LIGHT_SPOT
//   frame.global_ambient.rgb a_global
//   material.ambient.rgb     a_mat
//   material.diffuse         d_mat (the lecture's C_D); its .a is the output alpha
//   material.specular.rgb    s_mat (the lecture's C_s)
//   material.emission.rgb    e_mat
//   material.shininess       S
//
// The arguments: p is the world-space position being lit, n the unit normal there (litmus
// renormalizes it after interpolation and flips it for back faces under two-sided lighting), v
// the unit vector toward the eye (the local viewer) or the camera's backward axis (the
// infinite viewer). All three are in world space.

vec4 light_and_material(vec3 p, vec3 n, vec3 v) {
    // A start: the emission alone. Add the ambient, diffuse and specular terms, light by light.
    vec3 color = material.emission.rgb;
    return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);
}
