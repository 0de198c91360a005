"""Targets with known dimensions for `sdfc fit`, made without sdfc: points drawn on exact
surfaces from their parametric formulas, and meshes made by trimesh and manifold3d.

    python3 tests/oracles/fit_targets.py OUT_DIR [--points N]

Writes into OUT_DIR, with a fixed seed, for each shape NAME of SHAPES (axes as sdfc's: the
capsule's and the torus's axis is y, the box's hole runs along y):

- NAME.xyz: N points on the exact surface, one `x y z` per line;
- NAME_noisy.xyz: the same points moved along the normal by normal noise of 1% of the
  shape's size, and 5% of them replaced by outliers uniform in the box grown by a fifth;
- NAME.stl: a fine mesh of the shape (trimesh's capsule and torus, manifold3d's box minus a
  cylinder);

and OUT_DIR/targets.json, the dimensions of each.
"""

import json
import sys
from pathlib import Path

import manifold3d
import numpy as np
import trimesh

SHAPES = {
    "capsule": {"radius": 0.35, "height": 1.1},
    "torus": {"major": 0.9, "minor": 0.28},
    "holed_box": {"width": 1.4, "hole": 0.3},
}
# The holed box's other sides, fixed.
BOX_HEIGHT, BOX_DEPTH = 0.6, 1.0

# z up to y up: (x, y, z) -> (x, z, -y), a rotation.
Z_TO_Y = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], dtype=float)


def unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def capsule_points(rng, n, radius, height):
    """Uniform by area on the capsule: the cylinder's side and the two half-spheres."""
    side, caps = 2 * np.pi * radius * height, 4 * np.pi * radius**2
    k = rng.binomial(n, side / (side + caps))
    t = rng.uniform(0, 2 * np.pi, k)
    y = rng.uniform(-height / 2, height / 2, k)
    p_side = np.stack([radius * np.cos(t), y, radius * np.sin(t)], axis=1)
    n_side = np.stack([np.cos(t), np.zeros(k), np.sin(t)], axis=1)
    d = unit(rng.normal(size=(n - k, 3)))
    centre = np.where(d[:, 1:2] >= 0, height / 2, -height / 2) * np.array([0, 1, 0])
    return np.concatenate([p_side, centre + radius * d]), np.concatenate([n_side, d])


def torus_points(rng, n, major, minor):
    """Uniform by area on the torus (the tube's angle drawn by rejection: area ∝ R + r cos v)."""
    u, v = [], []
    while len(u) < n:
        uu = rng.uniform(0, 2 * np.pi, n)
        vv = rng.uniform(0, 2 * np.pi, n)
        keep = rng.uniform(0, major + minor, n) < major + minor * np.cos(vv)
        u.extend(uu[keep])
        v.extend(vv[keep])
    u, v = np.array(u[:n]), np.array(v[:n])
    normal = np.stack([np.cos(v) * np.cos(u), np.sin(v), np.cos(v) * np.sin(u)], axis=1)
    centre = np.stack([major * np.cos(u), np.zeros(n), major * np.sin(u)], axis=1)
    return centre + minor * normal, normal


def holed_box_mesh(width, hole):
    box = manifold3d.Manifold.cube([width, BOX_HEIGHT, BOX_DEPTH], center=True)
    bore = manifold3d.Manifold.cylinder(BOX_HEIGHT * 2, hole, hole, 1024, center=True)
    # The cylinder runs along z; the hole runs along y.
    bore = bore.rotate([90, 0, 0])
    part = (box - bore).to_mesh()
    return trimesh.Trimesh(vertices=np.asarray(part.vert_properties)[:, :3], faces=np.asarray(part.tri_verts), process=False)


def main():
    args = sys.argv[1:]
    n = 100_000
    if "--points" in args:
        i = args.index("--points")
        n = int(args[i + 1])
        del args[i : i + 2]
    out = Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20261225)
    meshes = {
        "capsule": trimesh.creation.capsule(height=SHAPES["capsule"]["height"], radius=SHAPES["capsule"]["radius"], count=[256, 256]),
        "torus": trimesh.creation.torus(
            SHAPES["torus"]["major"], SHAPES["torus"]["minor"], major_sections=512, minor_sections=256
        ),
    }
    for name in ("capsule", "torus"):
        meshes[name].apply_transform(Z_TO_Y)
    meshes["holed_box"] = holed_box_mesh(**SHAPES["holed_box"])
    for name, dims in SHAPES.items():
        mesh = meshes[name]
        mesh.export(out / f"{name}.stl")
        if name == "capsule":
            p, normal = capsule_points(rng, n, **dims)
        elif name == "torus":
            p, normal = torus_points(rng, n, **dims)
        else:
            # The box minus its hole has flat sides: points on its fine mesh are on the surface
            # but along the bore, whose 1024 sides are within 5e-6 of the circle.
            p, index = trimesh.sample.sample_surface(mesh, n, seed=20261225)
            normal = mesh.face_normals[index]
        np.savetxt(out / f"{name}.xyz", p, fmt="%.17g")
        size = float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
        noisy = p + normal * rng.normal(0, 0.01 * size, (n, 1))
        lo, hi = p.min(axis=0), p.max(axis=0)
        grow = (hi - lo) / 5
        outliers = rng.random(n) < 0.05
        noisy[outliers] = rng.uniform(lo - grow, hi + grow, (int(outliers.sum()), 3))
        np.savetxt(out / f"{name}_noisy.xyz", noisy, fmt="%.17g")
    (out / "targets.json").write_text(json.dumps(SHAPES, indent=1) + "\n")


if __name__ == "__main__":
    main()
