// CUDA transcriptions of the atoms-bench kernels that missed an H100 target, for Nsight
// Compute: ncu reads hardware counters of CUDA launches but prints "No kernels were profiled"
// for a Vulkan dispatch (report/data/ncu/h100-ncu-collision-v3-probe.csv). Each kernel follows
// its WGSL source line by line: the same data layout (structure-of-arrays blocks of
// round_n = (N + 15) & ~15 floats), the same thread shape and the same memory operations, so
// that its counters say which limit binds the WGSL kernel. The recipe
// report/recipes/h100-profiles.sh times each one here with CUDA events and, in the same call,
// its WGSL original with `atoms-bench sweep`, so the transcription's time can be compared with
// the original's before its counters are trusted.
//
// Variants marked "fix" are the changes the counters suggest, measured beside the original.
//
//   nvcc -O3 -arch=sm_90 -o transcriptions transcriptions.cu
//   ./transcriptions KERNEL N [REPS]     (KERNEL: see the table in main; prints one JSON line)
// Environment: BLOCK (threads per block of the per-atom kernels, default 256), GRAVITY (the
// field gravity subtracts, default 1e-4; the sweep's gas scene has 0).

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <vector>
#include <algorithm>
#include <functional>
#include <string>
#include <cuda_runtime.h>

#define CHECK(x)                                                                      \
  do {                                                                                \
    cudaError_t e_ = (x);                                                             \
    if (e_ != cudaSuccess) {                                                          \
      fprintf(stderr, "%s:%d: %s: %s\n", __FILE__, __LINE__, #x, cudaGetErrorString(e_)); \
      exit(1);                                                                        \
    }                                                                                 \
  } while (0)

// ---- calib-copy (shaders/calib_copy.wgsl): one vec4 read and one vec4 write per thread.
__global__ void calib_copy(const float4* a, float4* b, unsigned n) {
  unsigned k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  b[k] = a[k];
}

// ---- gravity (shaders/gravity.wgsl): speed[N..] y block, one f32 read-modify-write per thread.
__global__ void gravity(float* speed, unsigned n, unsigned round_n, float g) {
  unsigned i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  unsigned k = i + round_n;
  speed[k] = speed[k] - g;
}

// fix: four atoms per thread, strided by the thread count, all loads before the stores, so that
// each thread has four independent loads in flight instead of one.
__global__ void gravity_x4(float* speed, unsigned n, unsigned round_n, float g) {
  unsigned t = blockIdx.x * blockDim.x + threadIdx.x;
  unsigned stride = gridDim.x * blockDim.x;
  float v[4];
#pragma unroll
  for (int q = 0; q < 4; q++) {
    unsigned i = t + q * stride;
    v[q] = i < n ? speed[i + round_n] : 0.0f;
  }
#pragma unroll
  for (int q = 0; q < 4; q++) {
    unsigned i = t + q * stride;
    if (i < n) speed[i + round_n] = v[q] - g;
  }
}

// ---- update-position (shaders/update_position.wgsl): one thread per SoA float, 3N threads.
__global__ void update_position(float* pos, const float* speed, unsigned n, unsigned round_n) {
  unsigned k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= 3 * round_n) return;
  if (k % round_n >= n) return;
  pos[k] = pos[k] + speed[k];
}

// ---- update-position-atom (shaders/update_position_atom.wgsl): one thread per atom, three
// strided read-modify-writes in a loop. pos and speed carry no __restrict__: the store to
// pos[i + c r] may alias the next component's load (r is not known to be non-zero), so the
// loads of component c + 1 wait for the store of component c, as in the SPIR-V.
__global__ void update_position_atom(float* pos, float* speed, unsigned n, unsigned round_n) {
  unsigned i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  for (unsigned c = 0; c < 3; c++) pos[i + c * round_n] = pos[i + c * round_n] + speed[i + c * round_n];
}

// fix: the six loads first, then the three stores.
__global__ void update_position_atom_loads_first(float* pos, float* speed, unsigned n, unsigned round_n) {
  unsigned i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  float p[3], s[3];
#pragma unroll
  for (unsigned c = 0; c < 3; c++) {
    p[c] = pos[i + c * round_n];
    s[c] = speed[i + c * round_n];
  }
#pragma unroll
  for (unsigned c = 0; c < 3; c++) pos[i + c * round_n] = p[c] + s[c];
}

// ---- border (shaders/border.wgsl): per component, flip the speed near a wall when approaching.
struct Box {
  float min_ext[3], max_ext[3], radius;
};
__global__ void border(const float* pos, float* speed, unsigned n, unsigned round_n, Box b) {
  unsigned i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  for (unsigned c = 0; c < 3; c++) {
    float p = pos[i + c * round_n];
    float v = speed[i + c * round_n];
    bool near_min = p - b.min_ext[c] < b.radius && v < 0.0f;
    bool near_max = b.max_ext[c] - p < b.radius && v > 0.0f;
    if (near_min || near_max) speed[i + c * round_n] = -v;
  }
}

// ---- collision-v3, unchecked (shaders/collision_v3.wgsl, tiles.wgsl, pair_test.wgsl), WG 256,
// detection alone (RECORD_CONTACTS off: the flags are or-ed, the pair appended).
#define WG 256
__device__ uint2 triangle_coords(unsigned w) {
  unsigned a = (unsigned)((sqrtf(8.0f * (float)w + 1.0f) - 1.0f) * 0.5f);
  while (!(a * (a + 1u) / 2u <= w)) a--;
  while (!((a + 1u) * (a + 2u) / 2u > w)) a++;
  return make_uint2(a, w - a * (a + 1u) / 2u);
}
__device__ __forceinline__ void record_hit(unsigned i, unsigned j, unsigned* flags, unsigned* counters,
                                           uint2* pairs, unsigned pair_capacity) {
  atomicOr(&flags[i], 1u);
  atomicOr(&flags[j], 1u);
  unsigned slot = atomicAdd(&counters[0], 1u);
  if (slot < pair_capacity) pairs[slot] = make_uint2(min(i, j), max(i, j));
}
__device__ __forceinline__ bool is_colliding(float3 a, float4 b, float t2) {
  float dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  return dx * dx + dy * dy + dz * dz < t2;
}
__device__ __forceinline__ float4 load_pos4(const float* pos, unsigned i, unsigned n, unsigned r) {
  // Slots past N hold a sentinel far outside any box (tiles.wgsl's `staged`).
  if (i >= n) return make_float4(1e30f, 1e30f, 1e30f, 0.0f);
  return make_float4(pos[i], pos[i + r], pos[i + 2 * r], 0.0f);
}
// FORM 0: the loop as written up to 3bcbd20 (one loop iteration per four tests, an `if` each);
// FORM 1: the same, unrolled as far as nvcc likes (the Vulkan driver sees WG as a
// specialization constant and may unroll it too); FORM 2: the four tests share one branch, as
// shaders/collision_v3.wgsl does from 09280f5 on (an `if` per test costs a branch and a
// reconvergence barrier each).
enum { AS_WRITTEN = 0, COMPILER_UNROLL = 1, MERGED = 2 };
template <int FORM>
__global__ void __launch_bounds__(WG) collision_v3(const float* pos, unsigned n, unsigned round_n,
                                                   unsigned n_tiles, float radius, unsigned* flags,
                                                   unsigned* counters, uint2* pairs, unsigned pair_capacity) {
  __shared__ float4 tile[WG];
  unsigned w = blockIdx.x + blockIdx.y * gridDim.x;
  unsigned local = threadIdx.x;
  if (w >= n_tiles * (n_tiles + 1u) / 2u) return;
  uint2 ab = triangle_coords(w);
  unsigned tj = ab.x, ti = ab.y;
  unsigned i = ti * WG + local;
  float4 a4 = load_pos4(pos, i, n, round_n);
  float3 a = make_float3(a4.x, a4.y, a4.z);
  tile[local] = load_pos4(pos, tj * WG + local, n, round_n);
  __syncthreads();
  float d = 2.0f * radius, t2 = d * d;
  unsigned j0 = tj * WG;
  if (ti == tj) {
    for (unsigned k = local + 1; k < WG; k++)
      if (is_colliding(a, tile[k], t2)) record_hit(i, j0 + k, flags, counters, pairs, pair_capacity);
    return;
  }
#define HIT(q) record_hit(i, j0 + k + (q), flags, counters, pairs, pair_capacity)
  if (FORM == COMPILER_UNROLL) {
    for (unsigned k = 0; k < WG; k += 4) {
      if (is_colliding(a, tile[k], t2)) HIT(0);
      if (is_colliding(a, tile[k + 1], t2)) HIT(1);
      if (is_colliding(a, tile[k + 2], t2)) HIT(2);
      if (is_colliding(a, tile[k + 3], t2)) HIT(3);
    }
  } else if (FORM == AS_WRITTEN) {
#pragma unroll 1
    for (unsigned k = 0; k < WG; k += 4) {
      if (is_colliding(a, tile[k], t2)) HIT(0);
      if (is_colliding(a, tile[k + 1], t2)) HIT(1);
      if (is_colliding(a, tile[k + 2], t2)) HIT(2);
      if (is_colliding(a, tile[k + 3], t2)) HIT(3);
    }
  } else {
#pragma unroll 1
    for (unsigned k = 0; k < WG; k += 4) {
      bool h0 = is_colliding(a, tile[k], t2), h1 = is_colliding(a, tile[k + 1], t2);
      bool h2 = is_colliding(a, tile[k + 2], t2), h3 = is_colliding(a, tile[k + 3], t2);
      if (h0 | h1 | h2 | h3) {
        if (h0) HIT(0);
        if (h1) HIT(1);
        if (h2) HIT(2);
        if (h3) HIT(3);
      }
    }
  }
#undef HIT
}


// ---- Lennard-Jones all pairs as the sweep times them on the gas (shaders/lj_v1.wgsl,
// lj_v2_common.wgsl, lj_v2_native.wgsl, lj_common.wgsl, common.wgsl's sentinels): WG 128, no
// cutoff, no energy, walls (no minimum image), sigma 0.42, 24 eps folded in at the store.
// The WGSL `1.0 / r2` has Vulkan's 2.5-ulp division: __fdividef, one MUFU.RCP and a multiply.
// (__frcp_rn, correctly rounded, adds a slow-path call per pair: that made an earlier run of
// this lj-v1 1.6-1.8x slower than the WGSL kernel, data/profiles/h200-lj-*.)
#define LJ_WG 128
#define LJ_FAR 3.0e18f
__device__ __forceinline__ float4 lj_staged(const float* pos, unsigned j, unsigned n, unsigned r) {
  if (j < n) return make_float4(pos[j], pos[j + r], pos[j + 2 * r], 1.0f);
  return make_float4(LJ_FAR, LJ_FAR, LJ_FAR, 0.0f);
}
__device__ __forceinline__ float4 lj_own(const float* pos, unsigned i, unsigned n, unsigned r) {
  if (i < n) return make_float4(pos[i], pos[i + r], pos[i + 2 * r], 1.0f);
  return make_float4(-LJ_FAR, -LJ_FAR, -LJ_FAR, 0.0f);
}
// lj_common.wgsl's pair_force: the force factor times the separation (xyz), the energy (w).
__device__ __forceinline__ float4 lj_pair_force(float4 pi, float4 pj, float sigma2) {
  float dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
  float r2 = dx * dx + dy * dy + dz * dz;
  float inv = __fdividef(1.0f, r2);
  float s2 = sigma2 * inv, s6 = s2 * s2 * s2;
  float f = s6 * (2.0f * s6 - 1.0f) * inv, e = s6 * (s6 - 1.0f);
  return make_float4(f * dx, f * dy, f * dz, e);
}
__device__ __forceinline__ void add4(float4& a, float4 b) {
  a.x += b.x; a.y += b.y; a.z += b.z; a.w += b.w;
}

// lj-v1: one thread per atom, every tile staged in turn, the self pair skipped in its own tile.
__global__ void __launch_bounds__(LJ_WG) lj_v1(const float* pos, unsigned n, unsigned r, unsigned n_tiles,
                                               float sigma2, float eps24, float* force) {
  __shared__ float4 tile[LJ_WG];
  unsigned ti = blockIdx.x + blockIdx.y * gridDim.x, local = threadIdx.x;
  unsigned i = ti * LJ_WG + local;
  float4 pi = lj_own(pos, i, n, r), acc = make_float4(0, 0, 0, 0);
  for (unsigned t = 0; t < n_tiles; t++) {
    __syncthreads();
    tile[local] = lj_staged(pos, t * LJ_WG + local, n, r);
    __syncthreads();
    if (t == ti) {
      for (unsigned k = 0; k < LJ_WG; k++)
        if (k != local) add4(acc, lj_pair_force(pi, tile[k], sigma2));
    } else {
      for (unsigned k = 0; k < LJ_WG; k++) add4(acc, lj_pair_force(pi, tile[k], sigma2));
    }
  }
  if (i >= n) return;
  force[i] = eps24 * acc.x;
  force[i + r] = eps24 * acc.y;
  force[i + 2 * r] = eps24 * acc.z;
}

// lj-v2-native: tile pairs (ti <= tj) of the upper triangle; each pair's force is added to i in
// registers and, negated, to slot m of tile tj in workgroup memory, then each workgroup adds its
// sums to the global forces with f32 atomicAdd. J_SUMS says how the slot sums are made:
// CAS_LOOP as written (WGSL has integer atomics only in workgroup memory, so a compare-exchange
// loop on the u32 bits); SHARED_ADD ("fix"): CUDA's f32 atomicAdd on shared memory, which WGSL
// cannot express; NONE: no slot sums at all (wrong forces on j, the cost of the rest).
enum { CAS_LOOP = 0, SHARED_ADD = 1, NONE = 2 };
template <int J_SUMS>
__device__ __forceinline__ void lj_slot_add(unsigned* slot, float v) {
  if (J_SUMS == CAS_LOOP) {
    unsigned old = *(volatile unsigned*)slot;
    while (true) {
      unsigned seen = atomicCAS(slot, old, __float_as_uint(__uint_as_float(old) + v));
      if (seen == old) break;
      old = seen;
    }
  } else if (J_SUMS == SHARED_ADD) {
    atomicAdd((float*)slot, v);
  }
}
template <int J_SUMS>
__global__ void __launch_bounds__(LJ_WG) lj_v2(const float* pos, unsigned n, unsigned r, unsigned n_tiles,
                                               float sigma2, float eps24, float* force) {
  __shared__ float4 tile[LJ_WG];
  __shared__ unsigned acc_j[4 * LJ_WG];
  unsigned w = blockIdx.x + blockIdx.y * gridDim.x, local = threadIdx.x;
  if (w >= n_tiles * (n_tiles + 1u) / 2u) return;
  uint2 ab = triangle_coords(w);
  unsigned tj = ab.x, ti = ab.y;
  unsigned i = ti * LJ_WG + local, j_load = tj * LJ_WG + local;
  float4 pi = lj_own(pos, i, n, r);
  tile[local] = lj_staged(pos, j_load, n, r);
  for (unsigned c = 0; c < 4; c++) acc_j[4 * local + c] = 0u;
  __syncthreads();
  float4 acc_i = make_float4(0, 0, 0, 0);
  if (ti == tj) {
    for (unsigned k = 1; k < LJ_WG; k++) {
      unsigned m = (local + k) % LJ_WG;
      if (m > local) {
        float4 f = lj_pair_force(pi, tile[m], sigma2);
        add4(acc_i, f);
        lj_slot_add<J_SUMS>(&acc_j[4 * m], -f.x);
        lj_slot_add<J_SUMS>(&acc_j[4 * m + 1], -f.y);
        lj_slot_add<J_SUMS>(&acc_j[4 * m + 2], -f.z);
      }
    }
  } else {
    for (unsigned k = 0; k < LJ_WG; k++) {
      unsigned m = (local + k) % LJ_WG;
      float4 f = lj_pair_force(pi, tile[m], sigma2);
      add4(acc_i, f);
      lj_slot_add<J_SUMS>(&acc_j[4 * m], -f.x);
      lj_slot_add<J_SUMS>(&acc_j[4 * m + 1], -f.y);
      lj_slot_add<J_SUMS>(&acc_j[4 * m + 2], -f.z);
    }
  }
  __syncthreads();
  if (i < n) {
    atomicAdd(&force[i], eps24 * acc_i.x);
    atomicAdd(&force[i + r], eps24 * acc_i.y);
    atomicAdd(&force[i + 2 * r], eps24 * acc_i.z);
  }
  if (j_load < n) {
    atomicAdd(&force[j_load], eps24 * __uint_as_float(acc_j[4 * local]));
    atomicAdd(&force[j_load + r], eps24 * __uint_as_float(acc_j[4 * local + 1]));
    atomicAdd(&force[j_load + 2 * r], eps24 * __uint_as_float(acc_j[4 * local + 2]));
  }
}

// ---- host
static unsigned lcg_state = 1;
static float frand() {
  lcg_state = lcg_state * 1664525u + 1013904223u;
  return (lcg_state >> 8) * (1.0f / 16777216.0f);
}

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s KERNEL N [REPS]\n", argv[0]);
    return 2;
  }
  const char* name = argv[1];
  unsigned n = (unsigned)strtoul(argv[2], nullptr, 0);
  int reps = argc > 3 ? atoi(argv[3]) : 20;
  unsigned r = (n + 15u) & ~15u;
  // The gas scene's density (0.794 atoms per unit volume) and radius (0.2), random layout.
  float side = cbrtf((float)n / 0.794f), radius = 0.2f;
  std::vector<float> hpos(3 * (size_t)r, 0.0f), hspeed(3 * (size_t)r, 0.0f);
  for (unsigned c = 0; c < 3; c++)
    for (unsigned i = 0; i < n; i++) {
      hpos[c * (size_t)r + i] = radius + frand() * (side - 2 * radius);
      hspeed[c * (size_t)r + i] = (frand() - 0.5f) * 0.02f;
    }
  if (strncmp(name, "lj-", 3) == 0) {
    // The sweep's gas (src/scene/generators.rs): a simple-cubic grid of m^3 >= N sites,
    // spacing h, each atom moved by at most 0.4 (h - 2 radius) per axis, so that no two atoms
    // overlap and every force is finite (random centres give overlapping pairs and inf).
    unsigned m = (unsigned)ceil(cbrt((double)n));
    while ((double)m * m * m < n) m++;
    float h = side / m, jitter = 0.4f * (h - 2 * radius);
    for (unsigned i = 0; i < n; i++) {
      unsigned idx[3] = {i % m, (i / m) % m, i / (m * m)};
      for (unsigned c = 0; c < 3; c++)
        hpos[c * (size_t)r + i] = ((float)idx[c] + 0.5f) * h + (2 * frand() - 1) * jitter;
    }
  }
  float *pos, *speed;
  CHECK(cudaMalloc(&pos, hpos.size() * 4));
  CHECK(cudaMalloc(&speed, hspeed.size() * 4));
  CHECK(cudaMemcpy(pos, hpos.data(), hpos.size() * 4, cudaMemcpyHostToDevice));
  CHECK(cudaMemcpy(speed, hspeed.data(), hspeed.size() * 4, cudaMemcpyHostToDevice));
  unsigned *flags, *counters;
  uint2* pairs;
  unsigned pair_capacity = 1u << 20;
  CHECK(cudaMalloc(&flags, (size_t)r * 4));
  CHECK(cudaMalloc(&counters, 16));
  CHECK(cudaMalloc(&pairs, (size_t)pair_capacity * 8));
  float4 *ca = nullptr, *cb = nullptr;
  float *lj_force = nullptr, *lj_ref = nullptr;
  Box box = {{0, 0, 0}, {side, side, side}, radius};
  const unsigned B = getenv("BLOCK") ? (unsigned)atoi(getenv("BLOCK")) : 256u;
  const float G = getenv("GRAVITY") ? (float)atof(getenv("GRAVITY")) : 1e-4f;
  auto blocks = [](unsigned threads, unsigned b) { return (threads + b - 1) / b; };
  // Work per launch: (unit, amount, bytes the kernel must move).
  double work = n, bytes = 0;
  const char* unit = "atom-steps";
  std::string k = name;
  std::function<void()> run;
  if (k == "calib-copy") {
    CHECK(cudaMalloc(&ca, (size_t)n * 16));
    CHECK(cudaMalloc(&cb, (size_t)n * 16));
    CHECK(cudaMemset(ca, 0, (size_t)n * 16));
    bytes = 32.0 * n;
    unit = "vec4-copies";
    run = [=] { calib_copy<<<blocks(n, B), B>>>(ca, cb, n); };
  } else if (k == "gravity") {
    bytes = 8.0 * n;
    run = [=] { gravity<<<blocks(n, B), B>>>(speed, n, r, G); };
  } else if (k == "gravity-x4") {
    bytes = 8.0 * n;
    run = [=] { gravity_x4<<<blocks((n + 3) / 4, B), B>>>(speed, n, r, G); };
  } else if (k == "update-position") {
    bytes = 36.0 * n;
    run = [=] { update_position<<<blocks(3 * r, B), B>>>(pos, speed, n, r); };
  } else if (k == "update-position-atom") {
    bytes = 36.0 * n;
    run = [=] { update_position_atom<<<blocks(n, B), B>>>(pos, speed, n, r); };
  } else if (k == "update-position-atom-loads-first") {
    bytes = 36.0 * n;
    run = [=] { update_position_atom_loads_first<<<blocks(n, B), B>>>(pos, speed, n, r); };
  } else if (k == "border") {
    bytes = 24.0 * n;  // the writes are rare: only atoms at a wall, moving toward it
    run = [=] { border<<<blocks(n, B), B>>>(pos, speed, n, r, box); };
  } else if (k == "collision-v3" || k == "collision-v3-unrolled" || k == "collision-v3-merged") {
    bool unrolled = k == "collision-v3-unrolled", merged = k == "collision-v3-merged";
    unsigned n_tiles = (n + WG - 1) / WG;
    unsigned groups = n_tiles * (n_tiles + 1) / 2;
    dim3 grid(std::min(groups, 65535u), (groups + 65534) / 65535);
    work = (double)n * (n - 1) / 2;
    unit = "pair-tests";
    run = [=] {
      CHECK(cudaMemsetAsync(counters, 0, 16));
      if (merged)
        collision_v3<MERGED><<<grid, WG>>>(pos, n, r, n_tiles, radius, flags, counters, pairs, pair_capacity);
      else if (unrolled)
        collision_v3<COMPILER_UNROLL><<<grid, WG>>>(pos, n, r, n_tiles, radius, flags, counters, pairs, pair_capacity);
      else
        collision_v3<AS_WRITTEN><<<grid, WG>>>(pos, n, r, n_tiles, radius, flags, counters, pairs, pair_capacity);
    };
  } else if (k == "lj-v1" || k == "lj-v2-native" || k == "lj-v2-shared-add" || k == "lj-v2-no-j-sums") {
    const float sigma2 = 0.42f * 0.42f, eps24 = 24.0f;
    unsigned n_tiles = (n + LJ_WG - 1) / LJ_WG;
    CHECK(cudaMalloc(&lj_force, 3 * (size_t)r * 4));
    CHECK(cudaMalloc(&lj_ref, 3 * (size_t)r * 4));
    lj_v1<<<n_tiles, LJ_WG>>>(pos, n, r, n_tiles, sigma2, eps24, lj_ref);
    CHECK(cudaDeviceSynchronize());
    unit = "pair-interactions";
    if (k == "lj-v1") {
      work = (double)n * (n - 1);
      run = [=] { lj_v1<<<n_tiles, LJ_WG>>>(pos, n, r, n_tiles, sigma2, eps24, lj_force); };
    } else {
      // The force buffer is cleared before each call, as the sweep's encoder clears it.
      unsigned groups = n_tiles * (n_tiles + 1) / 2;
      dim3 grid(std::min(groups, 65535u), (groups + 65534) / 65535);
      work = (double)n * (n - 1) / 2;
      float* f = lj_force;
      int mode = k == "lj-v2-native" ? CAS_LOOP : k == "lj-v2-shared-add" ? SHARED_ADD : NONE;
      run = [=] {
        CHECK(cudaMemsetAsync(f, 0, 3 * (size_t)r * 4));
        if (mode == CAS_LOOP) lj_v2<CAS_LOOP><<<grid, LJ_WG>>>(pos, n, r, n_tiles, sigma2, eps24, f);
        else if (mode == SHARED_ADD) lj_v2<SHARED_ADD><<<grid, LJ_WG>>>(pos, n, r, n_tiles, sigma2, eps24, f);
        else lj_v2<NONE><<<grid, LJ_WG>>>(pos, n, r, n_tiles, sigma2, eps24, f);
      };
    }
  } else {
    fprintf(stderr, "unknown kernel %s\n", name);
    return 2;
  }
  cudaEvent_t e0, e1;
  CHECK(cudaEventCreate(&e0));
  CHECK(cudaEventCreate(&e1));
  for (int w = 0; w < 3; w++) run();
  CHECK(cudaDeviceSynchronize());
  // Warm the clock up for about 0.2 s, as the sweep does (--warmup-s).
  {
    CHECK(cudaEventRecord(e0));
    float ms = 0;
    int calls = 0;
    while (ms < 200.0f && calls < 100000) {
      for (int q = 0; q < 16; q++) run();
      calls += 16;
      CHECK(cudaEventRecord(e1));
      CHECK(cudaEventSynchronize(e1));
      CHECK(cudaEventElapsedTime(&ms, e0, e1));
    }
  }
  std::vector<float> t;
  for (int i = 0; i < reps; i++) {
    CHECK(cudaEventRecord(e0));
    run();
    CHECK(cudaEventRecord(e1));
    CHECK(cudaEventSynchronize(e1));
    float ms;
    CHECK(cudaEventElapsedTime(&ms, e0, e1));
    t.push_back(ms * 1e3f);
  }
  CHECK(cudaGetLastError());
  std::sort(t.begin(), t.end());
  double med = t[t.size() / 2];
  unsigned hits = 0;
  CHECK(cudaMemcpy(&hits, counters, 4, cudaMemcpyDeviceToHost));
  // For the LJ kernels: the largest difference from lj-v1's forces, over lj-v1's largest
  // force (the transcription's own check; lj-v2-no-j-sums is wrong by design).
  double vs_v1 = -1;
  if (lj_force) {
    std::vector<float> a(3 * (size_t)r), b(3 * (size_t)r);
    CHECK(cudaMemcpy(a.data(), lj_force, a.size() * 4, cudaMemcpyDeviceToHost));
    CHECK(cudaMemcpy(b.data(), lj_ref, b.size() * 4, cudaMemcpyDeviceToHost));
    double dmax = 0, fmax = 0;
    bool finite = true;
    for (unsigned c = 0; c < 3; c++)
      for (unsigned i = 0; i < n; i++) {
        size_t q = c * (size_t)r + i;
        finite = finite && std::isfinite(a[q]) && std::isfinite(b[q]);
        dmax = std::max(dmax, (double)fabsf(a[q] - b[q]));
        fmax = std::max(fmax, (double)fabsf(b[q]));
      }
    // A non-finite force makes the comparison meaningless: say so (NaN) rather than 0.
    vs_v1 = !finite ? NAN : fmax > 0 ? dmax / fmax : dmax;
  }
  // JSON has no NaN: null where there is no comparison or it is not finite.
  char vs_v1_text[32] = "null";
  if (vs_v1 >= 0) snprintf(vs_v1_text, sizeof vs_v1_text, "%.3e", vs_v1);
  printf("{\"kernel\": \"%s\", \"block\": %u, \"gravity\": %g, \"n\": %u, \"reps\": %d, \"median_us\": %.3f, \"min_us\": %.3f, "
         "\"unit\": \"%s\", \"per_s\": %.6e, \"bytes_per_call\": %.0f, \"gb_per_s\": %.3f, \"pairs_found\": %u, \"max_diff_vs_lj_v1\": %s}\n",
         name, strncmp(name, "lj-", 3) == 0 ? (unsigned)LJ_WG : B, (double)G, n, reps, med, (double)t[0], unit, work / (med * 1e-6), bytes, bytes / (med * 1e-6) / 1e9, hits,
         vs_v1_text);
  return 0;
}
