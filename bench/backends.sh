#!/usr/bin/env bash
# The CPU backend against lavapipe (or whatever GPU adapter wgpu finds), whole `sdfc`
# processes, median of 3 runs each: the table of the book's Performance chapter, section "The
# CPU backend". Run from anywhere: bench/backends.sh
# SDFC=path/to/sdfc bench/backends.sh measures another build; BASE=path/to/older/sdfc
# bench/backends.sh measures both, one after the other in every cell, as "before → now" (`pair`
# in bench/median.sh), without the ratio column.
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup

row() { # name, then the render arguments
    local name=$1
    shift
    local c g
    for b in $(builds); do
        "$b" render "$@" -o "$tmp/g.png" --backend gpu >/dev/null 2>&1 # Mesa's cache
    done
    c=$(measure 3 @sdfc@ render "$@" -o "$tmp/c.png" --backend cpu)
    g=$(measure 3 @sdfc@ render "$@" -o "$tmp/g.png" --backend gpu)
    if [[ -n "${BASE:-}" ]]; then
        printf '| %s | %s | %s |\n' "$name" "$c" "$g"
    else
        printf '| %s | %s | %s | %.2f |\n' "$name" "$c" "$g" "$(echo "$c / $g" | bc -l)"
    fi
}

machine
adapter
echo
if [[ -n "${BASE:-}" ]]; then
    echo "| scene | CPU s, before → now | GPU s, before → now |"
    echo "|---|---:|---:|"
else
    echo "| scene | CPU s | GPU s | CPU / GPU |"
    echo "|---|---:|---:|---:|"
fi
row "showcase 640×360, 1 sample" examples/showcase.sdf --width 640 --height 360 --samples 1
for ex in examples/*.sdf; do
    row "$(basename "$ex" .sdf) 320×180, 1 sample" "$ex" --width 320 --height 180 --samples 1
done
for n in 100 1000 10000; do
    cat > "$tmp/scattered$n.sdf" <<SDF
camera { position: [14, 11, 16], target: [0, 0, 0], fov: 45 }
scene { for i in 0..$n { sphere(0.15 + 0.1 * fract(i * 0.618)).translate([fract(i * 0.1234) * 10 - 5, fract(i * 0.3571) * 10 - 5, fract(i * 0.7719) * 10 - 5]) } }
SDF
    row "scattered $n spheres 512², mask" "$tmp/scattered$n.sdf" --aov mask --width 512 --height 512
done

python3 - "$tmp/points.txt" <<'PY'
import random, sys
random.seed(1)
with open(sys.argv[1], "w") as f:
    for _ in range(1_000_000):
        f.write("%.6f %.6f %.6f\n" % (random.uniform(-4, 4), random.uniform(-0.5, 3), random.uniform(-3, 3)))
PY
echo
printf '`sdfc eval` of 1 000 000 points of the showcase (CPU, f64): %s s\n' "$(measure 3 @sdfc@ eval examples/showcase.sdf --points "$tmp/points.txt")"
