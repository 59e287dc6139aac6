#!/usr/bin/env bash
# Counters behind lj-v2's loss to lj-v1 (issue 14: "faster than lj-v1, or prove why not with
# counters"). ncu cannot see a Vulkan dispatch, so lj-v1 and lj-v2-native are profiled as their
# CUDA transcriptions (report/profiles/transcriptions.cu), timed with CUDA events beside the WGSL
# originals timed by `atoms-bench sweep` in the same call: the counters stand for the WGSL
# kernels only where the times agree. Two variants split lj-v2's cost: lj-v2-shared-add (the
# slot sums with CUDA's f32 atomicAdd on shared memory, which WGSL lacks) and lj-v2-no-j-sums
# (no slot sums: the cost of everything else).
#   bash report/recipes/h100-lj-profiles.sh BIN OUT
set -u
BIN=${1:?usage: h100-lj-profiles.sh BIN OUT}
OUT=${2:?usage: h100-lj-profiles.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-lj-profiles}
mkdir -p "$W/ncu" "$W/profiles" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-lj-profiles-log.txt"; tar -czf "$OUT/$DEV-results-lj-profiles.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-lj-profiles-nvidia-smi.csv" 2>&1
T=/tmp/transcriptions
step 120 nvcc -O3 -arch=sm_90 -lineinfo -o "$T" "$HERE/../profiles/transcriptions.cu"
cuobjdump -sass "$T" > "$W/profiles/$DEV-lj-transcriptions.sass" 2>&1
nvcc --version > "$W/profiles/$DEV-nvcc-version.txt" 2>&1
ncu --version >> "$W/profiles/$DEV-nvcc-version.txt" 2>&1
pack
KERNELS="lj-v1 lj-v2-native lj-v2-shared-add lj-v2-no-j-sums"
# 1. Times: CUDA events, after a 0.2 s warm-up, then the WGSL originals at the same N.
: > "$W/profiles/$DEV-lj-cuda-times.jsonl"
for n in 65536 262144; do
  for k in $KERNELS; do
    timeout 60 "$T" "$k" $n 9 >> "$W/profiles/$DEV-lj-cuda-times.jsonl" 2>> "$OUT/log.txt"
  done
done
cat "$W/profiles/$DEV-lj-cuda-times.jsonl" | tee -a "$OUT/log.txt"; pack
step 120 "$BIN" sweep --kernels lj-v1,lj-v2-native --scene gas --atoms 2^16,2^18 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/profiles/$DEV-lj-beside-cuda.json"; pack
# 2. Counters of one launch of each (the 4th, after the 3 warm-up calls) at 2^16, clocks left
#    to the driver as in the timed runs.
SECTIONS=(--section SpeedOfLight --section MemoryWorkloadAnalysis --section Occupancy --section WarpStateStats
  --section SchedulerStats --section LaunchStats --section ComputeWorkloadAnalysis --section InstructionStats)
# The raw page of a second launch holds every metric that the warp-state, instruction and
# memory-table sections collect: the stall reasons, the executed opcodes, shared-memory atomics.
RAW=(--section WarpStateStats --section InstructionStats --section MemoryWorkloadAnalysis_Tables --page raw)
for k in $KERNELS; do
  step 90 ncu --clock-control none --launch-skip 3 --launch-count 1 --kernel-name regex:lj_v "${SECTIONS[@]}" \
    --csv --log-file "$W/ncu/$DEV-lj-ncu-cuda-$k.csv" "$T" "$k" 65536 3
  step 90 ncu --clock-control none --launch-skip 3 --launch-count 1 --kernel-name regex:lj_v "${RAW[@]}" \
    --csv --log-file "$W/ncu/$DEV-lj-ncu-raw-$k.csv" "$T" "$k" 65536 3
  pack
done
pack
