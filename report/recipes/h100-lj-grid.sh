#!/usr/bin/env bash
# The H100 run behind the report's Lennard-Jones and grid data (issues 5 and 7), most important
# first, each step under its own time limit so that one slow step cannot starve the rest:
#   bash report/recipes/h100-lj-grid.sh BIN OUT
# Every sweep writes its JSON after each point, so a step cut off by its limit keeps what it
# measured (`sweep --resume` continues it). SMOKE=1 shrinks every size for a quick local try;
# COMPACT=1 keeps only the targets' sizes and the ends of each crossover.
set -u
BIN=${1:?usage: h100-lj-grid.sh BIN OUT}
OUT=${2:?usage: h100-lj-grid.sh BIN OUT}
. "$(dirname "$0")/common.sh"
if [ "${SMOKE:-0}" = 1 ]; then
  LIQ=2^9..2^11:2 GAS=2^9..2^11:2 LJ=2^8,2^9 RUN_LIQ=2048 RUN_GAS=4096
elif [ "${COMPACT:-0}" = 1 ]; then
  # About four minutes: the targets' sizes and the two ends of each crossover.
  LIQ=2^12,2^14,2^16,2^20 GAS=2^12,2^16,2^22,2^24 LJ=2^16,2^18 RUN_LIQ=1048576 RUN_GAS=4194304
else
  LIQ=2^12..2^22:2 GAS=2^12..2^24:2 LJ=2^12,2^16,2^18,2^19 RUN_LIQ=1048576 RUN_GAS=4194304
fi
FAST=(--shader-checks unchecked --budget-s 0.25 --max-call-s 1.5)

# The benchmark liquid: all pairs against the cell lists, and what auto picks (lj-cell target,
# crossover N).
step ${L1:-100} "$BIN" sweep --kernels lj-v1-x2,lj-cell,auto --scene lj-liquid --atoms "$LIQ" --workgroup 128 \
  "${FAST[@]}" --out "$OUT/$DEV-grid-liquid.json"
# All-pairs LJ without a cutoff, every variant (the 1.5e12 target at N >= 2^18, v2 against v1).
step ${L2:-90} "$BIN" sweep --kernels lj-v1,v1-x2,v2-native,v2-cas --atoms "$LJ" --workgroup 128 \
  "${FAST[@]}" --scene gas --out "$OUT/$DEV-lj.json"
# Whole velocity Verlet steps of the liquid (atom-steps/s): cell lists, then the Verlet list
# (does it pay?).
step 25 "$BIN" run "lj-liquid:n=$RUN_LIQ" --steps 1000 --kernels auto --workgroup 128 \
  --shader-checks unchecked --json "$OUT/$DEV-run-liquid-1m.json"
step 25 "$BIN" run "lj-liquid:n=$RUN_LIQ" --steps 1000 --lj-kernel lj-verlet --workgroup 128 \
  --shader-checks unchecked --json "$OUT/$DEV-run-liquid-1m-verlet.json"
# The gas: tiles against the grid, and auto (collision-grid target, crossover N), then whole
# freeze steps of the gas.
step ${L1:-100} "$BIN" sweep --kernels collision-v3,collision-grid,auto --atoms "$GAS" --workgroup 256 \
  "${FAST[@]}" --out "$OUT/$DEV-grid-gas.json"
step 25 "$BIN" run "gas:n=$RUN_GAS" --steps 200 --kernels auto --workgroup 128 \
  --shader-checks unchecked --json "$OUT/$DEV-run-gas-4m.json"
ls -la "$OUT"
