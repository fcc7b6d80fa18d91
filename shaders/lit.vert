#version 450
#define VARYING out
// One vertex shader for every shading mode; build.rs compiles a variant per mode with
// SHADING_UNLIT | SHADING_FLAT | SHADING_GOURAUD | SHADING_PHONG and optionally INTERP_SCREEN.
#include "layout.glsl"
#include "lighting.glsl"
#include "varyings.glsl"

layout(location = LOCATION_POSITION) in vec3 in_position;
// The vertex normal; for flat shading, the geometric normal of this corner's triangle (flat
// draws a triangle list of corners, since a vertex shared by triangles has several).
layout(location = LOCATION_NORMAL) in vec3 in_normal;

void main() {
    vec4 world = object.model * vec4(in_position, 1.0);
    gl_Position = frame.projection * frame.view * world;
#if defined(MUTANT_SUBPIXEL_OFFSET)
    // A third of a pixel to the right at 640 pixels wide, a twelfth at 160 (NDC spans 2).
    gl_Position.x += 0.001 * gl_Position.w;
#endif
#if defined(SHADING_PHONG)
    v_world = world.xyz;
    v_normal = object.normal_matrix * in_normal;
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT)
#if defined(SHADING_FLAT)
    // Every vertex of the triangle is lit with the face normal; the provoking (first) vertex's
    // color is the one rasterization keeps.
    vec3 n = normalize(object.normal_matrix * in_normal);
#elif defined(MUTANT_UNNORMALIZED_NORMAL)
    vec3 n = object.normal_matrix * in_normal;
#else
    vec3 n = normalize(object.normal_matrix * in_normal);
#endif
    vec3 v = view_vector(world.xyz);
    v_front = light_and_material(world.xyz, n, v);
#if defined(MUTANT_TWO_SIDED_SIGN)
    v_back = v_front;
#else
    v_back = two_sided() ? light_and_material(world.xyz, -n, v) : v_front;
#endif
#if defined(REPORT_NONFINITE)
    v_front = report_nonfinite(v_front);
    v_back = report_nonfinite(v_back);
#endif
#if defined(REPORT_LOOP_LIMIT)
    v_front = report_loop_limit(v_front);
    v_back = report_loop_limit(v_back);
#endif
#endif
}
