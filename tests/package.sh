#!/usr/bin/env bash
# The Python package as a user gets it: maturin builds the abi3 wheel, a fresh venv
# installs it (with numpy, pytest and dask.distributed from PyPI), and its own
# tests (crates/python/tests) run there against the CLI built beside it.
set -euo pipefail
cd "$(dirname "$0")/.."

build=target/python-build
if [ ! -x "$build/bin/maturin" ]; then
    python3 -m venv "$build"
    "$build/bin/pip" install --quiet --disable-pip-version-check "maturin==1.16.0"
fi
rm -rf target/wheels
"$build/bin/maturin" build --release --quiet --manifest-path crates/python/Cargo.toml -o target/wheels

venv=target/python-fresh
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check target/wheels/cotopp-*.whl \
    -r crates/python/tests/requirements.txt
COTOPP_CLI="$PWD/target/release/cotopp" "$venv/bin/python" -m pytest -q crates/python/tests
