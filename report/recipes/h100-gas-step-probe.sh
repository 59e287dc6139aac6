#!/usr/bin/env bash
# Why the 4M gas's whole step costs what a random gas does (report/archive/probes/README.md): the
# run's end state is swept as collision-grid in the run's index order and renumbered by cell
# (renumber_by_cell.py). The same cost in both says the pairs that freezing keeps in contact
# bind; a much cheaper renumbered state says the lost index order does. The run's start (the
# lattice, in index order) is swept too.
#   bash report/recipes/h100-gas-step-probe.sh BIN OUT [N]
set -u
BIN=${1:?usage: h100-gas-step-probe.sh BIN OUT [N]}
OUT=${2:?usage: h100-gas-step-probe.sh BIN OUT [N]}
N=${3:-4194304}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
W=${WORK:-/tmp/gas-step-probe}
mkdir -p "$W/probes" "$W/logs"
pack() { cp "$OUT/log.txt" "$W/logs/$DEV-gas-step-probe-log.txt"; tar -czf "$OUT/$DEV-results-gas-step-probe.tar.gz" -C "$W/.." "$(basename "$W")/probes" "$(basename "$W")/logs"; }
S=/tmp/gas-step-probe-scenes
mkdir -p $S
FAST=(--workgroup 256 --shader-checks unchecked --budget-s 0.25 --max-call-s 1.5)
step 120 "$BIN" run gas:n=$N --steps 200 --kernels auto --workgroup 256 --shader-checks unchecked \
  --dump $S/end.conf --json "$W/probes/$DEV-gas-step-probe-run.json"; pack
step 120 python3 "$HERE/renumber_by_cell.py" $S/end.conf $S/end-by-cell.conf 1.0; pack
step 120 "$BIN" sweep --kernels collision-grid --scene gas --atoms $N "${FAST[@]}" \
  --out "$W/probes/$DEV-gas-step-probe-start.json"; pack
for s in end end-by-cell; do
  step 180 "$BIN" sweep --kernels collision-grid --scene $S/$s.conf --atoms scene "${FAST[@]}" \
    --out "$W/probes/$DEV-gas-step-probe-$s.json"; pack
done
