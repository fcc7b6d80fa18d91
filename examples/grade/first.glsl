// A first attempt at the lecture's model, by a student.
vec4 light_and_material(vec3 p, vec3 n, vec3 v) {
    vec3 color = material.emission.rgb + frame.global_ambient.rgb * material.ambient.rgb;
    for (int i = 0; i < light_count(); i++) {
        Light L = frame.lights[i];
        vec3 l = light_kind(i) == LIGHT_DIRECTIONAL ? -L.direction.xyz : normalize(L.position.xyz - p);
        float nl = max(dot(n, l), 0.0);
        // The lecture's specular: the reflection r of the light about n, against the eye.
        vec3 r = reflect(-l, n);
        float rv = max(dot(r, v), 0.0);
        vec3 spec = nl > 0.0 ? pow(rv, material.shininess) * L.specular.rgb * material.specular.rgb : vec3(0.0);
        color += L.ambient.rgb * material.ambient.rgb + nl * L.diffuse.rgb * material.diffuse.rgb + spec;
    }
    return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);
}
