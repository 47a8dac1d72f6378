#!/usr/bin/env bash
# Every equation of the API documentation renders: builds the docs (every feature,
# `-D warnings`, the shipped KaTeX header) and runs scripts/check-doc-math.mjs on them,
# which renders each equation with KaTeX (failing on a parse error) and runs the header
# itself on every page with math in jsdom. KaTeX is installed at the version the header
# loads, jsdom pinned, both into a temporary folder removed afterwards (or taken from
# NODE_MODULES when set: a folder holding `katex` and `jsdom`). Needs node and npm.
set -euo pipefail
cd "$(dirname "$0")/.."
header=docs/katex-header.html
version="$(scripts/katex-version.sh)"
modules="${NODE_MODULES:-}"
if [ -z "$modules" ]; then
    tmp="$(mktemp -d)"
    trap 'rm -rf "$tmp"' EXIT
    npm install --prefix "$tmp" --no-save --no-audit --no-fund --loglevel=error "katex@$version" "jsdom@26.1.0"
    modules="$tmp/node_modules"
fi
installed="$(node -p "require('$modules/katex/package.json').version")"
if [ "$installed" != "$version" ]; then
    echo "check-doc-math: $modules has KaTeX $installed, the header loads $version" >&2
    exit 2
fi
RUSTDOCFLAGS="--html-in-header $PWD/$header -D warnings" cargo doc --no-deps --all-features
node scripts/check-doc-math.mjs "$modules" target/doc/rotor_ftc
