#!/usr/bin/env bash
# Scattered parts at scale: 1 000 copies, each turned and moved, of each primitive the cull
# pass tables beyond the first six, of a uniformly scaled sphere, of a part (a hard union of a
# sphere and a box, placed by a `fn`) and of a nut (a box with a ball and a bore cut out); whole `sdfc render` processes at 512², `--aov mask`,
# median of 3 runs, on the CPU backend and on the GPU adapter wgpu finds. Then a field of 400
# snowmen (the snowman of examples/snowman.sdf as a `fn`, each scaled, turned and moved, with
# its materials and a floor) shaded at 640×360 with soft shadows. The table of the book's
# Performance chapter, section "Parts, scales and more primitives". Run from anywhere:
# bench/parts.sh
# SDFC=path/to/sdfc bench/parts.sh measures another build; BASE=path/to/older/sdfc
# bench/parts.sh measures both on the CPU backend, one after the other in every cell (`pair` in
# bench/median.sh), as "before → now" (the GPU column is this build's only: a build that does
# not cull these scenes takes minutes a frame on lavapipe).
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup

machine
adapter
echo
if [[ -n "${BASE:-}" ]]; then
    echo "| 1 000 scattered copies of | CPU backend s, before → now | GPU s |"
else
    echo "| 1 000 scattered copies of | CPU s | GPU s |"
fi
echo "|---|---:|---:|"
shapes=(
    "octahedron(0.2)"
    "hex_prism(0.15, 0.3)"
    "link(0.2, 0.1, 0.04)"
    "cone(0.15, 0.3)"
    "box_frame(0.3, 0.04)"
    "pyramid(0.3, 0.3)"
    "sphere(0.1).scale(1.5)"
    "part()"
    "nut()"
)
for i in "${!shapes[@]}"; do
    cat > "$tmp/s$i.sdf" <<SDF
camera { position: [14, 11, 16], target: [0, 0, 0], fov: 45 }

fn part() = union {
    sphere(0.1)
    box(0.15).translate([0, 0.2, 0])
}

fn nut() = difference {
    box(0.3)
    sphere(0.19)
    cylinder(0.08, 0.5).rotate([90, 0, 0])
}

scene {
    for i in 0..1000 {
        ${shapes[$i]}.rotate([i * 37, i * 11, 0]).translate([fract(i * 0.1234) * 10 - 5, fract(i * 0.3571) * 10 - 5, fract(i * 0.7719) * 10 - 5])
    }
}
SDF
    args=("$tmp/s$i.sdf" --aov mask --width 512 --height 512)
    c=$(measure 3 @sdfc@ render "${args[@]}" -o "$tmp/c.png" --backend cpu)
    "$sdfc" render "${args[@]}" -o "$tmp/g.png" --backend gpu >/dev/null 2>&1 # Mesa's cache
    g=$(printf '%.2f' "$(median 3 "$sdfc" render "${args[@]}" -o "$tmp/g.png" --backend gpu)")
    printf '| `%s` | %s | %s |\n' "${shapes[$i]}" "$c" "$g"
done
echo
cat > "$tmp/snowmen.sdf" <<'SDF'
material snow { color: #f4f6fa, roughness: 0.7 }
material coal { color: #1b1b1f, roughness: 0.4 }
material carrot { color: #ff7a1c, roughness: 0.5 }
material scarf { color: #c62d3a, roughness: 0.8 }
material ground { color: #e8eef7, roughness: 0.9 }

camera { position: [16, 12, 22], target: [0, 0, 0], fov: 45 }
light { direction: [-0.6, 0.9, 0.5], color: #fff5e6, intensity: 2.2, shadow: 12 }
render { width: 640, height: 360, background: #9db7d8 }

fn snowman() = union {
    union(smooth: 0.15) {
        sphere(0.75).translate([0, 0.65, 0])
        sphere(0.55).translate([0, 1.55, 0])
        sphere(0.38).translate([0, 2.25, 0])
    }.material(snow)
    torus(0.42, 0.09).translate([0, 1.98, 0]).material(scarf)
    cone(0.07, 0.45).rotate([90, 0, 0]).translate([0, 2.24, 0.55]).material(carrot)
    for i in 0..2 {
        sphere(0.05).translate([0.13 - 0.26 * i, 2.36, 0.33]).material(coal)
    }
    for i in 0..3 {
        sphere(0.06).translate([0, 1.3 + 0.22 * i, 0.53 - 0.02 * i]).material(coal)
    }
}

scene {
    plane().material(ground)
    for i in 0..400 {
        snowman().scale(0.6 + 0.5 * fract(i * 0.77)).rotate([0, i * 47, 0]).translate([fract(i * 0.1234) * 30 - 15, 0, fract(i * 0.3571) * 30 - 15])
    }
}
SDF
cpu=$(printf '%.2f' "$(median 3 "$sdfc" render "$tmp/snowmen.sdf" -o "$tmp/n.png" --backend cpu)")
"$sdfc" render "$tmp/snowmen.sdf" -o "$tmp/n.png" --backend gpu >/dev/null 2>&1
gpu=$(printf '%.2f' "$(median 3 "$sdfc" render "$tmp/snowmen.sdf" -o "$tmp/n.png" --backend gpu)")
printf '400 snowmen, 640x360 shaded (this build only: one that does not cull them takes minutes): CPU backend %s s, GPU %s s\n' "$cpu" "$gpu"
