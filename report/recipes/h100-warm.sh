#!/usr/bin/env bash
# The H100 sweeps whose calls are short enough that the GPU's idle clock showed in them, again
# with a build that warms the clock up before each point (--warmup-s, 0.2 s on a GPU from
# 1d9f36c on): the grid against all pairs on the liquid and the gas (2^24 left out: its CPU
# check alone takes 96 s), and the per-atom kernels. The 0fd0388 documents of the same names
# were measured without it (see the commit that replaced them).
#   bash report/recipes/h100-warm.sh BIN OUT
set -u
BIN=${1:?usage: h100-warm.sh BIN OUT}
OUT=${2:?usage: h100-warm.sh BIN OUT}
HERE=$(dirname "$0")
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-warm}
mkdir -p "$W"
pack() { cp "$OUT/log.txt" "$W/log.txt"; tar -czf "$OUT/$DEV-results-warm.tar.gz" -C "$W" . ; }
FAST=(--shader-checks unchecked --budget-s 0.25 --max-call-s 1.5)
step 75 "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^12,2^16,2^20 --workgroup 128 \
  "${FAST[@]}" --out "$W/$DEV-grid-liquid.json"; pack
step 50 "$BIN" sweep --kernels collision-v3,collision-grid,auto --atoms 2^12,2^16,2^22 --workgroup 256 \
  "${FAST[@]}" --out "$W/$DEV-grid-gas.json"; pack
step 45 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2 --out "$W/$DEV-per-atom.json"; pack
step 35 "$BIN" sweep --kernels collision-v3 --response none,freeze,elastic-rotation --atoms 2^16,2^18 --workgroup 256 \
  "${FAST[@]}" --out "$W/$DEV-response.json"; pack
