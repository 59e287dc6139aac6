"""A CUDA peer of atoms-bench's lj-v1: all N(N-1) Lennard-Jones interactions without a cutoff,
one thread per atom, positions staged through shared-memory tiles, force and pair energy
accumulated per atom in f32 -- the same arithmetic as shaders/lj_common.wgsl's lj_pair.

It runs on the same card in the same device call as the atoms-bench sweep it is compared with
(report/recipes/h100-one-call.sh, which names that sweep in PEER_BESIDE), so that only ratios
are reported.

    python3 report/peers/cupy_lj_allpairs.py OUT.json N [N ...]

Writes, per N and per build (default flags, and -use_fast_math), the median time of one call
over repeated CUDA-event timings and the interactions per second, N(N-1) / time.
"""
import json
import math
import sys
import time

import cupy as cp

from peer_common import atom_count, beside, host_name

SOURCE = r"""
extern "C" __global__ void lj_allpairs(const float4* __restrict__ pos, float4* __restrict__ out,
                                       int n, float sigma2) {
    extern __shared__ float4 tile[];
    int i = blockIdx.x * blockDim.x + threadIdx.x;
    float4 pi = i < n ? pos[i] : make_float4(-3e18f, -3e18f, -3e18f, 0.0f);
    float fx = 0.0f, fy = 0.0f, fz = 0.0f, e = 0.0f;
    for (int base = 0; base < n; base += blockDim.x) {
        int j = base + threadIdx.x;
        tile[threadIdx.x] = j < n ? pos[j] : make_float4(3e18f, 3e18f, 3e18f, 0.0f);
        __syncthreads();
        #pragma unroll 8
        for (int k = 0; k < blockDim.x; ++k) {
            float4 pj = tile[k];
            float dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
            float r2 = dx * dx + dy * dy + dz * dz;
            // The self pair (r2 == 0) contributes nothing, as lj-v1's separate loop ensures.
            float inv = r2 > 0.0f ? 1.0f / r2 : 0.0f;
            float s2 = sigma2 * inv;
            float s6 = s2 * s2 * s2;
            float f = s6 * (2.0f * s6 - 1.0f) * inv;
            fx += f * dx; fy += f * dy; fz += f * dz;
            e += s6 * (s6 - 1.0f);
        }
        __syncthreads();
    }
    if (i < n) out[i] = make_float4(fx, fy, fz, e);
}
"""



def positions(n, density=0.8, seed=1):
    rng = cp.random.default_rng(seed)
    side = (n / density) ** (1.0 / 3.0)
    p = rng.random((n, 4), dtype=cp.float32) * side
    p[:, 3] = 1.0
    return p


def time_calls(fn, min_total_s=1.0, max_reps=200):
    fn()
    cp.cuda.Device().synchronize()
    start, stop = cp.cuda.Event(), cp.cuda.Event()
    times = []
    t0 = time.perf_counter()
    while len(times) < 5 or (time.perf_counter() - t0 < min_total_s and len(times) < max_reps):
        start.record()
        fn()
        stop.record()
        stop.synchronize()
        times.append(cp.cuda.get_elapsed_time(start, stop) * 1e-3)
    times.sort()
    return times[len(times) // 2], len(times)


def main():
    out_path = sys.argv[1]
    sizes = [atom_count(a) for a in sys.argv[2:]] or [1 << 16, 1 << 18]
    dev = cp.cuda.Device()
    props = cp.cuda.runtime.getDeviceProperties(dev.id)
    results = {
        "peer": "cupy-lj-allpairs",
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "hostname": host_name(),
        "beside": beside(),
        "about": __doc__.strip().splitlines()[0],
        "device": props["name"].decode(),
        "cupy": cp.__version__,
        "cuda_runtime": cp.cuda.runtime.runtimeGetVersion(),
        "driver": cp.cuda.runtime.driverGetVersion(),
        "sigma": 0.42,
        "points": [],
    }
    for flags in [(), ("-use_fast_math",)]:
        kernel = cp.RawKernel(SOURCE, "lj_allpairs", options=flags)
        for n in sizes:
            for block in (128, 256):
                pos = positions(n)
                out = cp.empty_like(pos)
                grid = (math.ceil(n / block),)
                call = lambda: kernel(grid, (block,), (pos, out, cp.int32(n), cp.float32(0.42 ** 2)),
                                      shared_mem=block * 16)
                median_s, reps = time_calls(call)
                results["points"].append({
                    "n_atoms": n, "block": block, "flags": " ".join(flags) or "default",
                    "median_s": median_s, "calls": reps,
                    "interactions_per_s": n * (n - 1) / median_s,
                })
                print(results["points"][-1], flush=True)
    with open(out_path, "w") as f:
        json.dump(results, f, indent=1, allow_nan=False)


if __name__ == "__main__":
    main()
