#!/usr/bin/env bash
# Preview reload benchmark: for every example, the time from saving the scene file to the
# preview server's reload event (file watcher, settling, compile, WGSL emission) and to the
# page's next frame in headless Chromium on SwiftShader: the table of the book's preview
# section. Needs Debian's `chromium` (or SDFC_CHROMIUM). Run from anywhere: bench/preview.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p sdfc-cli
source bench/median.sh
machine
echo
python3 bench/preview_reload.py target/release/sdfc "${SDFC_CHROMIUM:-chromium}" examples/*.sdf
