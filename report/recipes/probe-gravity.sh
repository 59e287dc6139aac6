set -u
BIN=$1; OUT=$2
HERE=$(cd report/recipes && pwd)
. "$HERE/common.sh"
W=/tmp/probe1; mkdir -p $W
nvcc -O3 -arch=sm_90 -o /tmp/tr report/profiles/transcriptions.cu 2>&1 | tail -3
for g in 0 1e-4; do for b in 64 256 1024; do GRAVITY=$g BLOCK=$b /tmp/tr gravity 16777216 30; done; done | tee $W/$DEV-cuda-gravity.jsonl
GRAVITY=0 /tmp/tr gravity-x4 16777216 30 | tee -a $W/$DEV-cuda-gravity.jsonl
step 60 "$BIN" sweep --kernels gravity --scene gas --atoms 2^20,2^24 --workgroup 64,256,1024 --shader-checks checked,unchecked --budget-s 0.15 --out $W/$DEV-gravity-wg.json
step 30 "$BIN" sweep --kernels gravity,border --scene gas:gravity=0.005 --atoms 2^20,2^24 --workgroup 256 --budget-s 0.15 --out $W/$DEV-gravity-field.json
tar czf $OUT/probe1.tgz -C $W .
