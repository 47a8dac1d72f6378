#!/usr/bin/env bash
# The API documentation with its equations rendered offline (`cargo doc` on a plane):
# installs KaTeX once with npm, at the version docs/katex-header.html names, into
# target/katex/ (or KATEX_DIR); writes target/katex-offline/ (KaTeX's script, and its
# style sheet with the fonts inlined as data: URIs, so no browser's file:// rules can
# block them) and target/katex-header-offline.html (the shipped header, loading those
# files instead of the CDN); then runs `cargo doc --no-deps` with that header and any
# further arguments (`--open`, `--all-features`). Needs node and npm, and the network for
# the first install only. The pages point at target/katex-offline/ by absolute path:
# rebuild them after moving the checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
header=docs/katex-header.html
version="$(scripts/katex-version.sh)"
dir="${KATEX_DIR:-$PWD/target/katex}"
dist="$dir/node_modules/katex/dist"
if [ "$(node -p "require('$dir/node_modules/katex/package.json').version" 2>/dev/null || true)" != "$version" ]; then
    mkdir -p "$dir"
    npm install --prefix "$dir" --no-save --no-audit --no-fund --loglevel=error "katex@$version"
fi
out="$PWD/target/katex-offline"
mkdir -p "$out"
cp "$dist/katex.min.js" "$out/katex.min.js"
# Each @font-face keeps its woff2 source, inlined; the woff and ttf fallbacks are dropped.
node -e '
const fs = require("fs"), path = require("path");
const [dist, target] = process.argv.slice(1);
const css = fs.readFileSync(path.join(dist, "katex.min.css"), "utf8").replace(
    /src:url\((fonts\/[^)]+\.woff2)\) format\("woff2"\)(,url\([^)]+\) format\("[a-z]+"\))*/g,
    (_, font) => `src:url(data:font/woff2;base64,${fs.readFileSync(path.join(dist, font)).toString("base64")}) format("woff2")`);
if (/url\(fonts\//.test(css)) { console.error("doc-offline: a font of katex.min.css was not inlined"); process.exit(1); }
fs.writeFileSync(target, css);
' "$dist" "$out/katex.min.css"
offline="$PWD/target/katex-header-offline.html"
sed -e "s|https://cdn\.jsdelivr\.net/npm/katex@$version/dist/|file://$out/|g" \
    -e 's| integrity="[^"]*"||; s| crossorigin="anonymous"||' "$header" > "$offline"
if grep -q "cdn\.jsdelivr" "$offline"; then
    echo "doc-offline: $offline still loads from the CDN" >&2
    exit 1
fi
RUSTDOCFLAGS="--html-in-header $offline" cargo doc --no-deps "$@"
echo "doc-offline: equations rendered by the local KaTeX $version ($out)"
