#!/usr/bin/env bash
# Measure two or more litmus builds side by side, alternating them in every round so a noisy
# machine affects each alike, and print each figure's range (min-max over the rounds) as a
# Markdown table. docs/performance.md was made with it.
#
#   examples/compare-builds.sh [-r ROUNDS] NAME=BINARY [NAME=BINARY ...]
#
# A BINARY may carry options: "generic=target/release/litmus --generic-pipelines".
# Build an older commit beside yours with:
#   git worktree add /tmp/before COMMIT && cargo build --release --manifest-path /tmp/before/Cargo.toml \
#       --target-dir /tmp/before-target
set -uo pipefail

rounds=3
if [ "${1:-}" = "-r" ]; then rounds=$2; shift 2; fi
if [ $# -lt 1 ]; then
    sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
names=(); bins=()
for arg in "$@"; do
    names+=("${arg%%=*}"); bins+=("${arg#*=}")
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A 4,000,000-triangle sphere (2 x 2000 slices x 1000 bands) at 1024x1024, Gouraud.
cat > "$tmp/big.toml" <<'EOF'
[image]
width = 1024
height = 1024
[lighting]
shading = "gouraud"
[camera]
eye = [0, 0, 3.2]
[[light]]
type = "directional"
direction = [-0.4, -0.5, -0.77]
[[light]]
type = "point"
position = [2, 2, 3]
[[object]]
mesh = { sphere = { stacks = 1001, slices = 2000 } }
EOF

# record KEY VALUE for build $i: appended to $tmp/$i.KEY
record() { echo "$3" >> "$tmp/$1.$2"; }
field() { grep -F "$1" | head -1; }

measure() {
    local i=$1 bin=$2
    for size in 1024x1024 512x512; do
        for mode in unlit flat gouraud phong; do
            out=$($bin bench --shading $mode --size $size --frames 20 2>&1)
            record $i "gpu $mode $size" "$(echo "$out" | field 'steady frame,' | awk '{print $(NF-1)}')"
            [ $size = 1024x1024 ] || continue
            record $i "first $mode $size" "$(echo "$out" | field 'first frame (' | awk '{print $(NF-1)}')"
            record $i "cpu $mode $size" "$(echo "$out" | field 'CPU model' | sed 's/.*steady frame \([0-9.]*\) ms.*/\1/')"
        done
    done
    out=$($bin bench --dump 120 --size 512x512 --shading gouraud 2>&1)
    record $i "dump pipelined fps" "$(echo "$out" | field 'pipelined dump' | awk '{print $(NF-3)}')"
    record $i "dump serial fps" "$(echo "$out" | field 'serial loop' | awk '{print $(NF-3)}')"
    ro=$(echo "$out" | field 'render + read back only' | awk '{print $(NF-1)}')
    if [ -n "$ro" ]; then record $i "dump render-only fps" "$ro"; fi
    /usr/bin/time -f "%e %M" -o "$tmp/time" $bin render "$tmp/big.toml" -o "$tmp/big.png" >/dev/null 2>&1
    read -r secs kb < "$tmp/time"
    record $i "4M triangles s" "$secs"
    record $i "4M triangles peak bytes per triangle" "$(echo "$kb" | awk '{printf "%.0f", $1 * 1024 / 4000000}')"
    /usr/bin/time -f "%e" -o "$tmp/time" $bin render -o "$tmp/default.png" >/dev/null 2>&1
    record $i "default render s" "$(cat "$tmp/time")"
}

for r in $(seq 1 "$rounds"); do
    for i in "${!bins[@]}"; do
        echo "round $r/$rounds: ${names[$i]}" >&2
        measure "$i" "${bins[$i]}"
    done
done

range() {
    [ -f "$1" ] || { echo "-"; return; }
    sort -g "$1" | awk 'NR==1{lo=$1} {hi=$1} END{ if (lo==hi) print lo; else print lo "-" hi }'
}
printf '| figure (%s rounds, ms unless named) |' "$rounds"
for n in "${names[@]}"; do printf ' %s |' "$n"; done
printf '\n|---|'
for _ in "${names[@]}"; do printf -- '---|'; done
printf '\n'
for key in $(ls "$tmp" | grep -E '^[0-9]+\.' | sed -E 's/^[0-9]+\.//' | sort -u | tr ' ' '@'); do
    k=${key//@/ }
    printf '| %s |' "$k"
    for i in "${!bins[@]}"; do printf ' %s |' "$(range "$tmp/$i.$k")"; done
    printf '\n'
done
