#!/usr/bin/env bash
# The sweeps and studies behind the report's H100 data, as run through the device tool:
#   bash report/recipes/h100.sh BIN OUT
# BIN is a release build of atoms-bench, OUT a folder for the JSON documents. Each step's
# console output goes to OUT/log.txt as well; a failing step does not stop the others.
set -u
BIN=${1:?usage: h100.sh BIN OUT}
OUT=${2:?usage: h100.sh BIN OUT}
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
log() { echo "== $(date -u +%H:%M:%S) $*" | tee -a "$OUT/log.txt"; }
step() { log "$*"; "$@" 2>&1 | tail -n 25 | tee -a "$OUT/log.txt"; }

step "$BIN" list
# Detection: every variant, workgroup and shader-check mode, up to 2^20 atoms.
step "$BIN" sweep --kernels collision-v1,v2,v3 --atoms 2^10..2^20 --workgroup 64,128,256 \
  --shader-checks checked,unchecked --budget-s 0.4 --out "$OUT/h100-collision.json"
# Detection with each response timed together (the cost of elastic against freeze).
step "$BIN" sweep --kernels collision-v1,v2,v3 --response none,freeze,elastic-rotation,elastic-projection \
  --atoms 2^12..2^20:2 --workgroup 256 --shader-checks unchecked --budget-s 0.4 --out "$OUT/h100-response.json"
# Per-atom kernels: memory bound, up to 2^24 atoms.
step "$BIN" sweep --kernels update-position,border,gravity,move-vertices,eating,freeze,lj-kick,drift \
  --atoms 2^12..2^24:2 --workgroup 64,256 --scene gas --budget-s 0.3 --out "$OUT/h100-per-atom.json"
# Lennard-Jones, all pairs without a cutoff (the performance target), every variant.
step "$BIN" sweep --kernels lj-v1,v1-x2,v2-native,v2-cas --atoms 2^10..2^20 --workgroup 64,256 \
  --shader-checks unchecked --scene gas --budget-s 0.4 --out "$OUT/h100-lj.json"
step "$BIN" sweep --kernels lj-v1,v1-x2 --atoms 2^12..2^18:2 --workgroup 128 --shader-checks checked \
  --scene gas --budget-s 0.4 --out "$OUT/h100-lj-checked.json"
