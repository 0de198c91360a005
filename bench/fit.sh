#!/usr/bin/env bash
# Fitting: `sdfc fit` of the ten params of bench/fit/bracket.sdf to 100 000 points on its
# surface at known values (`sdfc mesh` of the scene at those values at 256 cells, and 100 000
# points drawn on its triangles: as a points file, and by `sdfc fit --mesh` itself), started with
# every param 10% off its true value: the wall time of the whole process (median of 3), the
# iterations, and the largest error of a param relative to its range. The table of the book's
# *Fitting* chapter.
# Run from anywhere: bench/fit.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup
machine
scene=bench/fit/bracket.sdf
truth=(width=1.6 thickness=0.3 depth=1 hole=0.25 hole_x=0.4 boss=0.3 boss_height=0.5 boss_x=-0.4 fillet=0.05 rib=0.08)
sets=()
start=()
for kv in "${truth[@]}"; do
    sets+=(--set "$kv")
    k=${kv%%=*} v=${kv#*=}
    start+=("$k=$(echo "$v * 1.1" | bc -l)")
done
"$sdfc" mesh "$scene" "${sets[@]}" --resolution 256 --bounds=-1.2,-0.4,-0.8,1.2,1.2,0.8 -o "$tmp/truth.stl" 2>/dev/null
# The start: the scene with every default 10% off.
sed_args=()
for kv in "${start[@]}"; do
    k=${kv%%=*} v=${kv#*=}
    sed_args+=(-e "s/^param $k = [^ ]* in/param $k = $v in/")
done
sed "${sed_args[@]}" "$scene" > "$tmp/start.sdf"
# The points file: 100 000 points on the mesh's triangles, by area.
python3 - "$tmp/truth.stl" "$tmp/points.xyz" <<'PY'
import struct, sys, random
data = open(sys.argv[1], "rb").read()
n = struct.unpack_from("<I", data, 80)[0]
tris = [struct.unpack_from("<9f", data, 84 + 50 * i + 12) for i in range(n)]
area = []
for t in tris:
    a, b, c = t[0:3], t[3:6], t[6:9]
    u = [b[k] - a[k] for k in range(3)]; v = [c[k] - a[k] for k in range(3)]
    x = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    area.append((x[0] ** 2 + x[1] ** 2 + x[2] ** 2) ** 0.5)
rng = random.Random(1)
picks = rng.choices(range(n), weights=area, k=100000)
with open(sys.argv[2], "w") as f:
    for i in picks:
        t = tris[i]
        r1, r2 = rng.random(), rng.random()
        s = r1 ** 0.5
        w = (1 - s, s * (1 - r2), s * r2)
        f.write(" ".join(f"{sum(w[j] * t[3 * j + k] for j in range(3)):.7f}" for k in range(3)) + "\n")
PY
echo
echo "| target | wall (median of 3) | largest error / range | iterations |"
echo "|---|---:|---:|---:|"
for target in "--points $tmp/points.xyz" "--mesh $tmp/truth.stl"; do
    # shellcheck disable=SC2086
    t=$(median 3 "$sdfc" fit "$tmp/start.sdf" $target)
    # shellcheck disable=SC2086
    "$sdfc" fit "$tmp/start.sdf" $target --json "$tmp/fit.json" >/dev/null 2>&1
    read -r iterations error < <(python3 - "$tmp/fit.json" "$scene" "${truth[@]}" <<'PY'
import json, re, sys
report = json.load(open(sys.argv[1]))
ranges = {m[0]: float(m[2]) - float(m[1]) for m in re.findall(r"param (\w+) = \S+ in (\S+)\.\.(\S+)", open(sys.argv[2]).read())}
truth = dict(kv.split("=") for kv in sys.argv[3:])
worst = max(abs(report["params"][k] - float(v)) / ranges[k] for k, v in truth.items())
print(len(report["mean_squared"]) - 1, f"{worst:.1e}")
PY
)
    printf '| `%s` | %.1f s | %s | %s |\n' "${target%% *}" "$t" "$error" "$iterations"
done
