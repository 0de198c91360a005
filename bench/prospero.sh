#!/usr/bin/env bash
# Prospero, the field's standard stress test (a 2D distance field of 7 866 operations: the text
# of a monologue; `models/prospero.vm` of mkeeter/fidget), drawn by sdfc and by fidget side by
# side in one run, whole processes, each figure the median of five runs taken alternately:
#
# - the 1024² mask: `sdfc render --section z=0 --aov mask --backend cpu` against fidget's JIT
#   with interval pruning (`render2d -e jit --mode mono`);
# - the distance at the 1 048 576 pixel centres: `sdfc eval --points` (reading the points and
#   printing the distances included) against fidget's brute mode (`--mode brute`: every pixel,
#   no pruning);
# - `sdfc compile` (parse to validated WGSL);
# - the two masks compared pixel by pixel, and the pixels that differ away from the edges;
# - `sdfc compile` of generated fields of 4 000 to 32 000 shared `let`s, to show the compile is
#   linear in the size of the expression.
#
# The model is not copied into this repository: it is read from a fetched snapshot of
# mkeeter/fidget and translated by bench/vm-to-sdf.py; fidget-cli is built from the same
# snapshot, outside this workspace (`cargo build --release -p fidget-cli`).
# Usage: FIDGET_SRC=/path/to/fidget bench/prospero.sh   (FIDGET=/path/to/fidget-cli if not in
# $FIDGET_SRC/target/release; needs PyPI's pillow and numpy)
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
: "${FIDGET_SRC:?set FIDGET_SRC to a checkout of mkeeter/fidget}"
fidget=${FIDGET:-$FIDGET_SRC/target/release/fidget-cli}
setup
machine
echo "fidget: $(git -C "$FIDGET_SRC" log -1 --format='%h %s' 2>/dev/null || echo "$FIDGET_SRC")"
vm=$FIDGET_SRC/models/prospero.vm
python3 bench/vm-to-sdf.py "$vm" --source "mkeeter/fidget models/prospero.vm" > "$tmp/prospero.sdf"
python3 - "$tmp" <<'PY'
import sys
n, out = 1024, sys.argv[1]
with open(out + "/pixels.txt", "w") as f:
    for j in range(n):
        y = 1 - 2 * (j + 0.5) / n
        f.write("".join(f"{-1 + 2 * (i + 0.5) / n} {y} 0\n" for i in range(n)))
PY
# `time5 NAME COMMAND…`: the median wall time of five runs, alternating with the other side
# by being called in turn.
declare -A runs
time1() {
    local name=$1
    shift
    local s e
    s=$(date +%s.%N)
    "$@" >/dev/null 2>&1
    e=$(date +%s.%N)
    runs[$name]+="$(echo "$e - $s" | bc) "
}
med() {
    printf '%s\n' ${runs[$1]} | sort -n | sed -n 3p
}
for _ in 1 2 3 4 5; do
    time1 sdfc_mask "$sdfc" render "$tmp/prospero.sdf" --section z=0 --window=-1,-1,1,1 --width 1024 --height 1024 --aov mask --backend cpu -o "$tmp/sdfc.png"
    time1 fidget_mask "$fidget" render2d -i "$vm" -e jit --mode mono -s 1024 -o "$tmp/fidget.png"
    time1 sdfc_eval "$sdfc" eval "$tmp/prospero.sdf" --points "$tmp/pixels.txt"
    time1 fidget_brute "$fidget" render2d -i "$vm" -e jit --mode brute -s 1024 -o "$tmp/brute.png"
    time1 sdfc_compile "$sdfc" compile "$tmp/prospero.sdf" -o "$tmp/prospero.wgsl"
done
echo
echo "| Prospero, 1024², whole processes | sdfc (CPU backend) | fidget (JIT) |"
echo "|---|---:|---:|"
printf '| the mask (fidget: interval pruning) | %.3f s | %.3f s |\n' "$(med sdfc_mask)" "$(med fidget_mask)"
printf '| every pixel centre (sdfc: `eval` of a points file; fidget: brute mode) | %.3f s | %.3f s |\n' "$(med sdfc_eval)" "$(med fidget_brute)"
printf '| compile to validated WGSL | %.3f s | |\n' "$(med sdfc_compile)"
echo
"$sdfc" render "$tmp/prospero.sdf" --section z=0 --window=-1,-1,1,1 --width 1024 --height 1024 --aov mask --backend cpu -o "$tmp/sdfc.png" 2>/dev/null
python3 - "$tmp" <<'PY'
import sys
import numpy as np
from PIL import Image
from numpy.lib.stride_tricks import sliding_window_view
out = sys.argv[1]
a = np.array(Image.open(out + "/sdfc.png").convert("L")) > 127
b = np.array(Image.open(out + "/fidget.png").convert("L")) > 127
w = sliding_window_view(np.pad(a, 1, mode="edge"), (3, 3))
edge = w.min(axis=(2, 3)) != w.max(axis=(2, 3))
d = a != b
print(f"masks: {int(d.sum())} of {a.size} pixels differ, {int((d & ~edge).sum())} of them away from an edge")
PY

echo
echo "| generated field, shared lets | compile to validated WGSL | per 1 000 lets |"
echo "|---:|---:|---:|"
for n in 4000 8000 16000 32000; do
    python3 - "$n" > "$tmp/lets.sdf" <<'PY'
import random, sys
n = int(sys.argv[1])
random.seed(1)
out = ["scene {", "    field {", "        let v0 = length(p.xy) - 0.5"]
for i in range(1, n):
    b = f"v{max(0, i - 1 - int(random.random() * random.random() * i))}"
    if random.random() < 0.3:
        b = f"(length(p.xy - [{random.uniform(-1, 1):.3f}, {random.uniform(-1, 1):.3f}]) - 0.1)"
    op = random.choice(["min(v{a}, {b})", "max(v{a}, -{b})", "0.5 * (v{a} + {b})"])
    out.append(f"        let v{i} = " + op.format(a=i - 1, b=b))
print("\n".join(out + [f"        v{n - 1}", "    }", "}"]))
PY
    secs=$(median 3 "$sdfc" compile "$tmp/lets.sdf" -o "$tmp/lets.wgsl")
    printf '| %d | %.2f s | %.3f s |\n' "$n" "$secs" "$(echo "$secs * 1000 / $n" | bc -l)"
done
