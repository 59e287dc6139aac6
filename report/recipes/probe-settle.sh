#!/usr/bin/env bash
# After the warm-up's settle rule (sweep and run go on warming until the time per call stops
# improving for 0.3 s; run warms with calib-fma before its steps): the allocation probe's
# sweep again (slow points were measured mid clock ramp), the per-atom sweep in two
# processes, the grid on the gas, and the whole-step runs of the targets (32k and 1M liquid,
# 4M gas), the 32k one also without warm-up; the card's clocks logged every 20 ms.
#   bash report/recipes/probe-settle.sh BIN OUT
set -u
BIN=${1:?usage: probe-settle.sh BIN OUT}
OUT=${2:?usage: probe-settle.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/probe-settle}
mkdir -p "$W/probes" "$W/runs" "$W/repeats" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-settle-log.txt"; tar -czf "$OUT/$DEV-results-settle.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-settle-nvidia-smi.csv" 2>&1
Q=timestamp,pstate,clocks.sm,clocks.mem,power.draw,temperature.gpu,utilization.gpu,memory.used
nvidia-smi --query-gpu=$Q --format=csv -lms 20 > "$W/logs/$DEV-settle-clocks.csv" 2>&1 &
SMI=$!
step 120 "$BIN" sweep --kernels border,update-position --atoms 2^24 --workgroup 64,128,192,256,320,384,448,512 \
  --scene gas --budget-s 0.1 --out "$W/probes/$DEV-allocations-settle.json"; pack
PER_ATOM=(--kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2)
step 90 "$BIN" sweep "${PER_ATOM[@]}" --out "$W/$DEV-per-atom.json"; pack
step 90 "$BIN" sweep "${PER_ATOM[@]}" --out "$W/repeats/$DEV-per-atom-r2.json"; pack
RUN=(--workgroup 128 --shader-checks unchecked --kernels auto)
step 60 "$BIN" run lj-liquid:n=32000 --steps 1000 "${RUN[@]}" --json "$W/runs/$DEV-run-liquid-32k.json"; pack
step 60 "$BIN" run lj-liquid:n=32000 --steps 1000 "${RUN[@]}" --warmup-s 0 --warmup-settle-s 0 \
  --json "$W/probes/$DEV-run-liquid-32k-no-warmup.json"; pack
step 90 "$BIN" run lj-liquid:n=1048576 --steps 1000 "${RUN[@]}" --json "$W/runs/$DEV-run-liquid-1m.json"; pack
step 90 "$BIN" run gas:n=4194304 --steps 200 "${RUN[@]}" --json "$W/runs/$DEV-run-gas-4m.json"; pack
step 120 "$BIN" sweep --kernels collision-v3,collision-grid,auto --atoms 2^12,2^16,2^22 --workgroup 256 \
  --shader-checks unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/$DEV-grid-gas.json"; pack
step 120 "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^12,2^16,2^20 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/$DEV-grid-liquid.json"; pack
kill $SMI
pack
