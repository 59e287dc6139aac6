#!/usr/bin/env bash
# The placement probe (benches/placement.rs: K states of one scene side by side, one kernel
# timed on each in turn, round after round, then K fresh ones) for border and update-position
# at 2^24; then, with the sampling loop's ramped batches, the collision shader-check sweep, the
# per-atom sweep and the 32k liquid (kernels and whole steps); the card's clocks logged every
# 20 ms throughout.
#   bash report/recipes/probe-placement.sh BIN PLACEMENT OUT
set -u
BIN=${1:?usage: probe-placement.sh BIN PLACEMENT OUT}
PLACEMENT=${2:?usage: probe-placement.sh BIN PLACEMENT OUT}
OUT=${3:?usage: probe-placement.sh BIN PLACEMENT OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/probe-placement}
mkdir -p "$W/probes" "$W/runs" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-placement-log.txt"; tar -czf "$OUT/$DEV-results-placement.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-placement-nvidia-smi.csv" 2>&1
Q=timestamp,pstate,clocks.sm,clocks.mem,power.draw,temperature.gpu,utilization.gpu,memory.used
nvidia-smi --help-query-gpu | grep -q clocks_event_reasons.active && Q=$Q,clocks_event_reasons.active
nvidia-smi --query-gpu=$Q --format=csv -lms 20 > "$W/logs/$DEV-placement-clocks.csv" 2>&1 &
SMI=$!
for k in border update-position; do
  log "placement $k"
  ATOMS_PLACEMENT_KERNEL=$k timeout 120 "$PLACEMENT" > "$W/probes/$DEV-placement-$k.jsonl" 2>> "$OUT/log.txt"
  log "exit $?"; tail -n 3 "$W/probes/$DEV-placement-$k.jsonl" >> "$OUT/log.txt"; pack
done
step 90 "$BIN" sweep --kernels collision-v3,v3-x2 --atoms 2^18,2^20 --workgroup 256 \
  --shader-checks checked,bounds-only,unchecked --budget-s 0.25 --max-call-s 1.5 \
  --out "$W/$DEV-collision-checks.json"; pack
step 60 "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2 --out "$W/$DEV-per-atom.json"; pack
step 60 "$BIN" sweep --kernels lj-cell --scene lj-liquid --atoms 32000 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.2 --out "$W/probes/$DEV-liquid-32k-lj-cell.json"; pack
step 60 "$BIN" run lj-liquid:n=32000 --steps 1000 --kernels auto --workgroup 128 --shader-checks unchecked \
  --json "$W/runs/$DEV-run-liquid-32k.json"; pack
kill $SMI
pack
