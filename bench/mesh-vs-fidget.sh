#!/usr/bin/env bash
# sdfc's mesher beside fidget's, whole processes on the same machine in one run: the solid of
# bench/mesh-vs-fidget/ at the same finest cell (fidget's octree depth D over [-1, 1]³, sdfc's
# `--cell 2/2^D`), both meshes certified by `sdfc verify` against the same scene (the distance
# to the surface bounded at samples on every triangle, in float64), times the median of three
# runs, peak memory from /usr/bin/time. fidget is built from a snapshot of
# mkeeter/fidget outside this workspace (`cargo build --release -p fidget-cli`).
# Usage: FIDGET=/path/to/fidget-cli bench/mesh-vs-fidget.sh [DEPTH ...]   (default: 8)
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
: "${FIDGET:?set FIDGET to a fidget-cli binary}"
setup
machine
echo "fidget: $FIDGET"
echo
scene=bench/mesh-vs-fidget/csg.sdf
script=bench/mesh-vs-fidget/csg.rhai
echo "| mesher | depth | cell | triangles | STL MB | max / p99 / mean distance | wall s | CPU s | peak MiB | closed, manifold, oriented | self-intersections |"
echo "|---|---:|---:|---:|---:|---|---:|---:|---:|---|---:|"
for depth in "${@:-8}"; do
    cell=$(echo "2 / 2^$depth" | bc -l)
    declare -A wall cpu peak
    for who in sdfc fidget; do
        if [[ $who == sdfc ]]; then
            cmd=("$sdfc" mesh "$scene" -o "$tmp/sdfc.stl" --cell "$cell")
        else
            cmd=("$FIDGET" mesh -i "$script" -d "$depth" -o "$tmp/fidget.stl")
        fi
        walls=() cpus=() peaks=()
        for _ in 1 2 3; do
            /usr/bin/time -f "%e %U %S %M" -o "$tmp/time" "${cmd[@]}" >/dev/null 2>&1
            read -r e u s m < "$tmp/time"
            walls+=("$e") cpus+=("$(echo "$u + $s" | bc)") peaks+=("$m")
        done
        wall[$who]=$(printf '%s\n' "${walls[@]}" | sort -n | sed -n 2p)
        cpu[$who]=$(printf '%s\n' "${cpus[@]}" | sort -n | sed -n 2p)
        peak[$who]=$(printf '%s\n' "${peaks[@]}" | sort -n | sed -n 2p)
    done
    for who in sdfc fidget; do
        json=$("$sdfc" verify "$tmp/$who.stl" --scene "$scene" --spacing "$(echo "$cell / 4" | bc -l)" --json || true)
        python3 - "$who" "$depth" "$cell" "$(stat -c %s "$tmp/$who.stl")" "${wall[$who]}" "${cpu[$who]}" "${peak[$who]}" "$json" <<'PY'
import json, sys
who, depth, cell, size, wall, cpu, peak, js = sys.argv[1:]
v = json.loads(js)
kept = {p["name"]: p["kept"] for p in v["promises"]}
shape = "yes" if all(kept[k] for k in ("closed", "manifold", "consistently oriented")) else "no: " + ", ".join(k for k in ("closed", "manifold", "consistently oriented") if not kept[k])
d = v["distance"]
print(f"| {who} | {depth} | {float(cell):.5f} | {v['triangles']} | {int(size) / 1e6:.1f} | {d['max']:.1e} / {d['p99']:.1e} / {d['mean']:.1e} | {float(wall):.2f} | {float(cpu):.2f} | {int(peak) / 1024:.0f} | {shape} | {v['self_intersections']} |")
PY
    done
done
