#!/usr/bin/env bash
# Meshes in: the signed distance of POINTS points (default 1 000 000, uniform in the box of the
# mesh grown by a quarter of its diagonal) to an icosphere of 81 920 triangles, side by side
# in one run: `sdfc eval` of `mesh("sphere.stl")` (whole process: reading the file, building
# the hierarchy, the points file, the answers), libigl's `signed_distance` with its fast
# winding-number sign, and Open3D's `RaycastingScene.compute_signed_distance` (Embree), both
# through their Python bindings, timed around the call alone. Also the largest difference of
# each from sdfc. The table of the book's *Meshes in* chapter.
# Run from anywhere: bench/mesh-in.sh [POINTS]   (needs PyPI's trimesh, libigl and open3d)
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
setup
machine
points=${1:-1000000}
python3 - "$tmp" "$points" <<'PY'
import sys, numpy as np, trimesh
out, n = sys.argv[1], int(sys.argv[2])
m = trimesh.creation.icosphere(subdivisions=6)
m.export(out + "/sphere.stl")
lo, hi = m.bounds
d = np.linalg.norm(hi - lo)
p = np.random.default_rng(1).uniform(lo - d / 4, hi + d / 4, size=(n, 3))
np.savetxt(out + "/points.txt", p, fmt="%.17g")
print(f"mesh: icosphere, {len(m.faces)} triangles; {n} points")
PY
printf 'scene {\n    mesh("sphere.stl")\n}\n' > "$tmp/sphere.sdf"
s=$(date +%s.%N)
"$sdfc" eval "$tmp/sphere.sdf" --points "$tmp/points.txt" > "$tmp/sdfc.txt"
e=$(date +%s.%N)
sdfc_s=$(echo "$e - $s" | bc)
python3 - "$tmp" "$sdfc_s" <<'PY'
import sys, time, numpy as np, trimesh
out, sdfc_s = sys.argv[1], float(sys.argv[2])
m = trimesh.load(out + "/sphere.stl", process=False)
v, f = np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
p = np.loadtxt(out + "/points.txt")
ours = np.loadtxt(out + "/sdfc.txt")
rows = [("sdfc eval (whole process)", sdfc_s, 0.0)]
import igl
t = time.perf_counter()
s, _, _, _ = igl.signed_distance(p, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)
rows.append(("libigl signed_distance, fast winding number", time.perf_counter() - t, float(np.abs(s - ours).max())))
try:
    import open3d as o3d
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
    t = time.perf_counter()
    s = scene.compute_signed_distance(o3d.core.Tensor(p.astype(np.float32))).numpy()
    rows.append(("Open3D compute_signed_distance", time.perf_counter() - t, float(np.abs(s - ours).max())))
except ImportError as e:
    print(f"Open3D: not measured ({e})")
print()
print("| | seconds | largest difference from sdfc |")
print("|---|---:|---:|")
for name, secs, diff in rows:
    print(f"| {name} | {secs:.2f} | {diff:.1e} |")
PY
