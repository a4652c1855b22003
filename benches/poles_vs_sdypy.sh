#!/bin/sh
# sdypy-EMA against `tyrefit poles` on the measured beam, side by side (not run
# in CI). Makes a venv under target/ with sdypy-EMA and pyuff (pip), builds
# tyrefit in release mode and runs benches/poles_vs_sdypy.py. Extra arguments
# go to the script (e.g. --write-reference, --repeat 11).
#
#   sh benches/poles_vs_sdypy.sh                 # both BLAS threading defaults
#   OPENBLAS_NUM_THREADS=1 sh benches/poles_vs_sdypy.sh   # one thread each
set -eu
cd "$(dirname "$0")/.."
VENV="${SDYPY_VENV:-target/sdypy-venv}"
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet sdypy-EMA pyuff
fi
nice -n 10 cargo build --release --quiet
exec "$VENV/bin/python" benches/poles_vs_sdypy.py --tyrefit target/release/tyrefit "$@"
