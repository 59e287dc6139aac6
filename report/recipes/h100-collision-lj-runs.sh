#!/usr/bin/env bash
# One call for what issue 14 still lacked on the H100, most important first: the assignment's
# detection sweep (v1, v2, v3 over N, both check modes) at the current build; the 4M gas run
# beside OLD's; the counters behind lj-v2's loss (h100-lj-profiles.sh); then the whole-step
# runs of refresh.sh's part 1, with OLD's beside them (PARTS=runs). Each part packs its own
# tarball into OUT.
#   bash report/recipes/h100-collision-lj-runs.sh BIN OUT OLD
set -u
BIN=${1:?usage: h100-collision-lj-runs.sh BIN OUT OLD}
OUT=${2:?usage: h100-collision-lj-runs.sh BIN OUT OLD}
OLD=${3:?usage: h100-collision-lj-runs.sh BIN OUT OLD}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=/tmp/collision-sweep
mkdir -p "$W/logs"
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-collision-nvidia-smi.csv" 2>&1
step 240 "$BIN" sweep --kernels collision-v1,v2,v3 --atoms 2^10..2^20 --workgroup 64,256 \
  --shader-checks checked,unchecked --budget-s 0.25 --max-call-s 1.5 --out "$W/$DEV-collision.json"
cp "$OUT/log.txt" "$W/logs/$DEV-collision-log.txt"
tar -czf "$OUT/$DEV-results-collision.tar.gz" -C "$W" .
# The 4M gas's whole step at both workgroups, and OLD's beside it: what NO_PAIR_LIST and the
# unallocated contact lists gain on the card (refresh.sh's part 1 runs them again, later).
mkdir -p "$W/runs" "$W/probes"
GAS=(run gas:n=4194304 --steps 200 --kernels auto --shader-checks unchecked)
step 60 "$BIN" "${GAS[@]}" --workgroup 256 --json "$W/runs/$DEV-run-gas-4m.json"
step 60 "$BIN" "${GAS[@]}" --workgroup 128 --json "$W/runs/$DEV-run-gas-4m-wg128.json"
step 60 "$OLD" "${GAS[@]}" --workgroup 256 --json "$W/probes/$DEV-run-gas-4m-old.json"
cp "$OUT/log.txt" "$W/logs/$DEV-collision-log.txt"
tar -czf "$OUT/$DEV-results-collision.tar.gz" -C "$W" .
WORK=/tmp/lj-profiles bash "$HERE/h100-lj-profiles.sh" "$BIN" "$OUT"
WORK=/tmp/refresh PARTS=runs bash "$HERE/refresh.sh" "$BIN" "$OUT" "$OLD"
