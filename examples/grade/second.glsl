// The student's second attempt: Blinn's half vector, attenuation and the spot factor.
vec4 light_and_material(vec3 p, vec3 n, vec3 v) {
    vec3 color = material.emission.rgb + frame.global_ambient.rgb * material.ambient.rgb;
    for (int i = 0; i < light_count(); i++) {
        Light L = frame.lights[i];
        vec3 l = -L.direction.xyz;
        float factor = 1.0;
        if (light_kind(i) != LIGHT_DIRECTIONAL) {
            vec3 to_light = L.position.xyz - p;
            float d = length(to_light);
            l = to_light / d;
            factor = 1.0 / (L.attenuation.x + L.attenuation.y * d + L.attenuation.z * d * d);
            if (light_kind(i) == LIGHT_SPOT) {
                float c = dot(-l, L.direction.xyz);
                factor *= c < L.spot_cos_cutoff ? 0.0 : pow(max(c, 0.0), L.spot_exponent);
            }
        }
        float nl = max(dot(n, l), 0.0);
        vec3 h = normalize(l + v);
        // (n.h)^0 is 1, also where n.h is 0: GLSL leaves pow(0, 0) undefined.
        float f = material.shininess == 0.0 ? 1.0 : pow(max(dot(n, h), 0.0), material.shininess);
        vec3 spec = nl > 0.0 ? f * L.specular.rgb * material.specular.rgb : vec3(0.0);
        color += factor * (L.ambient.rgb * material.ambient.rgb + nl * L.diffuse.rgb * material.diffuse.rgb + spec);
    }
    return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);
}
