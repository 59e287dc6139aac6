// grid-scan-add: the second half of one level of the exclusive prefix scan. Once the block
// totals in scan_sums have been scanned (exclusively) by the level above, scan_sums[block] is
// the sum of all elements before the block, and every element of the block gets it added.
// The thread and element layout is grid-scan's: thread l of block b owns the SCAN_ITEMS
// elements from (b * WG + l) * SCAN_ITEMS on.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let block = linear_group(wg_id, n_wg);
    if (block >= scan.n_blocks || block == 0u) {
        return;
    }
    let add = scan_sums[block];
    let base = (block * WG + local) * SCAN_ITEMS;
    for (var k = 0u; k < SCAN_ITEMS; k++) {
        let idx = base + k;
        if (idx < scan.len) {
            scan_data[idx] = scan_data[idx] + add;
        }
    }
}
