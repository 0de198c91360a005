"""The independent oracle for imported meshes: libigl's signed distance, its sign by the
generalized winding number, at points around each mesh.

    python3 tests/oracles/libigl_distance.py OUT_DIR MESH... [--points N]

For each MESH (STL, OBJ, PLY or GLB, read by trimesh without merging or repairing anything),
writes OUT_DIR/NAME.points (one `x y z` per line, with 17 significant digits) and
OUT_DIR/NAME.expected (`distance winding` per line, libigl's signed distance and its exact
winding number). Points are drawn, with a fixed seed, half in the mesh's box grown by a
quarter of its diagonal and half within a twentieth of the diagonal of the surface.
"""

import sys
from pathlib import Path

import igl
import numpy as np
import trimesh


def main():
    args = sys.argv[1:]
    n = 100_000
    if "--points" in args:
        i = args.index("--points")
        n = int(args[i + 1])
        del args[i : i + 2]
    out = Path(args[0])
    for path in args[1:]:
        mesh = trimesh.load(path, force="mesh", process=False)
        v = np.asarray(mesh.vertices, dtype=np.float64)
        f = np.asarray(mesh.faces, dtype=np.int64)
        rng = np.random.default_rng(7)
        lo, hi = v.min(axis=0), v.max(axis=0)
        diag = float(np.linalg.norm(hi - lo))
        box = rng.uniform(lo - diag / 4, hi + diag / 4, size=(n // 2, 3))
        on, _ = trimesh.sample.sample_surface(mesh, n - n // 2, seed=7)
        near = on + rng.normal(scale=diag / 20 / 3, size=on.shape)
        p = np.vstack([box, near])
        s, _, _, _ = igl.signed_distance(p, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_WINDING_NUMBER)
        w = igl.winding_number(v, f, p)
        name = Path(path).stem
        np.savetxt(out / f"{name}.points", p, fmt="%.17g")
        np.savetxt(out / f"{name}.expected", np.column_stack([s, w]), fmt="%.17g")


if __name__ == "__main__":
    main()
