#!/usr/bin/env bash
# Each cargo feature alone, and the combinations docs/src/library.md documents, compile
# the library without a warning: `cargo rustc --profile check -- -D warnings` (a check
# build; the flag reaches this crate only, so the dependencies are not rebuilt for it).
# `cli` also checks the binary. Exits at the first combination that warns.
set -euo pipefail
cd "$(dirname "$0")/.."
combinations=(
    ""
    serde
    formats
    plots
    parallel
    campaign
    cli
    proptest
    internals
    formats,plots
    formats,parallel
    formats,plots,parallel
    formats,proptest
)
for features in "${combinations[@]}"; do
    echo "check-features: [${features}]"
    cargo rustc --quiet --lib --profile check --no-default-features --features "$features" -- -D warnings
done
cargo rustc --quiet --bin rotor-ftc --profile check --no-default-features --features cli -- -D warnings
echo "check-features: ${#combinations[@]} feature sets and the binary, no warning"
