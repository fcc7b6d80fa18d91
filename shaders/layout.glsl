// The interface between the Rust host and the shaders: descriptor sets, blocks, push constants.
// Defined once here; build.rs reflects the compiled SPIR-V and asserts at compile time that the
// #[repr(C)] mirrors in src/gpu/layout.rs have the same member offsets and sizes.
// Every block is padded explicitly to a multiple of 16 bytes so its size is visible in SPIR-V.

// MAX_LIGHTS, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, SET_FRAME, SET_MATERIAL and the vertex
// locations are macros build.rs passes from src/interface.rs: defined once, for both sides.

struct Light {
    vec4 position;       // world position (point, spot)
    vec4 direction;      // unit direction the light travels (directional, spot)
    vec4 ambient;        // a_i
    vec4 diffuse;        // d_i   (the seed's I_D)
    vec4 specular;       // s_i   (the seed's I_s)
    vec4 attenuation;    // k0, k1, k2, unused
    float spot_cos_cutoff;
    float spot_exponent;
    int kind;            // LIGHT_DIRECTIONAL | LIGHT_POINT | LIGHT_SPOT
    int _pad0;
};

// Set 0: per-frame data.
layout(std140, set = SET_FRAME, binding = 0) uniform FrameUniforms {
    mat4 view;
    mat4 projection;
    vec4 eye;            // world-space eye position (local viewer)
    vec4 viewer_axis;    // unit camera backward axis: v for the infinite viewer
    vec4 global_ambient; // a_global
    int light_count;
    int local_viewer;
    int two_sided;
    int _pad0;
    Light lights[MAX_LIGHTS];
} frame;

// Set 1: one descriptor set per material.
layout(std140, set = SET_MATERIAL, binding = 0) uniform MaterialUniforms {
    vec4 ambient;        // a_mat
    vec4 diffuse;        // d_mat (the seed's C_D); its alpha is the output alpha
    vec4 specular;       // s_mat (the seed's C_s)
    vec4 emission;       // e_mat
    float shininess;     // S
    float _pad0;
    float _pad1;
    float _pad2;
} material;

// Push constants: per-object transforms.
layout(push_constant, std430) uniform ObjectPush {
    mat4 model;
    mat3 normal_matrix;  // inverse transpose of model's upper 3x3
} object;
