"""A scan-like point set of a mounting plate, for the book's *Fitting* example: the plate (a
box with a round hole through it) built as a mesh by manifold3d, points drawn on its surface
by area, moved along the normal by scanner noise, and a few stray points (outliers) added.

    pip install manifold3d numpy
    python3 examples/scans/plate_scan.py plate_scan.xyz

The plate's true dimensions, which `sdfc fit examples/fit_plate.sdf --points plate_scan.xyz`
recovers, are printed and are in TRUTH below. Fixed seed: the same file every run.
"""

import sys

import manifold3d
import numpy as np

TRUTH = {"width": 1.8, "thickness": 0.25, "depth": 1.2, "hole": 0.35}
POINTS = 100_000
NOISE = 0.004  # the scanner's noise along the normal, in scene units
OUTLIERS = 0.03  # the share of stray points


def plate(width, thickness, depth, hole):
    """The plate centred at the origin, thickness along y, the hole along y (sdfc's axes)."""
    box = manifold3d.Manifold.cube([width, thickness, depth], center=True)
    bore = manifold3d.Manifold.cylinder(2.0, hole, hole, 1024, center=True)
    # manifold3d's cylinder runs along z: turn it to y.
    bore = bore.rotate([90, 0, 0])
    return box - bore


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "plate_scan.xyz"
    rng = np.random.default_rng(20261225)
    mesh = plate(**TRUTH).to_mesh()
    v = np.asarray(mesh.vert_properties)[:, :3].astype(float)
    f = np.asarray(mesh.tri_verts)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)
    area = np.linalg.norm(cross, axis=1)
    normal = cross / area[:, None]
    pick = rng.choice(len(f), POINTS, p=area / area.sum())
    r1, r2 = rng.random(POINTS), rng.random(POINTS)
    s = np.sqrt(r1)
    points = (1 - s)[:, None] * a[pick] + (s * (1 - r2))[:, None] * b[pick] + (s * r2)[:, None] * c[pick]
    points += normal[pick] * rng.normal(0, NOISE, POINTS)[:, None]
    stray = rng.random(POINTS) < OUTLIERS
    lo, hi = v.min(axis=0) - 0.2, v.max(axis=0) + 0.2
    points[stray] = rng.uniform(lo, hi, (stray.sum(), 3))
    with open(out, "w") as file:
        file.write("# A scan of the plate: x y z per point\n")
        np.savetxt(file, points, fmt="%.6f")
    print(f"{POINTS} points in {out}; the plate: " + ", ".join(f"{k} = {v}" for k, v in TRUTH.items()))


if __name__ == "__main__":
    main()
