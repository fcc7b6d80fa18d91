// Vertex -> fragment interface for each shading mode. INTERP_SCREEN selects screen-space linear
// interpolation (the seed's Gouraud scanline formulas); the default is perspective-correct.
#if defined(INTERP_SCREEN)
#define INTERP noperspective
#else
#define INTERP smooth
#endif

#if defined(SHADING_PHONG)
layout(location = 0) INTERP VARYING vec3 v_world;
layout(location = 1) INTERP VARYING vec3 v_normal;
#elif defined(SHADING_GOURAUD)
layout(location = 0) INTERP VARYING vec4 v_front;
layout(location = 1) INTERP VARYING vec4 v_back;
#elif defined(SHADING_FLAT)
layout(location = 0) flat VARYING vec4 v_front;
layout(location = 1) flat VARYING vec4 v_back;
#endif

#if defined(REPORT_NONFINITE)
// `litmus grade` only: the lighting function's value replaced by where it is not finite (red: a
// NaN in a channel, green: an infinity, black: finite), since an 8-bit image shows a NaN as 0.
// Both the functions and the bits (exponent all ones: a zero mantissa an infinity, else a NaN):
// under its fast-math rules a driver may fold either test away, seldom both.
vec4 report_nonfinite(vec4 c) {
    uvec4 b = floatBitsToUint(c);
    bvec4 special = equal(b & 0x7f800000u, uvec4(0x7f800000u));
    bvec4 mantissa = notEqual(b & 0x007fffffu, uvec4(0u));
    bool nan = any(isnan(c)) || any(bvec4(uvec4(special) & uvec4(mantissa)));
    bool inf = any(isinf(c)) || any(bvec4(uvec4(special) & uvec4(not(mantissa))));
    return vec4(nan ? 1.0 : 0.0, inf ? 1.0 : 0.0, 0.0, 1.0);
}
#endif

#if defined(REPORT_LOOP_LIMIT)
// `litmus grade` on lavapipe only: every loop's turns counted and the bool set once they reach
// 65,534, where lavapipe ends the shader's loops, by the pass src/gpu/loop_limit.rs runs over
// the SPIR-V; the function's value replaced by blue where it was set, black elsewhere.
bool litmus_loop_limit_reached = false;
uint litmus_loop_turns = 0u;
vec4 report_loop_limit(vec4 c) {
    return vec4(0.0, 0.0, litmus_loop_limit_reached ? 1.0 : 0.0, 1.0);
}
#endif
