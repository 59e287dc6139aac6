// Shared by every uniform-grid kernel (grid_*.wgsl): the grid's uniform, the cell-list
// buffers, the mapping from a position to its cell, and the distinct neighbouring cells.
// The host (src/grid/) builds each grid kernel as common.wgsl, the shared modules it needs,
// this module, then the kernel's own file; nothing is substituted in the text.
//
// The grid covers the box [origin, origin + dims / inv_width] with dims.x * dims.y * dims.z
// cells, each at least the interaction range wide (2 radii for collisions, the cutoff rc for
// Lennard-Jones), so every partner of an atom lies in the 3 x 3 x 3 block of cells around
// its own. Cells are numbered x fastest: cell (x, y, z) is x + dims.x * (y + dims.y * z).
// After the sort, the atoms of cell c occupy the slots cell_start[c] .. cell_start[c + 1]
// of sorted_index / sorted_pos, in increasing atom index.

struct GridParams {
    // Cells per axis in xyz; w is the total cell count.
    dims: vec4<u32>,
    // The grid's lower corner in length units (xyz); w unused.
    origin: vec4<f32>,
    // Cells per length unit along each axis (the reciprocal of the cell width); w unused.
    inv_width: vec4<f32>,
    // 1: periodic box, cell coordinates wrap around; 0: walls, they clamp to the edge cells.
    periodic: u32,
    // The atom count the grid's buffers are sized for.
    n_atoms: u32,
    pad0: u32,
    pad1: u32,
}

// Parameters of one level of the prefix scan: how many elements it scans, in how many blocks.
struct ScanParams {
    len: u32,
    n_blocks: u32,
    pad0: u32,
    pad1: u32,
}

// Elements each thread of the scan handles; a scan block is WG * SCAN_ITEMS elements. The host
// mirrors this value (src/grid/scan.rs) and a naga test checks that the two agree.
const SCAN_ITEMS: u32 = 16u;

@group(0) @binding(16) var<uniform> grid: GridParams;
@group(0) @binding(17) var<uniform> scan: ScanParams;
// The array one scan level works on, in place, and the per-block totals it writes.
@group(0) @binding(18) var<storage, read_write> scan_data: array<u32>;
@group(0) @binding(19) var<storage, read_write> scan_sums: array<u32>;
// dims.w + 1 entries: the first slot of each cell, then N. On a grid scanned in place it first
// holds the per-cell atom counts (grid_bin.wgsl declares it atomic at binding 21); a small grid
// counts into a buffer of its own and grid-scatter-scan writes the starts here.
@group(0) @binding(20) var<storage, read_write> cell_start: array<u32>;
// Per atom (original index): its cell, and its arrival order in that cell during binning.
@group(0) @binding(22) var<storage, read_write> cell_of: array<u32>;
@group(0) @binding(23) var<storage, read_write> rank: array<u32>;
// Per slot, after the counting sort's scatter: the atom's position (the bits of xyz) and index
// (w), in an order inside a cell that depends on thread scheduling; grid_order.wgsl turns it
// into the deterministic sorted_index and sorted_pos. The scatter carries the position so that
// grid-order reads its slot's atom in order instead of gathering it.
@group(0) @binding(24) var<storage, read_write> unsorted: array<vec4<u32>>;
// Per slot: the atom's original index, and its position (xyz; w is 1), sorted by cell and,
// within a cell, by atom index. The search kernels read only these, so neighbouring threads
// read neighbouring memory.
@group(0) @binding(25) var<storage, read_write> sorted_index: array<u32>;
@group(0) @binding(26) var<storage, read_write> sorted_pos: array<vec4<f32>>;

// The cell coordinates of a position. Walls: a position outside the box belongs to the nearest
// edge cell, which keeps the search complete (clamping never moves two atoms further apart
// than one cell). Periodic: coordinates wrap modulo the cell count, in integers so that the
// wrap is exact. The float is clamped before the conversion so that it cannot overflow, and the
// integer arithmetic keeps any result inside the grid. A coordinate that is not finite goes to
// cell coordinate 0, decided on its bits: a compiler may assume floats are finite, and grid-bin
// and grid-order, compiled apart, must give an atom the same cell.
fn cell_coord(p: vec3<f32>) -> vec3<u32> {
    let n = vec3<i32>(grid.dims.xyz);
    let c = unwrapped_cell(p);
    if (grid.periodic != 0u) {
        return vec3<u32>(((c % n) + n) % n);
    }
    return vec3<u32>(clamp(c, vec3<i32>(0), n - 1));
}

// The cell coordinates of a position before the wrap or the clamp.
fn unwrapped_cell(p: vec3<f32>) -> vec3<i32> {
    let x = (p - grid.origin.xyz) * grid.inv_width.xyz;
    let exponent = bitcast<vec3<u32>>(x) & vec3<u32>(0x7f800000u);
    let f = select(vec3<f32>(0.0), floor(x), exponent != vec3<u32>(0x7f800000u));
    return vec3<i32>(clamp(f, vec3<f32>(-1.0e9), vec3<f32>(1.0e9)));
}

fn cell_index(c: vec3<u32>) -> u32 {
    return c.x + grid.dims.x * (c.y + grid.dims.y * c.z);
}

// The distinct cells next to coordinate c (itself included) on an axis of n cells, in the order
// of the offsets -1, 0, +1: (count, first, second, third). Walls drop the cells outside the
// grid. A periodic axis of 3 or more cells wraps; one of 2 cells has both cells once (offsets -1
// and +1 are the same cell), one of 1 cell has its only cell once: no cell is visited twice.
fn axis_cells(c: u32, n: u32) -> vec4<u32> {
    if (grid.periodic != 0u) {
        if (n >= 3u) {
            return vec4<u32>(3u, select(c - 1u, n - 1u, c == 0u), c, select(c + 1u, 0u, c + 1u == n));
        }
        if (n == 2u) {
            return vec4<u32>(2u, 0u, 1u, 0u);
        }
        return vec4<u32>(1u, 0u, 0u, 0u);
    }
    let lo = select(c - 1u, 0u, c == 0u);
    let hi = min(c + 1u, n - 1u);
    return vec4<u32>(hi - lo + 1u, lo, lo + 1u, lo + 2u);
}

// The same cells along x, as at most two runs of consecutive cells (first0, last0, first1,
// last1; an empty run has first > last), in the same order as axis_cells. Consecutive cells of a
// row hold consecutive slots, so one run is one contiguous range of sorted atoms: a search visits
// 9 ranges (3 rows of 3) instead of 27 cells.
fn x_runs(c: u32, n: u32) -> vec4<u32> {
    if (grid.periodic != 0u) {
        if (n >= 3u) {
            if (c == 0u) {
                return vec4<u32>(n - 1u, n - 1u, 0u, 1u);
            }
            if (c == n - 1u) {
                return vec4<u32>(n - 2u, n - 1u, 0u, 0u);
            }
            return vec4<u32>(c - 1u, c + 1u, 1u, 0u);
        }
        return vec4<u32>(0u, n - 1u, 1u, 0u);
    }
    return vec4<u32>(select(c - 1u, 0u, c == 0u), min(c + 1u, n - 1u), 1u, 0u);
}

// The 3 x 3 x 3 block of cells around a position, as the cells of each axis (axis_cells for y
// and z, x_runs for x). A search visits its candidates as 18 ranges of sorted slots: z rows,
// then y rows, then the two x runs, the same order on every call.
struct Block {
    xs: vec4<u32>,
    ys: vec4<u32>,
    zs: vec4<u32>,
}

fn block_of(p: vec3<f32>) -> Block {
    return block_at(cell_coord(p));
}

fn block_at(c: vec3<u32>) -> Block {
    let dims = grid.dims.xyz;
    return Block(x_runs(c.x, dims.x), axis_cells(c.y, dims.y), axis_cells(c.z, dims.z));
}

// The coordinates of cell index i (cell_index's inverse).
fn cell_coord_of(i: u32) -> vec3<u32> {
    let d = grid.dims;
    return vec3<u32>(i % d.x, (i / d.x) % d.y, i / (d.x * d.y));
}

const BLOCK_RANGES: u32 = 18u;

// Range k (0 <= k < BLOCK_RANGES) of the block, as [first slot, end slot); empty where the axis
// has fewer distinct cells or the x run is empty.
fn block_range(b: Block, k: u32) -> vec2<u32> {
    let kz = k / 6u;
    let ky = (k / 2u) % 3u;
    let run = k % 2u;
    let x0 = b.xs[2u * run];
    let x1 = b.xs[2u * run + 1u];
    if (kz >= b.zs.x || ky >= b.ys.x || x0 > x1) {
        return vec2<u32>(0u, 0u);
    }
    let row = (b.zs[1u + kz] * grid.dims.y + b.ys[1u + ky]) * grid.dims.x;
    return vec2<u32>(cell_start[row + x0], cell_start[row + x1 + 1u]);
}
