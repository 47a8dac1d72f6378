#!/usr/bin/env bash
# Prints the KaTeX version docs/katex-header.html loads from the CDN
# (cdn.jsdelivr.net/npm/katex@X.Y.Z/dist/katex.min.js): the one version that
# scripts/check-doc-math.sh tests with and scripts/doc-offline.sh installs. Exit 2 if none.
set -euo pipefail
cd "$(dirname "$0")/.."
header=docs/katex-header.html
version="$(sed -n 's|.*cdn\.jsdelivr\.net/npm/katex@\([0-9][0-9.]*\)/dist/katex\.min\.js.*|\1|p' "$header")"
if [ -z "$version" ]; then
    echo "$header names no KaTeX version (cdn.jsdelivr.net/npm/katex@X.Y.Z/dist/katex.min.js)" >&2
    exit 2
fi
echo "$version"
