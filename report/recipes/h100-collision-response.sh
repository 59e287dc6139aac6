#!/usr/bin/env bash
# The second H100 run: detection again with the calibration that grows to 1 ms per call (the
# first H100 collision sweep's ceiling was too low), the cost of each collision response next
# to detection alone (issue 4), and the per-atom kernels (issue 2's thread shapes):
#   bash report/recipes/h100-collision-response.sh BIN OUT
# Same conventions as h100-lj-grid.sh (helpers in common.sh): per-step limits, JSON rewritten
# after every point.
set -u
BIN=${1:?usage: h100-collision-response.sh BIN OUT}
OUT=${2:?usage: h100-collision-response.sh BIN OUT}
. "$(dirname "$0")/common.sh"
if [ "${SMOKE:-0}" = 1 ]; then
  DET=2^8..2^10:2 RESP=2^9 ATOM=2^12,2^14
else
  DET=2^10..2^20:2 RESP=2^14,2^18 ATOM=2^16..2^24:4
fi
FAST=(--budget-s 0.25 --max-call-s 1.5)

# The tiled kernels first (the targets), then v1 and v2, each under its own limit.
step 120 "$BIN" sweep --kernels collision-v3,v3-x2 --atoms "$DET" --workgroup 64,256 \
  --shader-checks checked,unchecked "${FAST[@]}" --out "$OUT/$DEV-collision-tiles.json"
step 90 "$BIN" sweep --kernels collision-v1,v2 --atoms "$DET" --workgroup 64,256 \
  --shader-checks checked,unchecked "${FAST[@]}" --out "$OUT/$DEV-collision-rows.json"
step 150 "$BIN" sweep --kernels collision-v3,collision-grid --response none,freeze,elastic-rotation,elastic-projection \
  --atoms "$RESP" --workgroup 256 --shader-checks unchecked "${FAST[@]}" --out "$OUT/$DEV-response.json"
step 150 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms "$ATOM" --workgroup 64,256 --scene gas --budget-s 0.2 --out "$OUT/$DEV-per-atom.json"
ls -la "$OUT"
