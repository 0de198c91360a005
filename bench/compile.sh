#!/usr/bin/env bash
# `sdfc compile` of scattered scenes, whole processes, median of 5 runs: the compute tracer's
# WGSL (validated by naga; culled unions as plain unions), the same with its grids at 0:2
# (`--emit compute --cull-binding 0:2`), and the library with its culled
# unions' grids in a storage buffer (`--emit library --cull-binding 1:0`, which also writes the
# `.cull` file): the table of the book's Performance chapter, section "Compiling
# big scenes". Scattered spheres, and scattered mixed primitives under rotations with a smooth
# union among every eight. Run from anywhere: bench/compile.sh
# SDFC=path/to/sdfc bench/compile.sh measures another build (an older one, for a baseline);
# BASE=path/to/older/sdfc bench/compile.sh measures both, one after the other in every cell,
# as "before → now" (`pair` in bench/median.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup

machine
echo
echo "| scene | N | compute tracer s | WGSL KiB | with its grids (0:2) s | WGSL KiB | culled library s | WGSL KiB | .cull KiB |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
for n in 1000 10000 20000; do
    cat > "$tmp/spheres$n.sdf" <<SDF
scene { for i in 0..$n { sphere(0.15 + 0.1 * fract(i * 0.618)).translate([fract(i * 0.1234) * 40 - 20, fract(i * 0.3571) * 40 - 20, fract(i * 0.7719) * 40 - 20]) } }
SDF
    cat > "$tmp/mixed$n.sdf" <<SDF
scene {
    for j in 0..$((n / 8)) {
        union(smooth: 0.05) {
            for i in 0..4 {
                box(0.2).rotate([i * 37 + j, j * 11, 0]).translate([fract((8 * j + i) * 0.1234) * 40 - 20, fract((8 * j + i) * 0.3571) * 40 - 20, fract((8 * j + i) * 0.7719) * 40 - 20])
            }
        }
        for i in 4..8 {
            torus(0.2, 0.05).rotate([0, i * 29 + j, 45]).translate([fract((8 * j + i) * 0.1234) * 40 - 20, fract((8 * j + i) * 0.3571) * 40 - 20, fract((8 * j + i) * 0.7719) * 40 - 20])
        }
    }
}
SDF
    for kind in spheres mixed; do
        culled=(compile "$tmp/$kind$n.sdf" --emit library --cull-binding 1:0 -o "$tmp/lib.wgsl")
        gridded=(compile "$tmp/$kind$n.sdf" --emit compute --cull-binding 0:2 -o "$tmp/grid.wgsl")
        t=$(measure 5 @sdfc@ compile "$tmp/$kind$n.sdf" -o "$tmp/out.wgsl")
        if [[ -n "${BASE:-}" ]]; then
            g="—" # the baseline may not know --emit compute --cull-binding
        else
            g=$(measure 5 @sdfc@ "${gridded[@]}")
        fi
        c=$(measure 5 @sdfc@ "${culled[@]}")
        "$sdfc" compile "$tmp/$kind$n.sdf" -o "$tmp/out.wgsl"
        "$sdfc" "${gridded[@]}"
        "$sdfc" "${culled[@]}"
        printf '| scattered %s | %d | %s | %d | %s | %d | %s | %d | %d |\n' "$kind" "$n" "$t" "$(( $(stat -c %s "$tmp/out.wgsl") / 1024 ))" \
            "$g" "$(( $(stat -c %s "$tmp/grid.wgsl") / 1024 ))" "$c" "$(( $(stat -c %s "$tmp/lib.wgsl") / 1024 ))" "$(( $(stat -c %s "$tmp/lib.cull") / 1024 ))"
    done
done
