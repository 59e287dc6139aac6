// Shared by the Verlet neighbour-list kernels (verlet_*.wgsl and lj_verlet.wgsl, see
// src/grid/verlet.rs). It follows grid_common.wgsl, whose uniform `grid` describes the list's
// own cells (at least rc + skin wide) and whose cell_coord / axis_cells they use.
//
// One call: the host clears ctl[CTL_REBUILD]; verlet-check sets it when any atom has moved more
// than skin / 2 since the last build (or no list was built yet); verlet-clear, verlet-bin,
// verlet-sort and verlet-build do their work only when it is set (otherwise their threads do
// none, but for the barriers of verlet-sort's and verlet-build's workgroup maximum); and
// lj-verlet sums the forces over the list. Two atoms that have each moved less than skin / 2
// are less than rc + skin apart at the build if they are less than rc apart now, so the list
// holds every pair within the cutoff until the next rebuild.

struct VerletParams {
    // (rc + skin)^2: the pairs closer than this at a build go into the list.
    list_range2: f32,
    // (skin / 2)^2: an atom further than this from its position at the last build asks for a
    // rebuild.
    half_skin2: f32,
    // Slots per cell in vcell_atoms.
    cell_capacity: u32,
    // Distance between neighbour k and k + 1 of one atom in nbr (the atom count): the list is
    // column-major, nbr[k * stride + i], so neighbouring threads read neighbouring words.
    stride: u32,
}

// Neighbours kept per atom; the host mirrors it (src/grid/verlet.rs, checked by a naga test).
const NBR_CAPACITY: u32 = 128u;

// Words of ctl.
// Set by verlet-check in this call: the list is rebuilt. The host clears it before each call.
const CTL_REBUILD: u32 = 0u;
// Builds so far.
const CTL_BUILDS: u32 = 1u;
// Atoms that found their cell full (their pairs are missing from the list: an error).
const CTL_CELL_OVERFLOW: u32 = 2u;
// Neighbours that found their atom's list full (missing pairs: an error).
const CTL_LIST_OVERFLOW: u32 = 3u;
// 0 until the first build.
const CTL_VALID: u32 = 4u;
// The largest neighbour count seen at a build (before truncation).
const CTL_MAX_COUNT: u32 = 5u;
// The most atoms binned into one cell at a build (before truncation).
const CTL_MAX_CELL: u32 = 6u;

@group(0) @binding(27) var<uniform> verlet: VerletParams;
@group(0) @binding(28) var<storage, read_write> ctl: array<atomic<u32>>;
// Per cell of the list's grid: its atom count, and its atoms (cell_capacity slots each), each
// as its position's bits and its index (w): in arrival order after verlet-bin, which depends on
// scheduling, and by index after verlet-sort. verlet-build reads the candidates' positions from
// here, a cell's atoms side by side, instead of gathering them by index.
@group(0) @binding(29) var<storage, read_write> vcell_count: array<atomic<u32>>;
@group(0) @binding(30) var<storage, read_write> vcell_atoms: array<vec4<u32>>;
// Per atom: its neighbours (column-major, see stride) in the order verlet-build visits them, a
// function of the positions alone; their count; and its position at the last build (xyz; w
// unused).
@group(0) @binding(31) var<storage, read_write> nbr: array<u32>;
@group(0) @binding(32) var<storage, read_write> nbr_count: array<u32>;
@group(0) @binding(33) var<storage, read_write> ref_pos: array<vec4<f32>>;

fn rebuild_wanted() -> bool {
    return atomicLoad(&ctl[CTL_REBUILD]) != 0u;
}
