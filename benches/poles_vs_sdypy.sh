#!/bin/sh
# sdypy-EMA against `tyrefit poles` on the measured beam, side by side (not run
# in CI). Makes a venv under target/ with sdypy-EMA and pyuff (pip; SDYPY_VENV
# chooses another), builds tyrefit and the bench binary examples/poles_bench.rs
# in release mode and runs benches/poles_vs_sdypy.py; extra arguments go to the
# script (e.g. --write-reference, --repeat 11). tyrefit runs on one thread.
#
#   sh benches/poles_vs_sdypy.sh                          # numpy's default BLAS threads
#   OPENBLAS_NUM_THREADS=1 sh benches/poles_vs_sdypy.sh   # one thread for sdypy too
set -eu
cd "$(dirname "$0")/.."
VENV="${SDYPY_VENV:-target/sdypy-venv}"
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet sdypy-EMA pyuff
fi
nice -n 10 cargo build --release --quiet --bin tyrefit --example poles_bench
exec "$VENV/bin/python" benches/poles_vs_sdypy.py --tyrefit target/release/tyrefit \
    --bench target/release/examples/poles_bench "$@"
