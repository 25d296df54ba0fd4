#!/usr/bin/env bash
# The whole test suite, as CI runs it: `bash tests/run.sh` from anywhere.
# Installs nothing outside the repository (cargo fetches the crates).
set -euo pipefail
cd "$(dirname "$0")/.."

# nextest does not run doc tests: run them first, the main suite last.
cargo test --release --workspace --doc
# Release builds: the reference-task checks plan many grids and audit 10⁴ samples.
if cargo nextest --version >/dev/null 2>&1; then
    cargo nextest run --release --workspace --no-fail-fast
else
    cargo test --release --workspace --no-fail-fast
fi
