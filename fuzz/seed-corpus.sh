#!/usr/bin/env bash
# Fills the fuzz corpora from examples/, the conformance scenes and seeds/ (shapes that found
# emitter bugs: several warped members in one block, warps under blends, warps on blocks).
set -euo pipefail
cd "$(dirname "$0")"
for t in parse compile editor fit; do
    mkdir -p "corpus/$t"
    cp ../examples/*.sdf ../tests/conformance/*.sdf seeds/*.sdf "corpus/$t/" 2>/dev/null || true
done
# Mesh files: a small mesh of each format that sdfc writes.
mkdir -p corpus/mesh_file
for ext in stl obj ply glb; do
    cargo run --quiet --release --manifest-path ../Cargo.toml -p sdfc-cli -- mesh ../bench/mesh/part.sdf \
        -o "corpus/mesh_file/part.$ext" --resolution 12
done
