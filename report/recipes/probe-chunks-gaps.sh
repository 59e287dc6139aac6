#!/usr/bin/env bash
# collision-v3 and v3-x2 with the staged tile in chunks (one index clamp and one loop counter
# per chunk), beside the build before them (OLD, a flat tile), in one call; the per-atom
# sweep and the kernels of a 32k liquid step with the new gap and host-time columns; the
# allocation probe again; all with the card's clocks logged every 20 ms beside timestamped
# sweep output, to see whether the slow group of the per-point spread is a clock state.
#   bash report/recipes/probe-chunks-gaps.sh BIN OLD OUT
set -u
BIN=${1:?usage: probe-chunks-gaps.sh BIN OLD OUT}
OLD=${2:?usage: probe-chunks-gaps.sh BIN OLD OUT}
OUT=${3:?usage: probe-chunks-gaps.sh BIN OLD OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/probe-chunks-gaps}
mkdir -p "$W/probes" "$W/runs" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-chunks-gaps-log.txt"; tar -czf "$OUT/$DEV-results-chunks-gaps.tar.gz" -C "$W" . ; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-chunks-gaps-nvidia-smi.csv" 2>&1
Q=timestamp,pstate,clocks.sm,clocks.mem,power.draw,temperature.gpu,utilization.gpu,memory.used
nvidia-smi --help-query-gpu | grep -q clocks_event_reasons.active && Q=$Q,clocks_event_reasons.active
nvidia-smi --query-gpu=$Q --format=csv -lms 20 > "$W/logs/$DEV-clocks.csv" 2>&1 &
SMI=$!
# Every output line of a sweep with the host's UTC time, to line up with the clock log.
stamped() { local name=$1; shift; log "$*"; timeout 120 "$@" 2>&1 | while IFS= read -r l; do
  printf '%s %s\n' "$(date -u +%H:%M:%S.%3N)" "$l"; done > "$W/logs/$DEV-$name-stamped.txt"
  tail -n 4 "$W/logs/$DEV-$name-stamped.txt" >> "$OUT/log.txt"; log "exit ${PIPESTATUS[0]}"; }
CHECKS=(--kernels collision-v3,v3-x2 --atoms 2^18,2^20 --workgroup 256 --shader-checks checked,bounds-only,unchecked
  --budget-s 0.25 --max-call-s 1.5)
stamped checks "$BIN" sweep "${CHECKS[@]}" --out "$W/$DEV-collision-checks.json"; pack
stamped checks-flat "$OLD" sweep "${CHECKS[@]}" --out "$W/probes/$DEV-collision-checks-flat-tile.json"; pack
stamped per-atom "$BIN" sweep --kernels update-position,update-position-atom,border,gravity,freeze,drift,lj-kick \
  --atoms 2^20,2^24 --workgroup 256 --scene gas --budget-s 0.2 --out "$W/$DEV-per-atom.json"; pack
stamped liquid-32k "$BIN" sweep --kernels lj-kick,drift,lj-cell --scene lj-liquid --atoms 32000 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.2 --out "$W/probes/$DEV-liquid-32k-kernels.json"; pack
step 60 "$BIN" run lj-liquid:n=32000 --steps 1000 --kernels auto --workgroup 128 --shader-checks unchecked \
  --json "$W/runs/$DEV-run-liquid-32k.json"; pack
stamped allocations "$BIN" sweep --kernels border,update-position --atoms 2^24 \
  --workgroup 64,128,192,256,320,384,448,512 --scene gas --budget-s 0.1 --out "$W/probes/$DEV-allocations-clocks.json"
kill $SMI
pack
