#!/usr/bin/env bash
# Regenerates every picture of the README gallery (examples/gallery/) from examples/*.sdf, with
# the release build of sdfc. Run from anywhere: book/render-pictures.sh [WIDTH HEIGHT]
set -euo pipefail
cd "$(dirname "$0")/.."
w=${1:-480}
h=${2:-270}
cargo build --release -q -p sdfc-cli
mkdir -p examples/gallery
for scene in examples/*.sdf; do
    name=$(basename "$scene" .sdf)
    echo "rendering $name"
    target/release/sdfc render "$scene" -o "examples/gallery/$name.png" --width "$w" --height "$h"
done
