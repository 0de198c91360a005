"""Makes 3MF files through lib3mf's own API, so that their bytes are the 3MF Consortium's
library's, not sdfc's: `made_mesh.3mf` (a tetrahedron and a box as two build items, the box
moved by its item's transform) and `made_levelset.3mf` (a level set of an implicit function of
many node kinds: a rounded box blended with a sphere, with a gyroid band cut through it, over a
box mesh, the level set moved by its transform).

Usage: lib3mf_make.py DIR
"""

import sys

import lib3mf

w = lib3mf.get_wrapper()
out = sys.argv[1]
C = lib3mf.ImplicitNodeConfiguration


def position(x, y, z):
    p = lib3mf.Position()
    p.Coordinates[0], p.Coordinates[1], p.Coordinates[2] = x, y, z
    return p


def triangle(a, b, c):
    t = lib3mf.Triangle()
    t.Indices[0], t.Indices[1], t.Indices[2] = a, b, c
    return t


def box_mesh(model, lo, hi):
    m = model.AddMeshObject()
    for k in range(8):
        m.AddVertex(position(*[hi[a] if k >> a & 1 else lo[a] for a in range(3)]))
    for t in [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4), (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]:
        m.AddTriangle(triangle(*t))
    return m


def transform(tx, ty, tz):
    t = w.GetIdentityTransform()
    t.Fields[3][0], t.Fields[3][1], t.Fields[3][2] = tx, ty, tz
    return t


# Meshes: a tetrahedron at the origin and a unit box moved to x = 3.
model = w.CreateModel()
tet = model.AddMeshObject()
tet.SetName("tetrahedron")
for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]:
    tet.AddVertex(position(*p))
for t in [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]:
    tet.AddTriangle(triangle(*t))
model.AddBuildItem(tet, w.GetIdentityTransform())
cube = box_mesh(model, (0, 0, 0), (1, 1, 1))
model.AddBuildItem(cube, transform(3, 0, 0))
model.QueryWriter("3mf").WriteToFile(out + "/made_mesh.3mf")

# A level set.
model = w.CreateModel()
f = model.AddImplicitFunction()
f.SetDisplayName("made")
pos = f.AddInput("pos", "position", lib3mf.ImplicitPortType.Vector)
n = {}


def node(kind, name, *links, config=None):
    add = getattr(f, "Add" + kind + "Node")
    nd = add(name, config, name, "") if config is not None else add(name, name, "")
    n[name] = nd
    return nd


def link(src, dst):
    f.AddLink(src, dst)


# q = |pos| - half (a box of half extents 0.6, 0.4, 0.5), then rounded by 0.1
half = node("ConstVec", "half")
v = lib3mf.Vector()
v.Coordinates[0], v.Coordinates[1], v.Coordinates[2] = 0.6, 0.4, 0.5
half.SetVector(v)
ab = node("Abs", "ab", config=C.VectorToVector)
link(pos, ab.GetInputA())
q = node("Subtraction", "q", config=C.VectorToVector)
link(ab.GetOutputResult(), q.GetInputA())
link(half.GetOutputVector(), q.GetInputB())
zero = node("Constant", "zero")
zero.SetConstant(0.0)
zv = node("VectorFromScalar", "zv")
link(zero.GetOutputValue(), zv.GetInputA())
qp = node("Max", "qp", config=C.VectorToVector)
link(q.GetOutputResult(), qp.GetInputA())
link(zv.GetOutputResult(), qp.GetInputB())
outside = node("Length", "outside")
link(qp.GetOutputResult(), outside.GetInputA())
dq = node("DecomposeVector", "dq")
link(q.GetOutputResult(), dq.GetInputA())
m1 = node("Max", "m1", config=C.ScalarToScalar)
link(dq.GetOutputX(), m1.GetInputA())
link(dq.GetOutputY(), m1.GetInputB())
m2 = node("Max", "m2", config=C.ScalarToScalar)
link(m1.GetOutputResult(), m2.GetInputA())
link(dq.GetOutputZ(), m2.GetInputB())
inside = node("Min", "inside", config=C.ScalarToScalar)
link(m2.GetOutputResult(), inside.GetInputA())
link(zero.GetOutputValue(), inside.GetInputB())
boxd = node("Addition", "boxd", config=C.ScalarToScalar)
link(outside.GetOutputResult(), boxd.GetInputA())
link(inside.GetOutputResult(), boxd.GetInputB())
r = node("Constant", "r")
r.SetConstant(0.1)
rounded = node("Subtraction", "rounded", config=C.ScalarToScalar)
link(boxd.GetOutputResult(), rounded.GetInputA())
link(r.GetOutputResult() if hasattr(r, "GetOutputResult") else r.GetOutputValue(), rounded.GetInputB())
# a sphere of radius 0.45 at (0.5, 0.35, 0): pos - c, length, - radius
cvec = node("ComposeVector", "cvec")
cx, cy = node("Constant", "cx"), node("Constant", "cy")
cx.SetConstant(0.5)
cy.SetConstant(0.35)
link(cx.GetOutputValue(), cvec.GetInputX())
link(cy.GetOutputValue(), cvec.GetInputY())
link(zero.GetOutputValue(), cvec.GetInputZ())
rel = node("Subtraction", "rel", config=C.VectorToVector)
link(pos, rel.GetInputA())
link(cvec.GetOutputResult(), rel.GetInputB())
rl = node("Length", "rl")
link(rel.GetOutputResult(), rl.GetInputA())
rad = node("Constant", "rad")
rad.SetConstant(0.45)
sphere = node("Subtraction", "sphere", config=C.ScalarToScalar)
link(rl.GetOutputResult(), sphere.GetInputA())
link(rad.GetOutputValue(), sphere.GetInputB())
# union: select(a < b, a, b)
u = node("Select", "u", config=C.ScalarToScalar)
for port, src in [("A", rounded), ("B", sphere), ("C", rounded), ("D", sphere)]:
    link(src.GetOutputResult(), getattr(u, "GetInput" + port)())
# a gyroid band: |sin(x·8) cos(y·8) + sin(y·8) cos(z·8) + sin(z·8) cos(x·8)| / 8 - 0.03, cut away
eight = node("Constant", "eight")
eight.SetConstant(8.0)
e8 = node("VectorFromScalar", "e8")
link(eight.GetOutputValue(), e8.GetInputA())
sp = node("Multiplication", "sp", config=C.VectorToVector)
link(pos, sp.GetInputA())
link(e8.GetOutputResult(), sp.GetInputB())
ds = node("DecomposeVector", "ds")
link(sp.GetOutputResult(), ds.GetInputA())
terms = []
outs = {"x": ds.GetOutputX(), "y": ds.GetOutputY(), "z": ds.GetOutputZ()}
for a, b in [("x", "y"), ("y", "z"), ("z", "x")]:
    s = node("Sin", "sin" + a, config=C.ScalarToScalar)
    c = node("Cos", "cos" + b, config=C.ScalarToScalar)
    link(outs[a], s.GetInputA())
    link(outs[b], c.GetInputA())
    t = node("Multiplication", "term" + a, config=C.ScalarToScalar)
    link(s.GetOutputResult(), t.GetInputA())
    link(c.GetOutputResult(), t.GetInputB())
    terms.append(t)
g1 = node("Addition", "g1", config=C.ScalarToScalar)
link(terms[0].GetOutputResult(), g1.GetInputA())
link(terms[1].GetOutputResult(), g1.GetInputB())
g = node("Addition", "g", config=C.ScalarToScalar)
link(g1.GetOutputResult(), g.GetInputA())
link(terms[2].GetOutputResult(), g.GetInputB())
ga = node("Abs", "ga", config=C.ScalarToScalar)
link(g.GetOutputResult(), ga.GetInputA())
gd = node("Division", "gd", config=C.ScalarToScalar)
link(ga.GetOutputResult(), gd.GetInputA())
link(eight.GetOutputValue(), gd.GetInputB())
th = node("Constant", "th")
th.SetConstant(0.03)
band = node("Subtraction", "band", config=C.ScalarToScalar)
link(gd.GetOutputResult(), band.GetInputA())
link(th.GetOutputValue(), band.GetInputB())
# difference: max(u, -band)
mone = node("Constant", "mone")
mone.SetConstant(-1.0)
nb = node("Multiplication", "nb", config=C.ScalarToScalar)
link(band.GetOutputResult(), nb.GetInputA())
link(mone.GetOutputValue(), nb.GetInputB())
shape = node("Max", "shape", config=C.ScalarToScalar)
link(u.GetOutputResult(), shape.GetInputA())
link(nb.GetOutputResult(), shape.GetInputB())
o = f.AddOutput("shape", "signed distance", lib3mf.ImplicitPortType.Scalar)
link(shape.GetOutputResult(), o)
domain = box_mesh(model, (-1, -1, -1), (1.2, 1, 1))
ls = model.AddLevelSet()
ls.SetFunction(f)
ls.SetChannelName("shape")
ls.SetMesh(domain)
ls.SetMeshBBoxOnly(True)
model.AddBuildItem(ls, transform(0.25, 0, 0))
model.QueryWriter("3mf").WriteToFile(out + "/made_levelset.3mf")
