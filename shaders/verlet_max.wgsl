// Shared by verlet-sort and verlet-build, after verlet_common.wgsl: a workgroup's largest
// value raised into a word of ctl.

var<workgroup> wg_max: atomic<u32>;

// Raises ctl[word] to the largest v of the workgroup with one global atomic a workgroup, not one
// a thread on a single word. Every thread of the workgroup calls it, in uniform control flow.
// The pipelines do not zero workgroup memory, so thread 0 does.
fn workgroup_max_into(word: u32, v: u32, local: u32) {
    if (local == 0u) {
        atomicStore(&wg_max, 0u);
    }
    workgroupBarrier();
    atomicMax(&wg_max, v);
    workgroupBarrier();
    if (local == 0u) {
        let m = atomicLoad(&wg_max);
        if (m > 0u) {
            atomicMax(&ctl[word], m);
        }
    }
}
