#!/usr/bin/env bash
# The shorter H100 run that produced the LJ, grid and response data (the device time left
# after the machine was taken back mid-run allowed only this):
#   bash report/recipes/h100-short.sh BIN OUT
set -u
BIN=${1:?usage: h100-short.sh BIN OUT}
OUT=${2:?usage: h100-short.sh BIN OUT}
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
log() { echo "== $(date -u +%H:%M:%S) $*" | tee -a "$OUT/log.txt"; }
step() { log "$*"; "$@" 2>&1 | tail -n 8 | tee -a "$OUT/log.txt"; }
step "$BIN" sweep --kernels lj-v1,v1-x2,v2-native,v2-cas --atoms 2^12..2^20:2 --workgroup 128 \
  --shader-checks unchecked --scene gas --budget-s 0.25 --out "$OUT/h100-lj.json"
step "$BIN" sweep --kernels collision-v3,collision-grid,auto --atoms 2^12..2^22:2 --workgroup 256 \
  --shader-checks unchecked --budget-s 0.25 --out "$OUT/h100-grid-gas.json"
step "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^12..2^20:2 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.25 --out "$OUT/h100-grid-liquid.json"
step "$BIN" run lj-liquid:n=1048576 --steps 200 --kernels auto --json "$OUT/h100-run-liquid-1m.json"
step "$BIN" run gas:n=4194304 --steps 200 --kernels auto --json "$OUT/h100-run-gas-4m.json"
step "$BIN" sweep --kernels collision-v1,v2,v3 --response none,freeze,elastic-rotation,elastic-projection \
  --atoms 2^14,2^18 --workgroup 256 --shader-checks unchecked --budget-s 0.25 --out "$OUT/h100-response.json"
