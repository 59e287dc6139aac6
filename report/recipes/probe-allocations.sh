#!/usr/bin/env bash
# Probe of the per-point spread (report/archive/probes/README.md): the same kernel at N = 2^24 in one
# process, each point with its own fresh buffers (workgroup sizes 64..512 make them separate
# points), in two processes; border and update-position, the two kernels that spread most.
#   bash report/recipes/probe-allocations.sh BIN OUT
set -u
BIN=${1:?usage: probe-allocations.sh BIN OUT}
OUT=${2:?usage: probe-allocations.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/probe-allocations}
mkdir -p "$W"
for r in 1 2; do
  step 90 "$BIN" sweep --kernels border,update-position --atoms 2^24 --workgroup 64,128,192,256,320,384,448,512 \
    --scene gas --budget-s 0.1 --out "$W/$DEV-allocations-process-$r.json"
done
tar -czf "$OUT/$DEV-probe-allocations.tar.gz" -C "$W" .
