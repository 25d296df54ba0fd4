#!/usr/bin/env bash
# The whole test suite, as CI runs it: `bash tests/run.sh` from anywhere.
# Checks formatting, lints and docs, builds everything, makes a Python venv with
# fmpy, pytest, toppra and Pinocchio (with example-robot-data's URDFs) in .venv
# (first run only), then runs the Rust tests (doc tests, then nextest), the Python suite,
# the Python package's own tests in a fresh venv (tests/package.sh) and valgrind
# memcheck (tests/memcheck.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

# Habits first (they fail fast): formatting, lints with warnings denied (reasoned
# allows in Cargo.toml's [workspace.lints] and at the sites), and the docs.
for component in rustfmt clippy; do
    cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1 || rustup component add "$component"
done
cargo fmt --all --check
cargo clippy --release --workspace --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps

# Release build of the CLI and the FMU library: `cargo test` does not rebuild the
# cdylib, and the importer test and fmpy load it from target/release/.
cargo build --release --workspace

venv=.venv
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import fmpy, pytest, toppra, pinocchio" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r tests/python/requirements.txt
fi

cargo test --release --workspace --doc
if cargo nextest --version >/dev/null 2>&1; then
    cargo nextest run --release --workspace --no-fail-fast
else
    cargo test --release --workspace --no-fail-fast
fi
"$venv/bin/python" -m pytest -q tests/python
bash tests/package.sh
# Memory: valgrind memcheck on the FMU importer tests and an fmpy simulation.
if command -v valgrind >/dev/null 2>&1; then
    bash tests/memcheck.sh
else
    echo "valgrind not found: memcheck skipped"
fi
