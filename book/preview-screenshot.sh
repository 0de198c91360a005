#!/usr/bin/env bash
# The screenshot of `sdfc preview` in the book (book/src/pictures/preview.png), taken from headless
# Chromium on its software WebGPU adapter. Run from anywhere: book/preview-screenshot.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p sdfc-cli
tmp=$(mktemp -d)
target/release/sdfc preview examples/params.sdf --port 0 > "$tmp/url" 2>/dev/null &
preview=$!
trap 'kill $preview ${browser:-} 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"' EXIT
sleep 1
url=$(grep -o 'http://[^ ]*' "$tmp/url")
chromium --headless=new --no-sandbox --enable-unsafe-webgpu --enable-features=Vulkan --use-vulkan=swiftshader \
    --use-webgpu-adapter=swiftshader --use-angle=swiftshader --enable-unsafe-swiftshader --disable-vulkan-surface \
    --disable-background-networking --no-first-run --user-data-dir="$tmp/profile" --window-size=1100,760 \
    --remote-debugging-port=9237 "$url&still=1" >/dev/null 2>&1 &
browser=$!
sleep 3
node --experimental-websocket book/preview-screenshot.mjs 9237 book/src/pictures/preview.png
echo "wrote book/src/pictures/preview.png"
