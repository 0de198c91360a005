#!/usr/bin/env bash
# Fills the fuzz corpora from examples/ and the conformance scenes.
set -euo pipefail
cd "$(dirname "$0")"
for t in parse compile editor; do
    mkdir -p "corpus/$t"
    cp ../examples/*.sdf ../tests/conformance/*.sdf "corpus/$t/" 2>/dev/null || true
done
