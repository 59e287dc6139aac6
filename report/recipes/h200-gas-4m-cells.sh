#!/usr/bin/env bash
# Whole steps of the 4M gas with the GPU's default of at most 1 cell per atom (the 8 of the
# builds before it: runs/h200-run-gas-4m.json at e35c8d1).
#   bash report/recipes/h200-gas-4m-cells.sh BIN OUT
set -u
BIN=${1:?usage: h200-gas-4m-cells.sh BIN OUT}
OUT=${2:?usage: h200-gas-4m-cells.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/gas-4m-cells}
mkdir -p "$W/runs" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-gas-4m-cells-log.txt"; tar -czf "$OUT/$DEV-results-gas-4m-cells.tar.gz" -C "$W" . ; }
step 100 "$BIN" run gas:n=4194304 --steps 200 --workgroup 128 --shader-checks unchecked --kernels auto \
  --json "$W/runs/$DEV-run-gas-4m-cells-1.json"; pack
