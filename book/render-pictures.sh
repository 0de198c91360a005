#!/usr/bin/env bash
# Regenerates every picture: the README gallery (examples/gallery/, from examples/*.sdf) and the
# book's reference pictures (book/src/reference/pictures/, from book/src/reference/scenes/*.sdf,
# each at the size its own render block gives; the other pages' pictures from book/src/scenes/
# at 320x180, the Volumes chapter's from its examples at 480x270, 4 samples, and the Meshes in
# chapter's from its example at 480x270, the Fitting chapter's from its worked example), with the release
# build of sdfc.
# Run from anywhere: book/render-pictures.sh [GALLERY_WIDTH GALLERY_HEIGHT]
set -euo pipefail
cd "$(dirname "$0")/.."
w=${1:-480}
h=${2:-270}
cargo build --release -q -p sdfc-cli
mkdir -p examples/gallery book/src/reference/pictures
for scene in examples/*.sdf; do
    name=$(basename "$scene" .sdf)
    echo "rendering examples/$name"
    target/release/sdfc render "$scene" -o "examples/gallery/$name.png" --width "$w" --height "$h"
done
for scene in book/src/reference/scenes/*.sdf; do
    name=$(basename "$scene" .sdf)
    echo "rendering reference/$name"
    target/release/sdfc render "$scene" -o "book/src/reference/pictures/$name.png"
done
mkdir -p book/src/pictures
for scene in book/src/scenes/*.sdf; do
    name=$(basename "$scene" .sdf)
    echo "rendering $name"
    target/release/sdfc render "$scene" -o "book/src/pictures/$name.png" --width 320 --height 180 --samples 4
done
# The Meshes in chapter shows the example itself.
echo "rendering imported_part"
target/release/sdfc render examples/imported_part.sdf -o book/src/pictures/imported_part.png --width 480 --height 270
# The 3MF chapter shows the two-colour example.
echo "rendering two_colour_knob"
target/release/sdfc render examples/two_colour_knob.sdf -o book/src/pictures/two_colour_knob.png --width 640 --height 360
# ... and its 3MF mesh, drawn from the file in the colours of its colour group.
target/release/sdfc mesh examples/two_colour_knob.sdf -o target/knob.3mf
cargo run --release -q -p sdfc-cli --example mesh_preview -- target/knob.3mf book/src/pictures/knob_mesh.png 480 300
for name in fog_valley cloud light_shafts; do
    echo "rendering volumes-$name"
    target/release/sdfc render "examples/$name.sdf" -o "book/src/pictures/volumes-$name.png" --width 480 --height 270 --samples 4
done
# The Fitting chapter's worked example: the scan its script makes, the fit's loss plot and its
# picture of the start and the fit over the scan.
echo "fitting fit_plate"
target/release/sdfc render examples/fit_plate.sdf -o book/src/pictures/fit_plate.png --width 480 --height 270
python3 examples/scans/plate_scan.py target/plate_scan.xyz
target/release/sdfc fit examples/fit_plate.sdf --points target/plate_scan.xyz \
    --plot book/src/pictures/fit_plate_loss.svg --picture book/src/pictures/fit_plate_fit.png
