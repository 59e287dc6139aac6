#!/usr/bin/env bash
# Where lj-verlet's whole step goes on one card: a liquid started at temp=1e-9 barely moves, so
# its list is built once in 1000 steps (the runs time the force pass and the gated passes
# alone); --verlet-skin 0 rebuilds every step (build + force); lj-cell on the same scene is the
# baseline. At 1M and 32k atoms.
#   bash report/recipes/h100-verlet-probe.sh BIN OUT
set -u
BIN=${1:?usage: h100-verlet-probe.sh BIN OUT}
OUT=${2:?usage: h100-verlet-probe.sh BIN OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/common.sh"
mkdir -p "$OUT/probes"
RUN=(--steps 1000 --workgroup 128 --shader-checks unchecked)
for n in 1048576 32000; do
  S=lj-liquid:n=$n,temp=1e-9
  tag=$([ $n = 32000 ] && echo 32k || echo 1m)
  step 60 "$BIN" run $S --lj-kernel lj-cell "${RUN[@]}" --json "$OUT/probes/$DEV-verlet-probe-$tag-cell-cold.json"
  step 60 "$BIN" run $S --lj-kernel lj-verlet "${RUN[@]}" --json "$OUT/probes/$DEV-verlet-probe-$tag-list-cold.json"
  step 60 "$BIN" run $S --lj-kernel lj-verlet --verlet-skin 0 "${RUN[@]}" --json "$OUT/probes/$DEV-verlet-probe-$tag-list-cold-skin0.json"
done
