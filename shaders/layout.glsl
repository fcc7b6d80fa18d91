// The interface between the Rust host and the shaders: descriptor sets, blocks, push constants.
// Defined once here; build.rs reflects the compiled SPIR-V and asserts at compile time that the
// #[repr(C)] mirrors in src/gpu/layout.rs have the same member offsets and sizes.
// Every block is padded explicitly to a multiple of 16 bytes so its size is visible in SPIR-V.

// MAX_LIGHTS, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, SET_FRAME, SET_MATERIAL and the vertex
// locations are macros build.rs passes from src/shader_interface.rs: defined once, for both sides.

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
    // The light configuration: config[config_index] = (light count, local viewer, two-sided, 0),
    // config_index always 0, read by the accessors below through the index. lavapipe (Mesa 22.3)
    // inlines the values a block holds at a fixed offset where they decide a loop or a branch,
    // compiling the shader again whenever they change: the generic pipeline would be compiled
    // once per light configuration (docs/performance.md). Two entries, so that no compiler can
    // take the index for a constant.
    int config_index;
    int _pad0;
    int _pad1;
    int _pad2;
    ivec4 config[2];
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

// Specialization constants: the scene's light configuration, fixed when a pipeline is made, so the
// driver compiles only the lights the scene has (no loop over a uniform count, no branch on each
// light's kind), as GL's fixed-function path compiles a program for the enabled lights.
// SPEC_GENERIC, the default, reads the value from the frame block instead: the generic pipeline,
// which draws any configuration. Both give the same pixels (tests/drivers/agreement.rs).
layout(constant_id = SPEC_ID_LIGHT_COUNT) const int SPEC_LIGHT_COUNT = SPEC_GENERIC;
layout(constant_id = SPEC_ID_LIGHT_KINDS) const int SPEC_LIGHT_KINDS = 0;  // 2 bits a light
layout(constant_id = SPEC_ID_LOCAL_VIEWER) const int SPEC_LOCAL_VIEWER = SPEC_GENERIC;
layout(constant_id = SPEC_ID_TWO_SIDED) const int SPEC_TWO_SIDED = SPEC_GENERIC;

// What the pipeline writes: TERM_FULL (the normal render) or one term alone (`render --term`).
layout(constant_id = SPEC_ID_TERM) const int SPEC_TERM = TERM_FULL;

ivec4 light_config() {
    return frame.config[frame.config_index];
}

int light_count() {
    return SPEC_LIGHT_COUNT != SPEC_GENERIC ? SPEC_LIGHT_COUNT : light_config().x;
}

int light_kind(int i) {
    return SPEC_LIGHT_COUNT != SPEC_GENERIC ? (SPEC_LIGHT_KINDS >> (2 * i)) & 3 : frame.lights[i].kind;
}

bool local_viewer() {
    return SPEC_LOCAL_VIEWER != SPEC_GENERIC ? SPEC_LOCAL_VIEWER != 0 : light_config().y != 0;
}

bool two_sided() {
    return SPEC_TWO_SIDED != SPEC_GENERIC ? SPEC_TWO_SIDED != 0 : light_config().z != 0;
}

// The v the lighting function is handed (its third argument): toward the eye for the local
// viewer, the camera's backward axis for the infinite viewer. Here rather than in lighting.glsl,
// so a user's file (--shader), which replaces that one, need not define it.
vec3 view_vector(vec3 p) {
#if defined(MUTANT_INFINITE_VIEWER)
    return frame.viewer_axis.xyz;
#endif
    return local_viewer() ? normalize(frame.eye.xyz - p) : frame.viewer_axis.xyz;
}
