// grid-order: makes the sorted order deterministic and reorders positions by cell. One thread
// per slot s takes the atom i (with its position) that the scatter put there, and counts the
// atoms of i's cell with a smaller index: that count is i's place in its cell when the cell is
// sorted by index, so slot cell_start[cell] + count gets atom i in sorted_index, and its
// position (length units, w = 1) in sorted_pos. The result depends only on the positions, not
// on which thread won an atomic. The count costs one pass over the cell per atom, O(k^2) per
// cell of k atoms, which is cheaper than the 27-cell search that follows (it touches 27 cells
// of about k atoms each).

// CLEAR_COUNTS (grids sorted by grid-scatter-scan, whose counts have a buffer of their own):
// the threads also zero every cell's count, ready for the next binning, in place of a clear pass.
override CLEAR_COUNTS: bool = false;
// FOLD_IMAGES (periodic Lennard-Jones): sorted_pos holds each atom's image in the cell it was
// binned in, moved by whole box lengths (cell_coord wraps the integer coordinate, so an atom at
// or past the box's upper face is binned in the first cell): the search then finds every
// neighbour's image with one shift per range, within rounding of the cells it assumes.
override FOLD_IMAGES: bool = false;

@group(0) @binding(21) var<storage, read_write> cell_count: array<u32>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let s = linear_id(wg_id, n_wg, local);
    if (s >= grid.n_atoms) {
        return;
    }
    if (CLEAR_COUNTS) {
        for (var k = s; k <= grid.dims.w; k += grid.n_atoms) {
            cell_count[k] = 0u;
        }
    }
    let atom = unsorted[s];
    let i = atom.w;
    var p = bitcast<vec3<f32>>(atom.xyz);
    // grid-bin's cell of the atom: the same function of the same bits (cell_coord decides a
    // coordinate that is not finite on its bits, which no compiler may assume away).
    let cell = cell_coord(p);
    let c = cell_index(cell);
    let first = cell_start[c];
    let end = cell_start[c + 1u];
    var before = 0u;
    for (var t = first; t < end; t++) {
        before = before + select(0u, 1u, unsorted[t].w < i);
    }
    let slot = first + before;
    sorted_index[slot] = i;
    if (FOLD_IMAGES) {
        // A periodic grid's cell_coord is the unwrapped coordinate less whole box lengths.
        let wraps = (unwrapped_cell(p) - vec3<i32>(cell)) / vec3<i32>(grid.dims.xyz);
        p = p - vec3<f32>(wraps) * params.box_len.xyz;
    }
    sorted_pos[slot] = vec4<f32>(p, 1.0);
}
