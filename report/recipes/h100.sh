#!/usr/bin/env bash
# The sweeps, studies and frames behind the report's H100 data, as run through the device tool:
#   bash report/recipes/h100.sh BIN OUT
# BIN is a release build of atoms-bench, OUT a folder for the documents. Each step's console
# output goes to OUT/log.txt as well; a failing step does not stop the others.
set -u
BIN=${1:?usage: h100.sh BIN OUT}
OUT=${2:?usage: h100.sh BIN OUT}
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
log() { echo "== $(date -u +%H:%M:%S) $*" | tee -a "$OUT/log.txt"; }
step() { log "$*"; "$@" 2>&1 | tail -n 12 | tee -a "$OUT/log.txt"; }

step "$BIN" list
# Detection: every variant, two workgroup sizes, both shader-check modes, up to 2^20 atoms.
step "$BIN" sweep --kernels collision-v1,v2,v3 --atoms 2^10..2^20 --workgroup 64,256 \
  --shader-checks checked,unchecked --budget-s 0.3 --out "$OUT/h100-collision.json"
# Lennard-Jones, all pairs without a cutoff (the performance target), every variant.
step "$BIN" sweep --kernels lj-v1,v1-x2,v2-native,v2-cas --atoms 2^10..2^20 --workgroup 64,256 \
  --shader-checks unchecked --scene gas --budget-s 0.3 --out "$OUT/h100-lj.json"
# The grid against all pairs on the gas (collisions) and on the benchmark liquid (LJ, rc 2.5).
step "$BIN" sweep --kernels collision-grid,auto --atoms 2^10..2^22:2 --workgroup 64,256 \
  --shader-checks unchecked --budget-s 0.3 --out "$OUT/h100-grid-gas.json"
step "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms 2^12..2^20:2 --workgroup 128 \
  --shader-checks unchecked --budget-s 0.3 --out "$OUT/h100-grid-liquid.json"
# Detection with each response timed together (the cost of elastic against freeze).
step "$BIN" sweep --kernels collision-v1,v2,v3 --response none,freeze,elastic-rotation,elastic-projection \
  --atoms 2^12..2^20:4 --workgroup 256 --shader-checks unchecked --budget-s 0.3 --out "$OUT/h100-response.json"
# Per-atom kernels: memory bound.
step "$BIN" sweep --kernels update-position,border,gravity,move-vertices,freeze,lj-kick,drift \
  --atoms 2^12..2^22:2 --workgroup 256 --scene gas --budget-s 0.2 --out "$OUT/h100-per-atom.json"
# Whole velocity Verlet steps of the liquid through the cell lists (wall clock over 200 steps).
step "$BIN" run lj-liquid:n=1048576 --steps 200 --kernels auto --json "$OUT/h100-run-liquid-1m.json"
step "$BIN" run gas:n=4194304 --steps 200 --kernels auto --json "$OUT/h100-run-gas-4m.json"
# Studies.
step "$BIN" study all --out "$OUT"
step "$BIN" study lj-stability --atoms 32000 --out "$OUT/study-lj-stability.json"
step "$BIN" study lj-attraction --out "$OUT/study-lj-attraction.json"
# Frames: a million atoms in point mode, and the assignment's scenes.
step "$BIN" render gas:n=1048576 --steps 0 --width 1280 --height 960 --out "$OUT/h100-gas-1m-points.png"
step "$BIN" render plan --steps 300 --width 480 --height 360 --out "$OUT/h100-plan-step300.png"
