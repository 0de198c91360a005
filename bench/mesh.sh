#!/usr/bin/env bash
# Meshing benchmark: the scenes of bench/mesh/ at 128, 256 and 512 cells along the longest
# side, whole `sdfc mesh` processes writing binary STL: the table of the book's Meshing chapter.
# Run from anywhere: bench/mesh.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup
machine
echo
echo "| scene | resolution | time s | peak MiB | cells visited | cells with surface | triangles extracted | triangles (default tolerance) | closed, manifold |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---|"
for scene in bench/mesh/*.sdf; do
    name=$(basename "$scene" .sdf)
    for r in 128 256 512; do
        /usr/bin/time -f "%e %M" -o "$tmp/time" "$sdfc" mesh "$scene" -o "$tmp/m.stl" --resolution "$r" 2>/dev/null
        read -r secs kb < "$tmp/time"
        stats=$("$sdfc" mesh "$scene" -o "$tmp/m.stl" --resolution "$r" --stats json 2>&1 >/dev/null | tail -1)
        field() { echo "$stats" | sed -n "s/.*\"$1\":\([^,}]*\).*/\1/p"; }
        printf '| %s | %d | %.2f | %.0f | %s | %s | %s | %s | %s |\n' "$name" "$r" "$secs" "$(echo "$kb / 1024" | bc -l)" \
            "$(field cells_visited)" "$(field cells_active)" "$(field triangles_before_simplify)" "$(field triangles)" "$(field watertight_manifold)"
    done
done
