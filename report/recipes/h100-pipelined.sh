#!/usr/bin/env bash
# After the sampling loop keeps two batches in flight (the GPU runs one while the host reads
# the stamps of the other; the first batch sized from the warm-up), and after
# update-position-atom issues its loads first: the per-atom sweep in two processes and the
# collision shader-check sweep, with the commands of h100-per-atom-fix.sh and
# h100-collision-merged.sh.
#   bash report/recipes/h100-pipelined.sh BIN OUT
set -u
BIN=${1:?usage: h100-pipelined.sh BIN OUT}
OUT=${2:?usage: h100-pipelined.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-pipelined}
mkdir -p "$W/repeats" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-pipelined-log.txt"; tar -czf "$OUT/$DEV-results-pipelined.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-pipelined-nvidia-smi.csv" 2>&1
PER_ATOM=(--kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2)
step 60 "$BIN" sweep "${PER_ATOM[@]}" --out "$W/$DEV-per-atom.json"; pack
step 60 "$BIN" sweep "${PER_ATOM[@]}" --out "$W/repeats/$DEV-per-atom-r2.json"; pack
step 90 "$BIN" sweep --kernels collision-v3,v3-x2 --atoms 2^18,2^20 --workgroup 256 \
  --shader-checks checked,bounds-only,unchecked --budget-s 0.25 --max-call-s 1.5 \
  --out "$W/$DEV-collision-checks.json"; pack
