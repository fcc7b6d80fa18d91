// The OpenGL standard lighting model, term by term with the seed's names.
// Its Rust twin is src/model/lighting.rs: keep the two identical, function for function.
//
//   color = e_mat + a_global*a_mat
//         + sum_i att_i * spot_i * ( a_i*a_mat + max(n.l_i,0)*d_i*d_mat + f_i*max(n.h_i,0)^S*s_i*s_mat )

// This file is the lighting function `litmus grade` checks: a user's file (--shader) replaces it
// whole, against the names of layout.glsl (docs/grading.md).
//
// MUTANT_* macros are the catalogue of known mistakes (src/shader_interface.rs SHADER_MUTANTS): each
// compiled at run time for `litmus grade`'s diagnosis and `--mistake NAME`, and for measuring
// what the conformance suite catches (LITMUS_MUTANT, tests/drivers/mutants.rs). Without one defined,
// this is the model.

// Emissive: light originating from the object itself.
vec3 emissive() {
#if defined(MUTANT_NO_EMISSIVE)
    return vec3(0.0);
#endif
    return material.emission.rgb;
}

// Ambient: undirected light times the ambient material color.
vec3 ambient(vec3 a_light) {
#if defined(MUTANT_NO_AMBIENT)
    return vec3(0.0);
#endif
    return a_light * material.ambient.rgb;
}

// Diffuse: Lambert's cosine law, max(l.n, 0) * I_D * C_D.
vec3 diffuse(vec3 l, vec3 n, vec3 I_D) {
#if defined(MUTANT_NO_DIFFUSE)
    return vec3(0.0);
#endif
#if defined(MUTANT_NDOTL_UNCLAMPED)
    return dot(l, n) * I_D * material.diffuse.rgb;
#endif
    return max(dot(l, n), 0.0) * I_D * material.diffuse.rgb;
}

// Specular: Blinn-Phong, f * max(h.n, 0)^S * I_s * C_s with h = normalize(l + v).
// f = 1 only where the light reaches the front of the surface (n.l > 0). S = 0 gives a factor of 1
// there: pow(0, 0) is never evaluated.
vec3 specular(vec3 l, vec3 n, vec3 v, vec3 I_s) {
#if defined(MUTANT_NO_SPECULAR)
    return vec3(0.0);
#endif
#if !defined(MUTANT_SPECULAR_UNGATED)
    if (dot(n, l) <= 0.0) {
        return vec3(0.0);
    }
#endif
    float S = material.shininess;
    float factor = 1.0;
    if (S != 0.0) {
#if defined(MUTANT_REFLECTION)
        // Phong's reflection vector instead of Blinn's half vector.
        float hn = max(dot(reflect(-l, n), v), 0.0);
#elif defined(MUTANT_HALF_UNNORMALIZED)
        // h = l + v, never divided by its length.
        float hn = max(dot(l + v, n), 0.0);
#else
        vec3 lv = l + v;
        float len = length(lv);
        float hn = len > 0.0 ? max(dot(lv / len, n), 0.0) : 0.0;
#endif
        factor = hn > 0.0 ? pow(hn, S) : 0.0;
    }
    return factor * I_s * material.specular.rgb;
}

// 1 / (k0 + k1*d + k2*d^2) for point and spot lights, 1 for directional lights.
float attenuation(Light L, float d) {
#if defined(MUTANT_NO_ATTENUATION)
    return 1.0;
#endif
    if (L.kind == LIGHT_DIRECTIONAL) {
        return 1.0;
    }
#if defined(MUTANT_NO_QUADRATIC)
    return 1.0 / (L.attenuation.x + L.attenuation.y * d);
#endif
    return 1.0 / (L.attenuation.x + L.attenuation.y * d + L.attenuation.z * d * d);
}

// max(-l.s, 0)^exponent inside the cone (-l.s >= cos(cutoff)), 0 outside; 1 for other lights.
float spot(Light L, vec3 l) {
#if defined(MUTANT_NO_SPOT)
    return 1.0;
#endif
    if (L.kind != LIGHT_SPOT) {
        return 1.0;
    }
    float c = dot(-l, L.direction.xyz);
#if defined(MUTANT_CUTOFF_ANGLE)
    // The angle to the axis (radians) compared with the cutoff's cosine.
    if (acos(c) > L.spot_cos_cutoff) {
        return 0.0;
    }
#elif !defined(MUTANT_SPOT_NO_CUTOFF)
    if (c < L.spot_cos_cutoff) {
        return 0.0;
    }
#endif
#if defined(MUTANT_SPOT_NO_EXPONENT)
    return 1.0;
#endif
    if (L.spot_exponent == 0.0) {
        return 1.0;
    }
    c = max(c, 0.0);
    return c > 0.0 ? pow(c, L.spot_exponent) : 0.0;
}

// The whole model at world position p with unit normal n; v is the unit vector toward the eye.
// With SPEC_TERM other than TERM_FULL, one term alone (`render --term`; the same selection as
// src/model/lighting.rs `unclamped`).
vec4 light_and_material(vec3 p, vec3 n, vec3 v) {
#if defined(MUTANT_VIEW_FROM_ORIGIN)
    // The eye taken to be at the origin, as in eye space; p is in world space.
    v = normalize(-p);
#endif
    if (SPEC_TERM == TERM_NORMAL) {
        return vec4(n * 0.5 + 0.5, material.diffuse.a);
    }
    vec3 color = vec3(0.0);
    if (SPEC_TERM == TERM_FULL) {
        color = emissive() + ambient(frame.global_ambient.rgb);
    } else if (SPEC_TERM == TERM_EMISSIVE) {
        color = emissive();
    } else if (SPEC_TERM == TERM_AMBIENT) {
        color = ambient(frame.global_ambient.rgb);
    }
    for (int i = 0; i < light_count(); ++i) {
        Light L = frame.lights[i];
        L.kind = light_kind(i);
        vec3 l;
        float d = 0.0;
        if (L.kind == LIGHT_DIRECTIONAL) {
#if defined(MUTANT_DIRECTIONAL_NOT_NEGATED)
            l = L.direction.xyz;
#else
            l = -L.direction.xyz;
#endif
        } else {
            vec3 to_light = L.position.xyz - p;
            d = length(to_light);
            l = to_light / d;
        }
        if (SPEC_TERM == TERM_N_DOT_L) {
            return vec4(vec3(max(dot(l, n), 0.0)), material.diffuse.a);
        }
        float scale = attenuation(L, d) * spot(L, l);
        if (SPEC_TERM == TERM_FULL) {
            color += scale * (ambient(L.ambient.rgb) + diffuse(l, n, L.diffuse.rgb) + specular(l, n, v, L.specular.rgb));
        } else if (SPEC_TERM == TERM_AMBIENT) {
            color += scale * ambient(L.ambient.rgb);
        } else if (SPEC_TERM == TERM_DIFFUSE) {
            color += scale * diffuse(l, n, L.diffuse.rgb);
        } else if (SPEC_TERM == TERM_SPECULAR) {
            color += scale * specular(l, n, v, L.specular.rgb);
        }
    }
#if defined(UNCLAMPED)
    // HDR output (frame dumps to EXR): the sum as it is.
    return vec4(color, material.diffuse.a);
#else
    return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);
#endif
}
