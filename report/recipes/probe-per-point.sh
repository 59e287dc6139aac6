#!/usr/bin/env bash
# Probe of the per-point 2.5-3x slowdowns of large per-atom points (report/archive/probes/README.md):
# is the card busy with other work while this session is idle, and how do separate processes
# of the same sweep spread?
#   bash report/recipes/probe-per-point.sh BIN OUT
set -u
BIN=${1:?usage: probe-per-point.sh BIN OUT}
OUT=${2:?usage: probe-per-point.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/probe-per-point}
mkdir -p "$W"
Q=timestamp,utilization.gpu,utilization.memory,clocks.sm,clocks.mem,power.draw,memory.used
nvidia-smi --query-gpu=$Q --format=csv -lms 200 > "$W/$DEV-nvidia-smi-during.csv" 2>&1 &
SMI=$!
sleep 3  # idle: this session runs nothing yet
nvidia-smi --query-compute-apps=pid,process_name,used_memory --format=csv > "$W/$DEV-compute-apps-idle.csv" 2>&1
for r in 1 2 3 4; do
  step 30 "$BIN" sweep --kernels gravity,border,update-position --atoms 2^24 --workgroup 256 --scene gas \
    --budget-s 0.1 --out "$W/$DEV-per-atom-process-$r.json"
  sleep 1
done
if nvcc -O3 -arch=sm_90 -o /tmp/transcriptions "$HERE/../profiles/transcriptions.cu" >> "$OUT/log.txt" 2>&1; then
  for r in 1 2 3 4; do
    for k in gravity-x4 border update-position; do timeout 30 /tmp/transcriptions $k 16777216 30; done
  done > "$W/$DEV-cuda-processes.jsonl"
fi
sleep 2
kill $SMI
tar -czf "$OUT/$DEV-probe-per-point.tar.gz" -C "$W" .
