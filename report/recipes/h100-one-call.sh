#!/usr/bin/env bash
# Every target of issue 14 in one device call, most important first, for a session that may
# get only one machine (the step limits add up to about ten minutes; a call given less keeps
# the steps that finished):
#   bash report/recipes/h100-one-call.sh BIN OUT [NEW]
# NEW, where given, is a later build whose shader-check experiment (checked, bounds-only,
# unchecked) runs beside BIN's own collision-tiles step, in the same call. From b77b43f on,
# NEW's collision-v3 tests four atoms per loop iteration, so the two steps also time that
# kernel against BIN's one-test loop on the same card in one call.
# The documents are written to a work folder and packed into OUT/DEV-results.tar.gz after
# every step (a device call returns at most 8 files), so a call cut short keeps what it had.
set -u
BIN=${1:?usage: h100-one-call.sh BIN OUT [NEW]}
OUT=${2:?usage: h100-one-call.sh BIN OUT [NEW]}
NEW=${3:-}
HERE=$(dirname "$0")
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-work}
mkdir -p "$W/runs" "$W/peers"
pack() { tar -czf "$OUT/$DEV-results.tar.gz" -C "$W" . ; cp "$OUT/log.txt" "$W/log.txt"; }
FAST=(--shader-checks unchecked --budget-s 0.25 --max-call-s 1.5)
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,power.limit --format=csv > "$W/nvidia-smi.csv" 2>&1

step 75 "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^12,2^16,2^20 --workgroup 128 \
  "${FAST[@]}" --out "$W/$DEV-grid-liquid.json"; pack
step 80 "$BIN" sweep --kernels lj-v1,v1-x2,v2-native,v2-cas --scene gas --atoms 2^16,2^18 --workgroup 128 \
  "${FAST[@]}" --out "$W/$DEV-lj.json"; pack
# The CUDA peer of lj-v1, right after the sweep it is set against (issue 14, step 3).
PEER_BESIDE=$DEV-lj.json PYTHONUNBUFFERED=1 step 45 python3 "$HERE/../peers/cupy_lj_allpairs.py" "$W/peers/$DEV-peers-cupy.json" 2^16 2^18; pack
step 25 "$BIN" run lj-liquid:n=1048576 --steps 1000 --kernels auto --workgroup 128 --shader-checks unchecked \
  --json "$W/runs/$DEV-run-liquid-1m.json"; pack
step 20 "$BIN" run lj-liquid:n=32000 --steps 1000 --kernels auto --workgroup 128 --shader-checks unchecked \
  --json "$W/runs/$DEV-run-liquid-32k.json"; pack
step 25 "$BIN" run lj-liquid:n=1048576 --steps 1000 --lj-kernel lj-verlet --workgroup 128 --shader-checks unchecked \
  --json "$W/runs/$DEV-run-liquid-1m-verlet.json"; pack
step 70 "$BIN" sweep --kernels collision-v3,collision-grid,auto --atoms 2^12,2^16,2^22,2^24 --workgroup 256 \
  "${FAST[@]}" --out "$W/$DEV-grid-gas.json"; pack
step 25 "$BIN" run gas:n=4194304 --steps 200 --kernels auto --workgroup 128 --shader-checks unchecked \
  --json "$W/runs/$DEV-run-gas-4m.json"; pack
step 75 "$BIN" sweep --kernels collision-v3,v3-x2 --atoms 2^14,2^18,2^20 --workgroup 64,256 \
  --shader-checks checked,unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/$DEV-collision-tiles.json"; pack
# Which of naga's checks costs what: bounds checks alone against both and neither (NEW only).
if [ -n "$NEW" ]; then
  step 40 "$NEW" sweep --kernels collision-v3,v3-x2 --atoms 2^18,2^20 --workgroup 256 \
    --shader-checks checked,bounds-only,unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/$DEV-collision-checks.json"; pack
fi
# The v3/v1 ablation (tiles without v3's launch, v3's launch without tiles) and v1's rows reversed (issue 13).
step 40 "$BIN" sweep --kernels collision-v1,v1-reversed,v1-tiled,v3,v3-untiled --atoms 2^14,2^18 --workgroup 256 \
  "${FAST[@]}" --out "$W/$DEV-collision-ablation.json"; pack
# Where an elastic step's time goes: detection, recording, contact-select rounds, response.
step 35 "$BIN" sweep --kernels collision-v3 --response none,freeze,elastic-rotation --atoms 2^16,2^18 --workgroup 256 \
  "${FAST[@]}" --out "$W/$DEV-response.json"; pack
step 40 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2 --out "$W/$DEV-per-atom.json"; pack
ls -la "$W" "$W/runs" | tee -a "$OUT/log.txt"
pack
