// Shared by grid-scan and grid-scatter-scan: the exclusive prefix sum of the workgroup's thread
// totals, in workgroup memory (Hillis-Steele: log2(WG) rounds, correct for any WG, power of two
// or not).

var<workgroup> partial: array<u32, WG>;

// The sum of the totals of the threads before thread `local`. Every thread of the workgroup
// must call it, in uniform control flow: it has barriers, and ends with one.
fn threads_before(local: u32, total: u32) -> u32 {
    partial[local] = total;
    for (var off = 1u; off < WG; off = off * 2u) {
        workgroupBarrier();
        var v = partial[local];
        if (local >= off) {
            v = v + partial[local - off];
        }
        workgroupBarrier();
        partial[local] = v;
    }
    workgroupBarrier();
    // partial[local] is now the inclusive scan of the thread totals.
    return partial[local] - total;
}
