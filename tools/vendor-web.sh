#!/usr/bin/env bash
# Vendor the paint page's front-end libraries (three.js, pinned by web/package-lock.json) from the npm
# registry into src/scatterlab/paint/static/vendor. Needs Node.js' npm; without it the page cannot start
# and `scatterlab paint` says so.
set -euo pipefail
cd "$(dirname "$0")/.."
dest=src/scatterlab/paint/static/vendor
if ! command -v npm >/dev/null 2>&1; then
  echo "vendor-web: npm not found: install Node.js (Debian: apt-get install npm) for 'scatterlab paint'" >&2
  exit 0
fi
npm ci --prefix web --no-audit --no-fund --loglevel=error >&2
three=web/node_modules/three
rm -rf "$dest.tmp"
mkdir -p "$dest.tmp/addons/controls" "$dest.tmp/addons/webxr"
cp "$three/build/three.module.js" "$three/build/three.core.js" "$three/LICENSE" "$dest.tmp/"
cp "$three/examples/jsm/controls/OrbitControls.js" "$dest.tmp/addons/controls/"
cp "$three/examples/jsm/webxr/VRButton.js" "$dest.tmp/addons/webxr/"
rm -rf "$dest" && mv "$dest.tmp" "$dest"
