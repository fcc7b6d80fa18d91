// A student's lighting function, written apart from litmus's shaders/lighting.glsl: the same
// model, other code (one loop, the half vector by normalize(), pow without litmus's guards).
// tests/drivers/grade.rs grades it (every term passes) and makes each catalogued mistake in it.

float attenuation_of(int i, float d) {
    vec3 k = frame.lights[i].attenuation.xyz;
    return 1.0 / (k.x + k.y * d + k.z * d * d);
}

float spot_of(int i, vec3 l) {
    float c = dot(-l, frame.lights[i].direction.xyz);
    if (c < frame.lights[i].spot_cos_cutoff) {
        return 0.0;
    }
    float e = frame.lights[i].spot_exponent;
    return e == 0.0 ? 1.0 : pow(max(c, 0.0), e);
}

vec4 light_and_material(vec3 p, vec3 n, vec3 v) {
    vec3 eye = v;
    vec3 sum = material.emission.rgb + frame.global_ambient.rgb * material.ambient.rgb;
    for (int i = 0; i < light_count(); i++) {
        int kind = light_kind(i);
        vec3 l;
        float factor = 1.0;
        if (kind == LIGHT_DIRECTIONAL) {
            l = -frame.lights[i].direction.xyz;
        } else {
            vec3 to_light = frame.lights[i].position.xyz - p;
            float d = length(to_light);
            l = to_light / d;
            factor = attenuation_of(i, d);
            if (kind == LIGHT_SPOT) {
                factor *= spot_of(i, l);
            }
        }
        float nl = max(dot(n, l), 0.0);
        vec3 a = frame.lights[i].ambient.rgb * material.ambient.rgb;
        vec3 dif = nl * frame.lights[i].diffuse.rgb * material.diffuse.rgb;
        vec3 spec = vec3(0.0);
        if (dot(n, l) > 0.0) {
            vec3 h = normalize(l + eye);
            float s = material.shininess;
            float nh = max(dot(n, h), 0.0);
            spec = (s == 0.0 ? 1.0 : pow(nh, s)) * frame.lights[i].specular.rgb * material.specular.rgb;
        }
        sum += factor * (a + dif + spec);
    }
    return vec4(clamp(sum, 0.0, 1.0), material.diffuse.a);
}
