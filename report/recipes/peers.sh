#!/usr/bin/env bash
# The MD-engine peers of the whole-step LJ liquid (LAMMPS in.lj), beside atoms-bench's runs of
# the same N in the same call:
#   bash report/recipes/peers.sh BIN OUT [N ...]        (N of the form 4 k^3; default 32000 2^20)
# - OpenMM 8.6.1 (report/peers/openmm_lj_liquid.py, CUDA platform, precisions single and mixed),
#   set against lj-liquid:n=N (in.lj's unshifted potential);
# - gamdpy 0.8.3 (report/peers/gamdpy_lj_liquid.py), whose LJ is shifted at the cutoff, set
#   against lj-liquid:n=N,shift=on; a gridsync plan that fails is retried without gridsync.
# Each peer runs only where its wheel set is in .whl/ (git-ignored; fetched on the build machine,
# see the two scripts), installed into a --target of its own so that gamdpy's numpy 2.2.6 does
# not meet OpenMM's (the device's own numpy). PEERS=openmm or PEERS=gamdpy keeps one peer: both
# sets (16 + 18 MiB) and the tree with the binary (~35 MiB) do not fit one call's 64 MiB, so a
# call carries one set (carry .whl/openmm or .whl/gamdpy), and one peer at 2 sizes with its
# runs is a few minutes of the command's 10.
# The runs use `--kernels auto` (atoms-bench's choice of force kernel by N; `--lj-kernel` has no
# auto) with workgroup 128 and unchecked shaders, as the other recipes' whole-step runs.
# atoms-bench runs three processes a shift (r1 to r3) of STEPS steps (default 1000) at each N;
# the peers run between its rounds (r1, OpenMM, r2, gamdpy, r3), each naming all three rounds of
# its shift in PEER_BESIDE. Documents go to WORK (default OUT) as runs/DEV-run-liquid-TAG-rK.json
# (TAG 32k, 1m, or the count; TAG-shift for shift=on) and peers/DEV-peers-{openmm,gamdpy}.json,
# with logs/, packed into OUT/DEV-results-peers.tar.gz after every step. On the device set
# WORK=/tmp/peers, so that OUT holds only log.txt and the tarball (a call brings back at most 8
# files).
# OPENMM_ARGS and GAMDPY_ARGS add options to the peers (say "--drift-steps 10000"; split on spaces).
# OMM_PLATFORM=CPU runs OpenMM's CPU platform instead of CUDA (a smoke test off the device).
# GAMDPY_NUMBA_CUDA=auto (default) keeps the device's numba-cuda where it imports with numpy
# 2.2.6 and else takes the carried one; =device or =carried forces the choice.
set -u
BIN=${1:?usage: peers.sh BIN OUT [N ...]}
OUT=${2:?usage: peers.sh BIN OUT [N ...]}
shift 2
SIZES=("$@")
[ ${#SIZES[@]} -gt 0 ] || SIZES=(32000 2^20)
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PEERS_DIR=$HERE/../peers
# shellcheck source-path=SCRIPTDIR source=common.sh
. "$HERE/common.sh"
W=${WORK:-$OUT}
STEPS=${STEPS:-1000}
WANT=${PEERS:-openmm,gamdpy}
mkdir -p "$W/runs" "$W/peers" "$W/logs"
pack() {
  cp "$OUT/log.txt" "$W/logs/$DEV-peers-log.txt"
  tar -czf "$OUT/$DEV-results-peers.tar.gz" -C "$W" runs peers logs
}
RUN=(--kernels auto --workgroup 128 --shader-checks unchecked)
read -r -a OMM_EXTRA <<< "${OPENMM_ARGS:-}"
read -r -a GMD_EXTRA <<< "${GAMDPY_ARGS:-}"
has() { case ",$WANT," in *",$1,"*) ls "$ROOT/.whl/$1/"*.whl >/dev/null 2>&1 ;; *) return 1 ;; esac; }
install() {  # install SET TARGET PATTERN...: the wheels of .whl/SET that match, into TARGET
  local set=$1 target=$2 g files=()
  shift 2
  # shellcheck disable=SC2206  # $g is a glob, meant to expand
  for g in "$@"; do files+=("$ROOT/.whl/$set/"$g); done
  log "install into $target: ${files[*]##*/}"
  python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target "$target" \
    "${files[@]}" 2>&1 | tail -n 3 | tee -a "$OUT/log.txt"
}
count() { echo $(( ${1/^/**} )); }
tag() {
  local n=$1
  if [ $((n % 1048576)) -eq 0 ]; then echo "$((n / 1048576))m"
  elif [ $((n % 1000)) -eq 0 ]; then echo "$((n / 1000))k"
  else echo "$n"; fi
}
doc() {  # doc N SHIFT ROUND: the run document's name, as the report names it
  local n t suffix=""
  n=$(count "$1")
  t=$(tag "$n")
  [ "$2" = on ] && suffix=-shift
  echo "runs/$DEV-run-liquid-$t$suffix-r$3.json"
}
# The documents each peer is set against, all three rounds (a run that failed is simply absent).
BESIDE_off=""
BESIDE_on=""
for r in 1 2 3; do
  for N in "${SIZES[@]}"; do
    BESIDE_off=$BESIDE_off${BESIDE_off:+,}$(doc "$N" off $r)
    BESIDE_on=$BESIDE_on${BESIDE_on:+,}$(doc "$N" on $r)
  done
done
round() {  # round R SHIFT: one atoms-bench process at every N
  local r=$1 s=$2 scene N
  for N in "${SIZES[@]}"; do
    scene=lj-liquid:n=$(count "$N")
    [ "$s" = on ] && scene=$scene,shift=on
    step 60 "$BIN" run "$scene" --steps "$STEPS" "${RUN[@]}" --json "$W/$(doc "$N" "$s" "$r")"; pack
  done
}

OMM=0
GMD=0
has openmm && OMM=1
has gamdpy && GMD=1
log "peers: openmm $OMM, gamdpy $GMD (PEERS=$WANT), sizes ${SIZES[*]}, $STEPS steps a run"
[ $OMM = 1 ] || [ $GMD = 1 ] || { log "no wheel set in $ROOT/.whl/{openmm,gamdpy}: nothing to run"; exit 0; }
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit,pstate \
  --format=csv > "$W/logs/$DEV-peers-nvidia-smi.csv" 2>&1
if [ $OMM = 1 ]; then
  install openmm /tmp/site-openmm openmm-*.whl openmm_cuda*.whl
fi
GP=/tmp/site-gamdpy
if [ $GMD = 1 ]; then
  install gamdpy /tmp/site-gamdpy gamdpy-*.whl numpy-*.whl
  if ls "$ROOT/.whl/gamdpy/"numba_cuda-*.whl >/dev/null 2>&1; then
    install gamdpy /tmp/site-numba-cuda numba_cuda-*.whl
  fi
  probe() {
    PYTHONPATH=$1 timeout 120 python3 -c 'import numpy, numba, numba.cuda as c, importlib.metadata as m, gamdpy
print("numpy", numpy.__version__, "numba", numba.__version__, "numba-cuda", m.version("numba-cuda"), "gpu", c.is_available())' \
      2>&1 | tail -n 3 | tee -a "$OUT/log.txt"
    return "${PIPESTATUS[0]}"
  }
  case ${GAMDPY_NUMBA_CUDA:-auto} in
    carried) GP=/tmp/site-numba-cuda:$GP ;;
    device) ;;
    *) log "gamdpy with the device's numba-cuda:"
       if ! probe "$GP"; then
         log "gamdpy with the carried numba-cuda:"
         GP=/tmp/site-numba-cuda:$GP
         probe "$GP"
       fi ;;
  esac
  log "gamdpy PYTHONPATH=$GP"
fi

[ $OMM = 1 ] && round 1 off
[ $GMD = 1 ] && round 1 on
if [ $OMM = 1 ]; then
  PEER_BESIDE=$BESIDE_off PYTHONPATH=/tmp/site-openmm PYTHONUNBUFFERED=1 step 300 \
    python3 "$PEERS_DIR/openmm_lj_liquid.py" "$W/peers/$DEV-peers-openmm.json" --platform "${OMM_PLATFORM:-CUDA}" \
    --precision single,mixed --shift off "${OMM_EXTRA[@]}" "${SIZES[@]}"; pack
fi
[ $OMM = 1 ] && round 2 off
[ $GMD = 1 ] && round 2 on
if [ $GMD = 1 ]; then
  PEER_BESIDE=$BESIDE_on PYTHONPATH=$GP PYTHONUNBUFFERED=1 step 420 \
    python3 "$PEERS_DIR/gamdpy_lj_liquid.py" "$W/peers/$DEV-peers-gamdpy.json" --shift on \
    --point-timeout 180 "${GMD_EXTRA[@]}" "${SIZES[@]}"; pack
fi
[ $OMM = 1 ] && round 3 off
[ $GMD = 1 ] && round 3 on
ls -laR "$W/runs" "$W/peers" | tee -a "$OUT/log.txt"
pack
