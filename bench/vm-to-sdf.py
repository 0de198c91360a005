#!/usr/bin/env python3
"""Translates one of fidget's `.vm` models (one instruction per line: `NAME OP ARGS…`) into an
`.sdf` scene: the instructions become the `let`s of one `field { … }` (or `profile { … }` with
`--profile`), in order, and the last one is its distance.

    bench/vm-to-sdf.py models/prospero.vm > prospero.sdf
    bench/vm-to-sdf.py --profile --extrude 0.1 models/prospero.vm > prospero-3d.sdf

fidget's models are not copied into this repository: `bench/prospero.sh` fetches them.
"""

import argparse
import sys

UNARY = {"neg": "-({})", "square": "({0} * {0})", "sqrt": "sqrt({})", "abs": "abs({})",
         "sin": "sin({})", "cos": "cos({})", "exp": "exp({})", "ln": "log({})",
         "recip": "(1 / {})", "floor": "floor({})", "ceil": "ceil({})", "round": "round({})"}
BINARY = {"add": "{} + {}", "sub": "{} - {}", "mul": "{} * {}", "div": "{} / {}",
          "min": "min({}, {})", "max": "max({}, {})", "atan": "atan2({}, {})",
          "mod": "{} % {}"}
VARS = {"var-x": "p.x", "var-y": "p.y", "var-z": "p.z"}


def translate(lines, profile, extrude, lipschitz, source):
    body = []
    last = None
    names = {}
    for number, line in enumerate(lines, 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        name, op, *args = line.split()
        local = "t" + name.lstrip("_")
        names[name] = local

        def arg(i):
            try:
                return names[args[i]]
            except (KeyError, IndexError):
                sys.exit(f"line {number}: `{line}` reads a value that is not defined before it")

        if op == "const":
            value = f"{float(args[0])!r}"
            text = value if not value.startswith("-") else f"({value})"
        elif op in VARS:
            if profile and op == "var-z":
                sys.exit(f"line {number}: a profile has no z")
            text = VARS[op]
        elif op in UNARY:
            text = UNARY[op].format(arg(0))
        elif op in BINARY:
            text = BINARY[op].format(arg(0), arg(1))
        else:
            sys.exit(f"line {number}: unknown instruction `{op}`")
        body.append(f"        let {local} = {text}")
        last = local
    if last is None:
        sys.exit("no instructions")
    block = "profile" if profile else "field"
    head = f"{block}(lipschitz: {lipschitz})" if lipschitz != 1 else block
    shape = f"    {head} {{\n" + "\n".join(body) + f"\n        {last}\n    }}"
    if extrude is not None:
        shape += f".extrude({extrude})"
    return (f"// {source}, translated by bench/vm-to-sdf.py.\n"
            f"scene {{\n{shape}\n}}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("vm")
    ap.add_argument("--profile", action="store_true", help="a 2D profile (the model reads x and y only)")
    ap.add_argument("--extrude", type=float, help="lift the profile into a solid of this height")
    ap.add_argument("--lipschitz", type=float, default=1.0)
    ap.add_argument("--source", default=None, help="where the model came from, for the header")
    a = ap.parse_args()
    if a.extrude is not None and not a.profile:
        sys.exit("--extrude lifts a profile: give --profile too")
    with open(a.vm) as f:
        lines = f.readlines()
    sys.stdout.write(translate(lines, a.profile, a.extrude, a.lipschitz, a.source or a.vm))


if __name__ == "__main__":
    main()
