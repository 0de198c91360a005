"""Reads 3MF files with lib3mf, the 3MF Consortium's own library, and reports what it found as
one JSON object per file: the reader's warnings, the mesh objects (triangles, vertices), the
colour groups (their colours), and the level sets. With --points FILE, it also evaluates each
level set's implicit function at the points (one `x y z` per line) by an evaluator written from
the Volumetric and Implicit extensions' specification (the node table of its chapter 5), not
from sdfc's code, and reports the values.

Usage: lib3mf_read.py FILE.3mf... [--points FILE]
"""

import json
import sys

import lib3mf
import numpy as np

T = lib3mf.ImplicitNodeType


def evaluate(function, pos):
    """The function's outputs at the points `pos` (N × 3), as the specification defines each node."""
    values = {("inputs", "pos"): pos}
    nodes = {}
    it = function.GetNodes()
    while it.MoveNext():
        n = it.GetCurrent()
        nodes[n.GetIdentifier()] = n
    done = set()

    refs = {}
    for name, node in nodes.items():
        ins = []
        pit = node.GetInputs()
        while pit.MoveNext():
            p = pit.GetCurrent()
            src, out = p.GetReference().split(".")
            ins.append((p.GetIdentifier(), src, out))
        refs[name] = ins

    def inputs(node):
        return {port: values[(src, out)] for port, src, out in refs[node.GetIdentifier()]}

    def order(root):
        """The nodes `root` reads, each after those it reads (iteratively: graphs are deep)."""
        out, state, stack = [], {}, [(root, False)]
        while stack:
            name, expanded = stack.pop()
            if expanded:
                state[name] = "done"
                out.append(name)
                continue
            if state.get(name) == "done" or name == "inputs":
                continue
            if state.get(name) == "open":
                raise ValueError("the graph has a cycle through " + name)
            if name not in nodes:
                raise ValueError("a reference names node %s, which the function does not hold" % name)
            state[name] = "open"
            stack.append((name, True))
            for _, src, _ in refs[name]:
                if state.get(src) != "done" and src != "inputs":
                    if state.get(src) == "open":
                        raise ValueError("the graph has a cycle through " + src)
                    stack.append((src, False))
        return out

    def run(root):
        for name in order(root):
            if name not in done:
                compute(name)

    def compute(name):
        node = nodes[name]
        t = node.GetNodeType()
        i = inputs(node)
        a, b = i.get("A"), i.get("B")
        out = {}
        if t == T.Constant:
            out["value"] = np.full(len(pos), node.GetConstant())
        elif t == T.ConstVec:
            v = node.GetVector()
            out["vector"] = np.tile([v.Coordinates[0], v.Coordinates[1], v.Coordinates[2]], (len(pos), 1))
        elif t == T.DecomposeVector:
            out["x"], out["y"], out["z"] = a[:, 0], a[:, 1], a[:, 2]
        elif t == T.ComposeVector:
            out["result"] = np.stack([i["x"], i["y"], i["z"]], axis=1)
        elif t == T.VectorFromScalar:
            out["result"] = np.stack([a, a, a], axis=1)
        elif t == T.Length:
            out["result"] = np.sqrt((a * a).sum(axis=1))
        elif t == T.Dot:
            out["result"] = (a * b).sum(axis=1)
        elif t == T.Cross:
            out["result"] = np.cross(a, b)
        else:
            f = {
                T.Addition: lambda: a + b,
                T.Subtraction: lambda: a - b,
                T.Multiplication: lambda: a * b,
                T.Division: lambda: a / b,
                T.Min: lambda: np.minimum(a, b),
                T.Max: lambda: np.maximum(a, b),
                T.Abs: lambda: np.abs(a),
                # "as known from C++ fmod": A - B * trunc(A / B)
                T.Fmod: lambda: a - b * np.trunc(a / b),
                # "as know from GLSL mod": A - B * floor(A / B)
                T.Mod: lambda: a - b * np.floor(a / b),
                T.Pow: lambda: np.power(a, b),
                T.Sqrt: lambda: np.sqrt(a),
                T.Exp: lambda: np.exp(a),
                T.Log: lambda: np.log(a),
                T.Log2: lambda: np.log2(a),
                T.Log10: lambda: np.log10(a),
                T.Sinus: lambda: np.sin(a),
                T.Cosinus: lambda: np.cos(a),
                T.Tan: lambda: np.tan(a),
                T.ArcSin: lambda: np.arcsin(a),
                T.ArcCos: lambda: np.arccos(a),
                T.ArcTan: lambda: np.arctan(a),
                T.ArcTan2: lambda: np.arctan2(a, b),
                T.Sinh: lambda: np.sinh(a),
                T.Cosh: lambda: np.cosh(a),
                T.Tanh: lambda: np.tanh(a),
                T.Round: lambda: np.round(a),
                T.Ceil: lambda: np.ceil(a),
                T.Floor: lambda: np.floor(a),
                T.Sign: lambda: np.sign(a),
                T.Fract: lambda: a - np.floor(a),
                # "If A < B then the result is C, otherwise D."
                T.Select: lambda: np.where(a < b, i.get("C"), i.get("D")),
                # "max(min, min(A, max))"
                T.Clamp: lambda: np.maximum(i["min"], np.minimum(a, i["max"])),
            }.get(t)
            if f is None:
                raise ValueError("node type %s is not in this evaluator" % t)
            out["result"] = f()
        for k, v in out.items():
            values[(name, k)] = v
        done.add(name)

    outputs = {}
    oit = function.GetOutputs()
    while oit.MoveNext():
        o = oit.GetCurrent()
        src, out = o.GetReference().split(".")
        if src != "inputs":
            run(src)
        outputs[o.GetIdentifier()] = values[(src, out)]
    return outputs, {str(nodes[k].GetNodeType()).split(".")[-1] for k in nodes}


def main():
    args = sys.argv[1:]
    points = None
    if "--points" in args:
        k = args.index("--points")
        points = np.loadtxt(args[k + 1], ndmin=2)
        del args[k : k + 2]
    w = lib3mf.get_wrapper()
    for path in args:
        model = w.CreateModel()
        reader = model.QueryReader("3mf")
        reader.SetStrictModeActive(True)
        report = {"file": path}
        try:
            reader.ReadFromFile(path)
        except Exception as e:  # the library's own refusal, reported as it says it
            report["error"] = str(e)
            print(json.dumps(report))
            continue
        report["warnings"] = [reader.GetWarning(i)[0] for i in range(reader.GetWarningCount())]
        report["unit"] = lib3mf.ModelUnit(model.GetUnit()).name
        meshes = []
        it = model.GetMeshObjects()
        while it.MoveNext():
            o = it.GetCurrentMeshObject()
            meshes.append({"name": o.GetName(), "triangles": o.GetTriangleCount(), "vertices": o.GetVertexCount()})
        report["meshes"] = meshes
        groups = []
        it = model.GetColorGroups()
        while it.MoveNext():
            g = it.GetCurrentColorGroup()
            ids = g.GetAllPropertyIDs()
            groups.append([w.ColorToRGBA(g.GetColor(i)) for i in ids])
        report["color_groups"] = groups
        sets = []
        it = model.GetLevelSets()
        while it.MoveNext():
            ls = it.GetCurrentLevelSet()
            entry = {"channel": ls.GetChannelName(), "bbox_only": ls.GetMeshBBoxOnly()}
            mesh = ls.GetMesh()
            corners = [mesh.GetVertex(k).Coordinates for k in range(mesh.GetVertexCount())]
            entry["box"] = [min(c[a] for c in corners) for a in range(3)] + [max(c[a] for c in corners) for a in range(3)]
            # The level set hands back its function as a plain `Function`; the model's resource of
            # that id is the implicit function itself.
            function = model.GetResourceByID(ls.GetFunction().GetUniqueResourceID())
            if points is not None:
                outputs, kinds = evaluate(function, points)
                entry["values"] = [float(v) for v in outputs[ls.GetChannelName()]]
                entry["node_types"] = sorted(kinds)
            # The colour: the volume data's colour function, its channel at the points
            # (truncated to [0, 1], as the specification says a consumer does).
            volume = ls.GetVolumeData()
            if volume is not None:
                try:
                    color = volume.GetColor()
                except Exception:
                    color = None
                if color is not None:
                    entry["color_channel"] = color.GetChannelName()
                    if points is not None:
                        cf = model.GetResourceByID(color.GetFunctionResourceID())
                        outputs, _ = evaluate(cf, points)
                        entry["colors"] = np.clip(outputs[color.GetChannelName()], 0.0, 1.0).tolist()
            sets.append(entry)
        report["level_sets"] = sets
        print(json.dumps(report))


if __name__ == "__main__":
    main()
