# Sourced by the H100 recipes after they set BIN and OUT: the output folder, the Vulkan
# runtime directory, the file prefix, and `step LIMIT_S CMD...`, which runs CMD for at most
# LIMIT_S seconds and appends the tail of its output and its exit code to OUT/log.txt.
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
# File prefix: the card, so that documents from an H200 are not named h100.
if [ -z "${DEV:-}" ]; then
  case "$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -n 1)" in
    *H200*) DEV=h200 ;;
    *) DEV=h100 ;;
  esac
fi
log() { echo "== $(date -u +%H:%M:%S) $*" | tee -a "$OUT/log.txt"; }
step() {
  local limit=$1
  shift
  log "$*"
  timeout "$limit" "$@" 2>&1 | tail -n 10 | tee -a "$OUT/log.txt"
  log "exit ${PIPESTATUS[0]}"
}
