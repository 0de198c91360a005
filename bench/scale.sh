#!/usr/bin/env bash
# Irregular scenes at scale, whole `sdfc render` processes at 512², `--aov mask` (camera rays
# only), median of 3 runs, on the CPU backend and on the GPU adapter wgpu finds: the table of
# the book's Performance chapter, section "Irregular scenes at scale". Scattered spheres (the
# scenes of examples/bench.rs), and scattered rotated boxes and tori with a smooth union among
# every eight; then the showcase at 640x360, 1 sample, with Mesa's shader cache off (a cold
# start) and on (a second run). Run from anywhere: bench/scale.sh
# SDFC=path/to/sdfc bench/scale.sh measures another build (an older one, for a baseline);
# BASE=path/to/older/sdfc bench/scale.sh measures both, one after the other in every cell
# (`pair` in bench/median.sh), as "before → now".
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup

machine
adapter
echo
if [[ -n "${BASE:-}" ]]; then
    echo "| scene | N | CPU backend s, before → now | GPU s, before → now |"
else
    echo "| scene | N | CPU s | GPU s |"
fi
echo "|---|---:|---:|---:|"
for n in 100 1000 10000; do
    cat > "$tmp/spheres$n.sdf" <<SDF
camera { position: [14, 11, 16], target: [0, 0, 0], fov: 45 }
scene { for i in 0..$n { sphere(0.15 + 0.1 * fract(i * 0.618)).translate([fract(i * 0.1234) * 10 - 5, fract(i * 0.3571) * 10 - 5, fract(i * 0.7719) * 10 - 5]) } }
SDF
    cat > "$tmp/mixed$n.sdf" <<SDF
camera { position: [14, 11, 16], target: [0, 0, 0], fov: 45 }
scene {
    for j in 0..$((n / 8)) {
        union(smooth: 0.05) {
            for i in 0..4 {
                box(0.15).rotate([i * 37 + j, j * 11, 0]).translate([fract((8 * j + i) * 0.1234) * 10 - 5, fract((8 * j + i) * 0.3571) * 10 - 5, fract((8 * j + i) * 0.7719) * 10 - 5])
            }
        }
        for i in 4..8 {
            torus(0.15, 0.05).rotate([0, i * 29 + j, 45]).translate([fract((8 * j + i) * 0.1234) * 10 - 5, fract((8 * j + i) * 0.3571) * 10 - 5, fract((8 * j + i) * 0.7719) * 10 - 5])
        }
    }
}
SDF
done
for kind in spheres mixed; do
    for n in 100 1000 10000; do
        args=("$tmp/$kind$n.sdf" --aov mask --width 512 --height 512)
        c=$(measure 3 @sdfc@ render "${args[@]}" -o "$tmp/c.png" --backend cpu)
        for b in $(builds); do
            "$b" render "${args[@]}" -o "$tmp/g.png" --backend gpu >/dev/null 2>&1 # Mesa's cache
        done
        g=$(measure 3 @sdfc@ render "${args[@]}" -o "$tmp/g.png" --backend gpu)
        printf '| scattered %s | %d | %s | %s |\n' "$kind" "$n" "$c" "$g"
    done
done
echo
show=(examples/showcase.sdf --width 640 --height 360 --samples 1)
cold=$(measure 3 env MESA_SHADER_CACHE_DISABLE=true @sdfc@ render "${show[@]}" -o "$tmp/s.png" --backend gpu)
for b in $(builds); do
    "$b" render "${show[@]}" -o "$tmp/s.png" --backend gpu >/dev/null 2>&1
done
warm=$(measure 3 @sdfc@ render "${show[@]}" -o "$tmp/s.png" --backend gpu)
cpu=$(measure 3 @sdfc@ render "${show[@]}" -o "$tmp/s.png" --backend cpu)
printf 'showcase 640x360, 1 sample%s: GPU cold %s s, GPU second run %s s, CPU backend %s s\n' "${BASE:+, before → now}" "$cold" "$warm" "$cpu"
