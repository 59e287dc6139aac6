#!/usr/bin/env bash
# Peers in the same device call as the project's kernels, on the same card, so that the report
# gives ratios rather than absolute times from different runs (issue 14, step 3):
#   bash report/recipes/h100-peers.sh BIN OUT
# 1. atoms-bench lj-v1 and lj-v1-x2 (no cutoff, unchecked) at N = 2^16 and 2^18;
# 2. the CuPy all-pairs peer (report/peers/cupy_lj_allpairs.py) at the same N, default and fast math;
# 3. one Nsight Compute pass over lj-v1-x2 at N = 2^18, if ncu can read a Vulkan compute dispatch.
set -u
BIN=${1:?usage: h100-peers.sh BIN OUT}
OUT=${2:?usage: h100-peers.sh BIN OUT}
. "$(dirname "$0")/common.sh"
step 120 "$BIN" sweep --kernels lj-v1,lj-v1-x2 --scene gas --atoms 2^16,2^18 --workgroup 128,256 \
  --shader-checks unchecked --budget-s 0.5 --max-call-s 2 --out "$OUT/$DEV-peers-atoms-bench.json"
PYTHONUNBUFFERED=1 step 120 python3 "$(dirname "$0")/../peers/cupy_lj_allpairs.py" \
  "$OUT/$DEV-peers-cupy.json" 2^16 2^18
step 150 ncu --target-processes all --kernel-name regex:main --launch-skip 3 --launch-count 1 \
  --section SpeedOfLight --section Occupancy --section ComputeWorkloadAnalysis --section MemoryWorkloadAnalysis \
  --csv --log-file "$OUT/$DEV-ncu-lj-v1-x2.csv" \
  "$BIN" sweep --kernels lj-v1-x2 --scene gas --atoms 2^18 --workgroup 128 --shader-checks unchecked \
  --warmup 1 --min-samples 1 --max-samples 2 --budget-s 0.1 --out /tmp/ncu-sweep.json
ls -la "$OUT"
