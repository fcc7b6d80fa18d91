#version 450
#define VARYING in
// One fragment shader for every shading mode (variants as in lit.vert).
#include "layout.glsl"
#include "lighting.glsl"
#include "varyings.glsl"

layout(location = 0) out vec4 out_color;

void main() {
#if defined(SHADING_PHONG)
#if defined(MUTANT_UNNORMALIZED_NORMAL)
    vec3 n = v_normal;
#else
    vec3 n = normalize(v_normal);
#endif
    // Two-sided lighting: back faces (clockwise in window space) are lit with -n.
#if !defined(MUTANT_TWO_SIDED_SIGN)
    if (two_sided() && !gl_FrontFacing) {
        n = -n;
    }
#endif
    out_color = light_and_material(v_world, n, view_vector(v_world));
#if defined(REPORT_NONFINITE)
    out_color = report_nonfinite(out_color);
#endif
#if defined(REPORT_LOOP_LIMIT)
    out_color = report_loop_limit(out_color);
#endif
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT)
    // Without two-sided lighting v_back equals v_front: a specialized pipeline then never
    // interpolates it.
    out_color = two_sided() && !gl_FrontFacing ? v_back : v_front;
#else
    // Unlit: the seed's "3D model without light simulation".
    out_color = material.diffuse;
#endif
    if (SPEC_TERM == TERM_DEPTH) {
        out_color = vec4(vec3(gl_FragCoord.z), 1.0);
    }
}
