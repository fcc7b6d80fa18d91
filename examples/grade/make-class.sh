#!/bin/sh
# make-class.sh DIR: a class of 60 generated submissions in DIR, to try `litmus grade` on a class
# (and the figure docs/performance.md gives):
#   litmus grade --assignment examples/grade/class.toml --out graded DIR
# Each is litmus's own lighting function (shaders/lighting.glsl) with something done to it:
#   correct.glsl, and correct-folder/ (a folder submission: its file and an #include)
#   one catalogued mistake each (16): the MUTANT_* macro defined on the first line,
#     so `mistake-NAME.glsl` is the function making the mistake NAME (docs/mistakes.md)
#   two mistakes each (30 pairs)
#   compile errors (5), endless loops (3), NaN returns (4)
set -eu
[ $# -eq 1 ] || { echo "usage: $0 DIR" >&2; exit 2; }
out=$1
here=$(dirname "$0")
lighting=$here/../../shaders/lighting.glsl
[ -f "$lighting" ] || { echo "$0: $lighting not found: run from a litmus checkout" >&2; exit 1; }
mkdir -p "$out"

mistakes="no_emissive no_ambient no_diffuse no_specular specular_ungated reflection_vector
no_attenuation spot_no_cutoff spot_no_exponent half_unnormalized directional_not_negated
cutoff_angle no_quadratic no_spot ndotl_unclamped view_from_origin"
# reflection_vector and half_unnormalized are one #if/#elif: not both at once.
alias_of() { case $1 in reflection_vector) echo REFLECTION ;; *) echo "$1" | tr a-z A-Z ;; esac; }
macro() { echo "#define MUTANT_$(alias_of "$1")"; }

cp "$lighting" "$out/correct.glsl"
mkdir -p "$out/correct-folder"
cp "$lighting" "$out/correct-folder/terms.glsl"
printf '// The function is in terms.glsl.\n#include "terms.glsl"\n' > "$out/correct-folder/lighting.glsl"

for m in $mistakes; do
    { macro "$m"; cat "$lighting"; } > "$out/mistake-$m.glsl"
done

n=0
set -- $mistakes
first=$*
for a in $first; do
    shift
    for b in "$@"; do
        # Every fourth pair, 30 of them, none pairing the two half-vector mistakes.
        n=$((n + 1))
        [ $((n % 4)) -eq 0 ] || continue
        [ "$a$b" = reflection_vectorhalf_unnormalized ] && continue
        { macro "$a"; macro "$b"; cat "$lighting"; } > "$out/pair-$a+$b.glsl"
    done
done

# Compile errors: a syntax error, a name that is not declared, a missing include, an include
# outside the submission's folder, the wrong signature.
{ cat "$lighting"; echo "vec4 broken( {"; } > "$out/compile-syntax.glsl"
sed 's/material\.emission/material.emmision/' "$lighting" > "$out/compile-undeclared.glsl"
{ echo '#include "helpers.glsl"'; cat "$lighting"; } > "$out/compile-missing-include.glsl"
{ echo '#include "../../etc/passwd"'; cat "$lighting"; } > "$out/compile-include-outside.glsl"
sed 's/vec4 light_and_material(vec3 p, vec3 n, vec3 v)/vec3 light_and_material(vec3 p, vec3 n, vec3 v)/' \
    "$lighting" > "$out/compile-signature.glsl"

# The function made the student's own, then wrapped: `#define` renames litmus's.
wrap() {
    echo "#define light_and_material correct_light_and_material"
    cat "$lighting"
    echo "#undef light_and_material"
    echo "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {"
    echo "    vec4 c = correct_light_and_material(p, n, v);"
    cat
    echo "}"
}
wrap > "$out/loop-forever.glsl" <<'GLSL'
    for (int j = 0; j < 2000000000 + light_count(); j++) {
        for (int i = 0; i < 2000000000 + light_count(); i++) { c = c * 0.5 + vec4(n, 1.0) * 0.001; }
    }
    return c;
GLSL
wrap > "$out/loop-while.glsl" <<'GLSL'
    float t = 1.0;
    while (t > 0.0) { t = fract(t * 1.5 + 0.25) + 0.001; }
    // t is used: a loop whose result is not is removed by the compiler and ends at once.
    return c * min(1.0, t + 1.0);
GLSL
wrap > "$out/loop-specular-only.glsl" <<'GLSL'
    if (material.specular.r + material.specular.g + material.specular.b > 0.0) {
        for (int i = 0; i >= 0; i += light_count() + 1) { c.r = fract(c.r + 0.1); }
    }
    return c;
GLSL
wrap > "$out/nan-everywhere.glsl" <<'GLSL'
    return c + vec4(sqrt(-1.0 - dot(n, n)));
GLSL
wrap > "$out/nan-divide.glsl" <<'GLSL'
    return c / (c - c);
GLSL
wrap > "$out/nan-grazing.glsl" <<'GLSL'
    // A NaN where the surface turns away from the viewer.
    if (dot(n, v) < 0.3) { return vec4(log(-1.0 - dot(n, v))); }
    return c;
GLSL
wrap > "$out/inf-specular.glsl" <<'GLSL'
    // An infinity where there is any specular light.
    return c.r > 0.9 ? vec4(1.0 / (c.r - c.r)) : c;
GLSL
echo "$(ls "$out" | wc -l) submissions in $out"
