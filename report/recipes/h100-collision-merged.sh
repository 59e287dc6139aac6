#!/usr/bin/env bash
# collision-v3 and v3-x2 with one branch per four tests (the build BIN), against the build
# before it (OLD, one branch per test), in one call, with the CUDA transcriptions of both
# loops timed and profiled (report/profiles.md reads the `$DEV-merged-*` files).
#   bash report/recipes/h100-collision-merged.sh BIN OLD OUT
set -u
BIN=${1:?usage: h100-collision-merged.sh BIN OLD OUT}
OLD=${2:?usage: h100-collision-merged.sh BIN OLD OUT}
OUT=${3:?usage: h100-collision-merged.sh BIN OLD OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-collision-merged}
mkdir -p "$W/profiles" "$W/ncu" "$W/logs" "$W/probes"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-collision-merged-log.txt"; tar -czf "$OUT/$DEV-results-collision-merged.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-collision-merged-nvidia-smi.csv" 2>&1
CHECKS=(--kernels collision-v3,v3-x2 --atoms 2^18,2^20 --workgroup 256 --shader-checks checked,bounds-only,unchecked
  --budget-s 0.25 --max-call-s 1.5)
step 90 "$BIN" sweep "${CHECKS[@]}" --out "$W/$DEV-collision-checks.json"; pack
step 90 "$OLD" sweep "${CHECKS[@]}" --out "$W/probes/$DEV-collision-checks-one-branch-per-test.json"; pack
cp "$W/$DEV-collision-checks.json" "$W/profiles/$DEV-merged-collision-beside-cuda.json"
if nvcc -O3 -arch=sm_90 -lineinfo -o /tmp/transcriptions "$HERE/../profiles/transcriptions.cu" >> "$OUT/log.txt" 2>&1; then
  cuobjdump -sass /tmp/transcriptions > "$W/profiles/$DEV-merged-transcriptions.sass" 2>&1
  for n in 262144 1048576; do for k in collision-v3 collision-v3-merged; do
    timeout 60 /tmp/transcriptions $k $n 7; done; done > "$W/profiles/$DEV-merged-cuda-times.jsonl"
  cat "$W/profiles/$DEV-merged-cuda-times.jsonl" >> "$OUT/log.txt"; pack
  for k in collision-v3 collision-v3-merged; do
    step 60 ncu --clock-control none --launch-skip 3 --launch-count 1 --section SpeedOfLight --section Occupancy \
      --section WarpStateStats --section SchedulerStats --section LaunchStats --section ComputeWorkloadAnalysis \
      --section InstructionStats --section MemoryWorkloadAnalysis --csv \
      --log-file "$W/ncu/$DEV-merged-ncu-cuda-$k.csv" /tmp/transcriptions $k 262144 3
  done
fi
pack
