#!/usr/bin/env bash
# lj-cell's search with 3 or 9 threads an atom below 2^18 threads (the build BIN) against the
# build before it (OLD, one thread an atom) in one call: the grid on the liquid and whole-step
# runs of the 32k and 1M liquid; then the per-atom sweep in two processes with the sampling
# batches submitted 16 calls at a time; then the 4M gas grid at 1, 2, 4 and 8 cells per atom.
#   bash report/recipes/probe-split.sh BIN OLD OUT
set -u
BIN=${1:?usage: probe-split.sh BIN OLD OUT}
OLD=${2:?usage: probe-split.sh BIN OLD OUT}
OUT=${3:?usage: probe-split.sh BIN OLD OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/probe-split}
mkdir -p "$W/probes" "$W/runs" "$W/repeats" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-split-log.txt"; tar -czf "$OUT/$DEV-results-split.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-split-nvidia-smi.csv" 2>&1
RUN=(--workgroup 128 --shader-checks unchecked --kernels auto)
step 60 "$BIN" run lj-liquid:n=32000 --steps 1000 "${RUN[@]}" --json "$W/runs/$DEV-run-liquid-32k.json"; pack
step 60 "$OLD" run lj-liquid:n=32000 --steps 1000 "${RUN[@]}" --json "$W/probes/$DEV-run-liquid-32k-one-thread-an-atom.json"; pack
step 120 "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^12,2^15,2^16,2^20 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/$DEV-grid-liquid.json"; pack
step 60 "$OLD" sweep --kernels lj-cell --scene lj-liquid --atoms 2^12,2^15,2^16 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.25 --out "$W/probes/$DEV-lj-cell-one-thread-an-atom.json"; pack
step 90 "$BIN" run lj-liquid:n=1048576 --steps 1000 "${RUN[@]}" --json "$W/runs/$DEV-run-liquid-1m.json"; pack
PER_ATOM=(--kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2)
step 90 "$BIN" sweep "${PER_ATOM[@]}" --out "$W/$DEV-per-atom.json"; pack
step 90 "$BIN" sweep "${PER_ATOM[@]}" --out "$W/repeats/$DEV-per-atom-r2.json"; pack
# The grid's cells per atom on the 4M gas: fewer, wider cells against the default 8.
for c in 1 2 4 8; do
  step 60 "$BIN" sweep --kernels collision-grid --atoms 2^22 --workgroup 256 --shader-checks unchecked \
    --budget-s 0.25 --cells-per-atom $c --out "$W/probes/$DEV-grid-gas-4m-cells-$c.json"; pack
done
