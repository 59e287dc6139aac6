// grid-scatter-scan: the scan and the scatter of the counting sort in one pass, for grids whose
// cells + 1 entries of cell_start are at most SCATTER_SCAN_CELLS (the host's choice, GridState):
// it saves the clear and the scan passes of a small grid, whose cost is the passes' fixed cost,
// not their work.
// grid-bin has counted the atoms of every cell into cell_count (a buffer of its own here, zero
// before the binning: grid-order zeroes it again after this pass has read it). Every workgroup
// scans all the counts itself, in workgroup memory (each thread adds up its run of consecutive
// counts serially, then the workgroup scans the thread totals with threads_before, as
// grid-scan does), so that no pass has to wait for a scan. Workgroup 0 writes the exclusive scan to
// cell_start (the first slot of every cell, then N), and every thread writes its atom's position
// and index to slot start[cell] + rank, as grid-scatter does.

const SCATTER_SCAN_CELLS: u32 = 3072u;

@group(0) @binding(21) var<storage, read_write> cell_count: array<u32>;

var<workgroup> starts: array<u32, SCATTER_SCAN_CELLS>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let len = min(grid.dims.w + 1u, SCATTER_SCAN_CELLS);
    let per = (len + WG - 1u) / WG;
    let base = local * per;
    var total = 0u;
    for (var k = 0u; k < per; k++) {
        let c = base + k;
        if (c < len) {
            starts[c] = total;
            total = total + cell_count[c];
        }
    }
    let before = threads_before(local, total);
    let first_group = linear_group(wg_id, n_wg) == 0u;
    for (var k = 0u; k < per; k++) {
        let c = base + k;
        if (c < len) {
            let start = starts[c] + before;
            starts[c] = start;
            if (first_group) {
                cell_start[c] = start;
            }
        }
    }
    workgroupBarrier();
    let i = linear_id(wg_id, n_wg, local);
    if (i < grid.n_atoms) {
        unsorted[starts[cell_of[i]] + rank[i]] = vec4<u32>(bitcast<vec3<u32>>(load_pos(i)), i);
    }
}
