#!/usr/bin/env bash
# Counters behind the H100 misses of issue 14. ncu cannot see a Vulkan dispatch, so each missed
# kernel is profiled as its CUDA transcription (report/profiles/transcriptions.cu), timed here
# with CUDA events beside its WGSL original timed by `atoms-bench sweep` in the same call; the
# counters stand for the WGSL kernel only where the two times agree. The SASS of the
# transcriptions is kept, and Nsight Systems, where installed, traces the 32k whole-step run.
#   bash report/recipes/h100-profiles.sh BIN OUT
set -u
BIN=${1:?usage: h100-profiles.sh BIN OUT}
OUT=${2:?usage: h100-profiles.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/h100-profiles}
mkdir -p "$W/ncu" "$W/profiles" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-profiles-log.txt"; tar -czf "$OUT/$DEV-results-profiles.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-profiles-nvidia-smi.csv" 2>&1
T=/tmp/transcriptions
step 120 nvcc -O3 -arch=sm_90 -lineinfo -o "$T" "$HERE/../profiles/transcriptions.cu"
cuobjdump -sass "$T" > "$W/profiles/$DEV-transcriptions.sass" 2>&1
nvcc --version > "$W/profiles/$DEV-nvcc-version.txt" 2>&1
ncu --version >> "$W/profiles/$DEV-nvcc-version.txt" 2>&1
pack
PER_ATOM="calib-copy gravity gravity-x4 update-position update-position-atom update-position-atom-loads-first border"
TILES="collision-v3 collision-v3-unrolled"
# 1. Times, CUDA events, 50 calls each after a 0.2 s warm-up (calib-copy at the sweep's 4 Mi vec4).
: > "$W/profiles/$DEV-cuda-times.jsonl"
for k in $PER_ATOM; do
  n=16777216; [ "$k" = calib-copy ] && n=4194304
  timeout 30 "$T" "$k" $n 50 >> "$W/profiles/$DEV-cuda-times.jsonl" 2>> "$OUT/log.txt"
done
for n in 262144 1048576; do
  for k in $TILES; do timeout 60 "$T" "$k" $n 7 >> "$W/profiles/$DEV-cuda-times.jsonl" 2>> "$OUT/log.txt"; done
done
cat "$W/profiles/$DEV-cuda-times.jsonl" | tee -a "$OUT/log.txt"; pack
# 2. The WGSL originals, same call.
step 60 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity --atoms 2^24 --workgroup 256 \
  --scene gas --budget-s 0.2 --out "$W/profiles/$DEV-per-atom-beside-cuda.json"; pack
step 60 "$BIN" sweep --kernels collision-v3 --atoms 2^18,2^20 --workgroup 256 --shader-checks unchecked \
  --budget-s 0.25 --max-call-s 1.5 --out "$W/profiles/$DEV-collision-v3-beside-cuda.json"; pack
# 3. Counters: one profiled launch of each (the 4th, after the 3 warm-up calls), clocks left
#    to the driver as in the timed runs (ncu locks them to base by default).
SECTIONS=(--section SpeedOfLight --section MemoryWorkloadAnalysis --section Occupancy --section WarpStateStats
  --section SchedulerStats --section LaunchStats --section ComputeWorkloadAnalysis --section InstructionStats)
for k in $PER_ATOM $TILES; do
  n=16777216; [ "$k" = calib-copy ] && n=4194304
  case "$k" in collision-v3*) n=262144 ;; esac
  step 60 ncu --clock-control none --launch-skip 3 --launch-count 1 "${SECTIONS[@]}" --csv \
    --log-file "$W/ncu/$DEV-ncu-cuda-$k.csv" "$T" "$k" $n 3
done
pack
# 4. Nsight Systems on the whole-step liquid at 32,000 atoms (launch gaps), if it is here.
if command -v nsys > /dev/null; then
  nsys --version >> "$W/profiles/$DEV-nvcc-version.txt" 2>&1
  step 90 nsys profile --trace=vulkan --vulkan-gpu-workload=individual --force-overwrite true -o /tmp/run32k \
    "$BIN" run lj-liquid:n=32000 --steps 320 --kernels auto --workgroup 128 --shader-checks unchecked \
    --json "$W/profiles/$DEV-run-liquid-32k-under-nsys.json"
  step 60 nsys stats --format csv --force-export true --output "$W/profiles/$DEV-nsys-run32k" /tmp/run32k.nsys-rep
else
  log "nsys: not installed"
fi
pack
