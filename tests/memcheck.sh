#!/usr/bin/env bash
# valgrind memcheck on the Rust FMU importer tests and on an fmpy simulation of the
# FMU: no invalid reads or writes, no use of uninitialised values (exit 1 if any).
# `bash tests/memcheck.sh` (after `bash tests/run.sh` has built everything and made .venv).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --workspace
exe=$(cargo test --release -p cotopp-fmu --test importer --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\))/\1/p' | tail -1)
vg=(valgrind --error-exitcode=1 --errors-for-leak-kinds=none --leak-check=no --track-origins=yes --quiet)
echo "== memcheck: FMU importer tests ($exe)"
# The memory-growth tests (thousands of plans) are for RSS, and the concurrency test
# for timing (valgrind serialises threads), not for memcheck.
"${vg[@]}" "$exe" --test-threads=1 --skip ten_thousand --skip freeing_an_instance --skip planning_in_one_instance 2>&1 | tail -3
target/release/cotopp fmu -o target/fmu/memcheck.fmu
echo "== memcheck: fmpy simulation of the FMU"
# pymalloc hides allocations from valgrind; only the FMU's library matters here.
PYTHONMALLOC=malloc "${vg[@]}" --suppressions=tests/python.supp .venv/bin/python -c "
from fmpy import simulate_fmu
r = simulate_fmu('target/fmu/memcheck.fmu', output_interval=0.002, stop_time=0.3, start_values={'gridPoints': 400})
print('simulated', len(r), 'steps, final s =', r['s'][-1])
"
echo "memcheck: no errors"
