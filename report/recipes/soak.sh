#!/usr/bin/env bash
# The soak runs behind the report's reliability page (issue 11): 1e5 steps of the `default`
# scene (the assignment's elastic gas) and of the LJ liquid, the energy sampled every 1000
# steps, on lavapipe. Not a timed test: it checks that nothing turns non-finite and that the
# energy stays within the bounds stated in xtask/src/reliability.rs.
#   bash report/recipes/soak.sh BIN [OUT]     (OUT defaults to report/data/soak)
set -eu
BIN=${1:?usage: soak.sh BIN [OUT]}
OUT=${2:-report/data/soak}
mkdir -p "$OUT"
"$BIN" run default --steps 100000 --energy-every 1000 --json "$OUT/lavapipe-default-1e5.json"
"$BIN" run lj-liquid:cells=6 --steps 100000 --energy-every 1000 --lj-kernel lj-cell \
  --json "$OUT/lavapipe-liquid-864-1e5.json"
