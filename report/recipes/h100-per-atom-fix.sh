#!/usr/bin/env bash
# The per-atom kernels after gravity moved to four atoms a thread (and border's byte count to
# the 24 bytes it reads), with the sweep of h100-warm.sh, and gravity on the gas with and
# without a field (with g = 0 the one-atom-a-thread kernel ran 3x slower at N = 2^24 and
# WG 64 or 256 on an H200; the probe is report/recipes/probe-gravity.sh). The CUDA
# transcriptions of gravity run in the same call for the ratio.
#   bash report/recipes/h100-per-atom-fix.sh BIN OUT
set -u
BIN=${1:?usage: h100-per-atom-fix.sh BIN OUT}
OUT=${2:?usage: h100-per-atom-fix.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-per-atom-fix}
mkdir -p "$W/profiles" "$W/logs" "$W/repeats"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-per-atom-fix-log.txt"; tar -czf "$OUT/$DEV-results-per-atom-fix.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-per-atom-fix-nvidia-smi.csv" 2>&1
step 45 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2 --out "$W/$DEV-per-atom.json"; pack
# Round 2, a new process: points at 2^24 ran 2.7-3x slower in some sweeps than in others on
# the same card and build, with tight samples inside each point.
step 45 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2 --out "$W/repeats/$DEV-per-atom-r2.json"; pack
step 45 "$BIN" sweep --kernels gravity --scene gas --atoms 2^24 --workgroup 64,256,1024 --budget-s 0.15 \
  --out "$W/profiles/$DEV-gravity-x4-field-0.json"; pack
step 45 "$BIN" sweep --kernels gravity --scene gas:gravity=0.005 --atoms 2^24 --workgroup 64,256,1024 --budget-s 0.15 \
  --out "$W/profiles/$DEV-gravity-x4-field-0.005.json"; pack
if nvcc -O3 -arch=sm_90 -o /tmp/transcriptions "$HERE/../profiles/transcriptions.cu" >> "$OUT/log.txt" 2>&1; then
  for k in gravity gravity-x4; do for g in 0 0.005; do
    GRAVITY=$g timeout 30 /tmp/transcriptions $k 16777216 50; done; done > "$W/profiles/$DEV-cuda-gravity.jsonl"
  GRAVITY=0 timeout 30 /tmp/transcriptions calib-copy 4194304 50 >> "$W/profiles/$DEV-cuda-gravity.jsonl"
  cat "$W/profiles/$DEV-cuda-gravity.jsonl" >> "$OUT/log.txt"
fi
pack
