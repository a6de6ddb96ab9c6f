#!/usr/bin/env bash
# Vendors the viewer's third-party assets (uPlot) into web-static/vendor/ from npm.
# The npm packages are pinned in tests/browser/package-lock.json; no CDN is used at run time.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
pkg=$here/../tests/browser
if [[ ! -f $pkg/node_modules/uplot/dist/uPlot.iife.min.js || $pkg/package-lock.json -nt $pkg/node_modules/.package-lock.json ]]; then
    (cd "$pkg" && npm ci --no-audit --no-fund --loglevel=error)
fi
mkdir -p "$here/vendor"
cp "$pkg/node_modules/uplot/dist/uPlot.iife.min.js" "$pkg/node_modules/uplot/dist/uPlot.min.css" "$here/vendor/"
echo "web-static/vendor: uPlot $(node -p "require('$pkg/node_modules/uplot/package.json').version")"
