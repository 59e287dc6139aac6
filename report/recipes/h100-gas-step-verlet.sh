#!/usr/bin/env bash
# second call: gas 4M whole-step workgroups and kernels; verlet skins at 80fec95
set -u
B=.bin/atoms-bench-80fec95
OUT=$1
. report/recipes/common.sh
mkdir -p $OUT/probes $OUT/runs
RUN=(--shader-checks unchecked)
FAST=(--shader-checks unchecked --budget-s 0.25 --max-call-s 1.5)
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate --format=csv > $OUT/h100-second-nvidia-smi.csv
for wg in 256 64 128; do
  step 60 $B run gas:n=4194304 --steps 200 --kernels auto --workgroup $wg "${RUN[@]}" --json $OUT/probes/h100-run-gas-4m-wg$wg.json
done
step 90 $B sweep --kernels collision-grid,freeze,border,update-position-atom --scene gas --atoms 2^22 --workgroup 128,256 "${FAST[@]}" --out $OUT/probes/h100-gas-4m-step-kernels.json
for s in 0.1 0.2 0.5; do
  step 60 $B run lj-liquid:n=1048576 --steps 1000 --lj-kernel lj-verlet --verlet-skin $s --workgroup 128 "${RUN[@]}" --json $OUT/runs/h100-run-liquid-1m-verlet-skin$s.json
done
step 60 $B run lj-liquid:n=32000 --steps 1000 --lj-kernel lj-verlet --workgroup 128 "${RUN[@]}" --json $OUT/runs/h100-run-liquid-32k-verlet.json
