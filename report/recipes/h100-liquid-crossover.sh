#!/usr/bin/env bash
# The LJ liquid's crossover between all pairs and the grid, below the 4000 atoms of the grid
# sweep (at 4000 the grid is already faster on the H100): lj-v1-x2, lj-cell and auto at 256,
# 864, 2048 and 4000 atoms, so that auto's choice is tested where the curves cross.
#   bash report/recipes/h100-liquid-crossover.sh BIN OUT
set -u
BIN=${1:?usage: h100-liquid-crossover.sh BIN OUT}
OUT=${2:?usage: h100-liquid-crossover.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
step 120 "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^8,864,2^11,4000 \
  --workgroup 128 --shader-checks unchecked --budget-s 0.25 --max-call-s 1.5 \
  --out "$OUT/$DEV-grid-liquid-small.json"
