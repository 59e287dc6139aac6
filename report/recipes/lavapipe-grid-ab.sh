#!/usr/bin/env bash
# Two builds' grid kernels on lavapipe in interleaved rounds (A B, B A, ...), for
# `atoms-bench compare`: lj-cell on the liquid and collision-grid on the gas.
#   bash report/recipes/lavapipe-grid-ab.sh OLD NEW OUT [ROUNDS]
set -u
A=${1:?usage: lavapipe-grid-ab.sh OLD NEW OUT [ROUNDS]}
B=${2:?usage: lavapipe-grid-ab.sh OLD NEW OUT [ROUNDS]}
OUT=${3:?usage: lavapipe-grid-ab.sh OLD NEW OUT [ROUNDS]}
ROUNDS=${4:-6}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
mkdir -p "$OUT"
for r in $(seq 1 "$ROUNDS"); do
  order="A B"
  [ $((r % 2)) = 0 ] && order="B A"
  for side in $order; do
    bin=$A
    [ "$side" = B ] && bin=$B
    "$bin" sweep --kernels lj-cell --scene lj-liquid --atoms 4000,13500 --workgroup 64 --budget-s 0.5 \
      --target-noise 0.01 --seed 1 --out "$OUT/lavapipe-ab-lj-$side-r$r.json" > /dev/null 2>&1
    "$bin" sweep --kernels collision-grid --atoms 2^14,2^16 --workgroup 64 --budget-s 0.5 \
      --target-noise 0.01 --seed 1 --out "$OUT/lavapipe-ab-gas-$side-r$r.json" > /dev/null 2>&1
  done
done
for s in lj gas; do
  list() { ls "$OUT"/lavapipe-ab-$s-$1-r*.json | sort -V | paste -sd, -; }
  "$B" compare "$(list A)" "$(list B)"
done
