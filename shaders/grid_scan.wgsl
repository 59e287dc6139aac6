// grid-scan: the first half of one level of the exclusive prefix scan (our own, used by the
// counting sort to turn per-cell atom counts into the first slot of every cell). The array
// scan_data of scan.len u32 values is cut into blocks of WG * SCAN_ITEMS elements, one
// workgroup per block. Thread l owns the SCAN_ITEMS consecutive elements starting at
// (block * WG + l) * SCAN_ITEMS: it adds them up serially, keeping each element's exclusive
// prefix within the thread; the workgroup then scans the WG thread totals in workgroup memory
// (threads_before, workgroup_scan.wgsl); each element gets
// its thread's prefix added and is written back in place. The block's total goes to
// scan_sums[block]. The host scans scan_sums the same way (recursively, until one block is
// left) and grid-scan-add adds the scanned block sums back, so any length works. Elements past
// scan.len read as 0 and are not written.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let block = linear_group(wg_id, n_wg);
    // Whole workgroups past the last block leave together, before any barrier.
    if (block >= scan.n_blocks) {
        return;
    }
    let base = (block * WG + local) * SCAN_ITEMS;
    var prefix: array<u32, SCAN_ITEMS>;
    var total = 0u;
    for (var k = 0u; k < SCAN_ITEMS; k++) {
        let idx = base + k;
        var x = 0u;
        if (idx < scan.len) {
            x = scan_data[idx];
        }
        prefix[k] = total;
        total = total + x;
    }
    let before = threads_before(local, total);
    for (var k = 0u; k < SCAN_ITEMS; k++) {
        let idx = base + k;
        if (idx < scan.len) {
            scan_data[idx] = prefix[k] + before;
        }
    }
    if (local == WG - 1u) {
        scan_sums[block] = before + total;
    }
}
