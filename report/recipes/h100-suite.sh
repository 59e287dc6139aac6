#!/usr/bin/env bash
# One device call at one build: the 10,000-step drift of the shifted liquid, the suite (every
# family of the report, sized to the card and a budget), and the OpenMM and gamdpy peers of the
# whole-step liquid beside the suite's runs. Packs OUT/DEV-*.tar.gz after every part, so that a
# call cut short keeps what finished.
#   bash report/recipes/h100-suite.sh BIN OUT [SUITE_MIN]
# Carry .gl, the binary, and the wheel sets .whl/openmm and .whl/gamdpy (see report/peers/).
set -u
BIN=${1:?usage: h100-suite.sh BIN OUT [SUITE_MIN]}
OUT=${2:?usage: h100-suite.sh BIN OUT [SUITE_MIN]}
MIN=${3:-3.5}
HERE=$(cd "$(dirname "$0")" && pwd)
PEERS=$HERE/../peers
. "$HERE/common.sh"
W=/tmp/h100-suite
mkdir -p "$W/drift" "$W/peers" "$W/runs"
pack() { tar -czf "$OUT/$DEV-$1.tar.gz" -C "$W" "$1"; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/drift/$DEV-nvidia-smi.csv" 2>&1

# 1. The 10,000-step drift of the shifted liquid (the OpenMM peer's drift run follows), two kernels.
for k in lj-verlet lj-cell; do
  step 60 "$BIN" run lj-liquid:n=32000,shift=on --steps 10000 --energy-every 1000 --lj-kernel $k \
    --json "$W/drift/$DEV-run-liquid-32k-shift-drift-$k.json"
done
pack drift

# 2. The suite.
step 400 "$BIN" suite --out "$W/suite" --budget-min "$MIN"
pack suite

# 3. The peers, beside the suite's runs (runs/DEV-run-liquid-*-rK.json).
export PYTHONUNBUFFERED=1
if ls .whl/openmm/*.whl >/dev/null 2>&1; then
  python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade \
    --target /tmp/site-openmm .whl/openmm/*.whl
  PYTHONPATH=/tmp/site-openmm PEER_BESIDE=suite/runs step 200 python3 "$PEERS/openmm_lj_liquid.py" \
    "$W/peers/$DEV-peers-openmm.json" --platform CUDA --precision single,mixed 4000 32000 2^18 2^20
  PYTHONPATH=/tmp/site-openmm step 90 python3 "$PEERS/openmm_lj_liquid.py" \
    "$W/peers/$DEV-peers-openmm-drift.json" --platform CUDA --precision single,mixed --shift on \
    --steps 1000 --drift-steps 10000 32000
fi
pack peers
if ls .whl/gamdpy/*.whl >/dev/null 2>&1; then
  python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade \
    --target /tmp/site-gamdpy .whl/gamdpy/*.whl
  PYTHONPATH=/tmp/site-gamdpy PEER_BESIDE=suite/runs step 150 python3 "$PEERS/gamdpy_lj_liquid.py" \
    "$W/peers/$DEV-peers-gamdpy.json" --shift on 32000 2^20
fi
pack peers
cp "$OUT/log.txt" "$W/" 2>/dev/null
log done
