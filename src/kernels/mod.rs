//! Host side of every GPU kernel: which WGSL it runs, which resources it binds, and how many
//! workgroups it launches. `shaders/<file>.wgsl` is the GPU face of a kernel and
//! `src/cpu/` holds its f64 twin under the same name.

pub mod pipelines;
pub mod shader;

use shader::{shader, ShaderSpec};

/// Binding slots declared in `shaders/common.wgsl`.
pub mod slot {
    pub const PARAMS: u32 = 0;
    pub const POS: u32 = 1;
    pub const SPEED: u32 = 2;
    pub const VBO: u32 = 3;
    pub const FLAGS: u32 = 4;
    pub const PAIRS: u32 = 5;
    pub const COUNTERS: u32 = 6;
    pub const SCRATCH_A: u32 = 7;
    pub const SCRATCH_B: u32 = 8;
    pub const SPEED_PREV: u32 = 9;
    pub const CONTACTS: u32 = 10;
    pub const CHOICE: u32 = 11;
    pub const FORCE: u32 = 12;
    pub const EPOT: u32 = 13;
    pub const PARTIALS: u32 = 14;
    /// The same buffer as EPOT, declared atomic by lj-v2.
    pub const EPOT_ATOMIC: u32 = 15;
}

/// Every kernel atoms-bench can dispatch.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum KernelId {
    UpdatePosition,
    UpdatePositionAtom,
    Border,
    Gravity,
    MoveVertices,
    Eating,
    Freeze,
    CollisionV1,
    CollisionV2,
    CollisionV3,
    CollisionGrid,
    ContactSelect,
    ElasticRotation,
    ElasticProjection,
    LjV1,
    LjV1x2,
    LjV2Native,
    LjV2Cas,
    LjCell,
    LjVerlet,
    LjKick,
    Drift,
    EnergyReduce,
    CalibFma,
    CalibCopy,
}

/// Bits of `PipelineKey::options`, mapped to the WGSL overrides of `KernelId::overrides`.
pub mod options {
    pub const CUTOFF: u32 = 1;
    pub const PERIODIC: u32 = 2;
    pub const ENERGY: u32 = 4;
    pub const ATTRACTION_ONLY: u32 = 8;
    /// Detection fills the per-atom contact lists (needed by the elastic responses only).
    pub const CONTACTS: u32 = 16;
}

/// How many threads a kernel launches, in terms of the state it runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// One per atom.
    Atoms,
    /// One per float of the padded SoA buffer: 3 * round_n.
    SoaFloats,
    /// One per float of the vertex buffer: 3 * vertices_per_atom * N.
    VertexFloats,
    /// One per vertex: vertices_per_atom * N.
    Vertices,
    /// ceil(N / 2): collision-v2's balanced row pairs.
    HalfRows,
    /// One workgroup per pair of tiles (ti <= tj): T(T+1)/2 workgroups of WG threads.
    TilePairs,
}

impl KernelId {
    pub const ALL: [KernelId; 25] = [
        KernelId::UpdatePosition,
        KernelId::UpdatePositionAtom,
        KernelId::Border,
        KernelId::Gravity,
        KernelId::MoveVertices,
        KernelId::Eating,
        KernelId::Freeze,
        KernelId::CollisionV1,
        KernelId::CollisionV2,
        KernelId::CollisionV3,
        KernelId::CollisionGrid,
        KernelId::ContactSelect,
        KernelId::ElasticRotation,
        KernelId::ElasticProjection,
        KernelId::LjV1,
        KernelId::LjV1x2,
        KernelId::LjV2Native,
        KernelId::LjV2Cas,
        KernelId::LjCell,
        KernelId::LjVerlet,
        KernelId::LjKick,
        KernelId::Drift,
        KernelId::EnergyReduce,
        KernelId::CalibFma,
        KernelId::CalibCopy,
    ];

    pub fn name(self) -> &'static str {
        match self {
            KernelId::UpdatePosition => "update-position",
            KernelId::UpdatePositionAtom => "update-position-atom",
            KernelId::Border => "border",
            KernelId::Gravity => "gravity",
            KernelId::MoveVertices => "move-vertices",
            KernelId::Eating => "eating",
            KernelId::Freeze => "freeze",
            KernelId::CollisionV1 => "collision-v1",
            KernelId::CollisionV2 => "collision-v2",
            KernelId::CollisionV3 => "collision-v3",
            KernelId::CollisionGrid => "collision-grid",
            KernelId::ContactSelect => "contact-select",
            KernelId::ElasticRotation => "elastic-rotation",
            KernelId::ElasticProjection => "elastic-projection",
            KernelId::LjV1 => "lj-v1",
            KernelId::LjV1x2 => "lj-v1-x2",
            KernelId::LjV2Native => "lj-v2-native",
            KernelId::LjV2Cas => "lj-v2-cas",
            KernelId::LjCell => "lj-cell",
            KernelId::LjVerlet => "lj-verlet",
            KernelId::LjKick => "lj-kick",
            KernelId::Drift => "drift",
            KernelId::EnergyReduce => "energy-reduce",
            KernelId::CalibFma => "calib-fma",
            KernelId::CalibCopy => "calib-copy",
        }
    }

    pub fn from_name(name: &str) -> Option<KernelId> {
        KernelId::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn family(self) -> &'static str {
        match self {
            KernelId::CollisionV1 | KernelId::CollisionV2 | KernelId::CollisionV3 => "collision",
            KernelId::CollisionGrid | KernelId::LjCell | KernelId::LjVerlet => "grid",
            KernelId::Freeze
            | KernelId::ContactSelect
            | KernelId::ElasticRotation
            | KernelId::ElasticProjection => "response",
            KernelId::CalibFma | KernelId::CalibCopy => "calibration",

            KernelId::LjV1 | KernelId::LjV1x2 | KernelId::LjV2Native | KernelId::LjV2Cas => "lj",
            KernelId::LjKick | KernelId::Drift | KernelId::EnergyReduce => "integrator",
            _ => "per-atom",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            KernelId::UpdatePosition => "pos += speed; one thread per SoA float",
            KernelId::UpdatePositionAtom => "pos += speed; one thread per atom (the other thread shape, for comparison)",
            KernelId::Border => "bounce off the walls when near AND approaching; one thread per atom",
            KernelId::Gravity => "vy -= g; one thread per atom",
            KernelId::MoveVertices => "add each atom's displacement to its sphere's vertices; one thread per float",
            KernelId::Eating => "the assignment's demo: even atoms' hemispheres move +-y, flipping every 9 steps",
            KernelId::Freeze => "collision response: flagged atoms stop (speed := 0)",
            KernelId::CollisionV1 => "detection, N threads, thread i tests j > i",
            KernelId::CollisionV2 => "detection, ceil(N/2) threads, rows i and N-1-i",
            KernelId::CollisionV3 => "detection, workgroup tiles in shared memory, one workgroup per tile pair",
            KernelId::CollisionGrid => "detection through a uniform grid of cells >= 2r (counting sort on an own prefix scan, 27-cell search)",
            KernelId::LjCell => "Lennard-Jones within the cutoff through a uniform grid of cells >= rc (cell lists)",
            KernelId::LjVerlet => "Lennard-Jones within the cutoff over a Verlet neighbour list (rc + skin), rebuilt on the GPU when an atom has moved skin/2",
            KernelId::ContactSelect => "response: one matching round of the sequential contact scheme (pick the smallest approaching pair)",
            KernelId::ElasticRotation => "response: elastic exchange by the assignment's rotation matrix, per-atom contact lists",
            KernelId::ElasticProjection => "response: elastic exchange by projection on the line of centres, per-atom contact lists",
            KernelId::LjV1 => "Lennard-Jones, all N(N-1) interactions, one thread per atom, tiles in workgroup memory",
            KernelId::LjV1x2 => "Lennard-Jones, all N(N-1) interactions, two atoms per thread (register blocking), tiles in workgroup memory",
            KernelId::LjV2Native => "Lennard-Jones, symmetric N(N-1)/2, tile pairs, native f32 atomicAdd",
            KernelId::LjV2Cas => "Lennard-Jones, symmetric N(N-1)/2, tile pairs, compare-exchange loop on u32 bits",
            KernelId::LjKick => "integrator: speed += force * kick (Verlet half kick, or the assignment's k)",
            KernelId::Drift => "integrator: pos += speed * dt, periodic wrap when the box is periodic",
            KernelId::EnergyReduce => "per-workgroup sums of kinetic and potential energy (host adds them in f64)",
            KernelId::CalibFma => "calibration: f32 FMA issue rate (the compute ceiling, and the reference of compare)",
            KernelId::CalibCopy => "calibration: copy bandwidth (the memory ceiling)",
        }
    }

    pub fn shader(self) -> ShaderSpec {
        match self {
            KernelId::UpdatePosition => shader!("update_position", ["common"]),
            KernelId::UpdatePositionAtom => shader!("update_position_atom", ["common"]),
            KernelId::Border => shader!("border", ["common"]),
            KernelId::Gravity => shader!("gravity", ["common"]),
            KernelId::MoveVertices => shader!("move_vertices", ["common"]),
            KernelId::Eating => shader!("eating", ["common"]),
            KernelId::Freeze => shader!("freeze", ["common"]),
            KernelId::CollisionV1 => shader!("collision_v1", ["common", "pair_test"]),
            KernelId::CollisionV2 => shader!("collision_v2", ["common", "pair_test"]),
            KernelId::CollisionV3 => shader!("collision_v3", ["common", "pair_test", "tiles"]),
            // The grid kernels are several passes (src/grid/); this is their search kernel.
            KernelId::CollisionGrid => {
                shader!("grid_collision", ["common", "pair_test", "grid_common"])
            }
            KernelId::LjCell => shader!(
                "grid_lj",
                [
                    "common",
                    "lj_common",
                    "lj_force_plain",
                    "lj_store",
                    "grid_common"
                ]
            ),
            // Several dispatches (src/grid/verlet.rs); this is the force kernel.
            KernelId::LjVerlet => shader!(
                "lj_verlet",
                [
                    "common",
                    "lj_common",
                    "lj_force_plain",
                    "lj_store",
                    "grid_common",
                    "verlet_common"
                ]
            ),
            KernelId::ContactSelect => shader!("contact_select", ["common", "contacts"]),
            KernelId::ElasticRotation => {
                shader!("elastic_rotation", ["common", "contacts", "elastic_common"])
            }
            KernelId::ElasticProjection => shader!(
                "elastic_projection",
                ["common", "contacts", "elastic_common"]
            ),
            KernelId::LjV1 => shader!(
                "lj_v1",
                ["common", "lj_common", "lj_force_plain", "lj_store"]
            ),
            KernelId::LjV1x2 => shader!(
                "lj_v1_x2",
                ["common", "lj_common", "lj_force_plain", "lj_store"]
            ),
            KernelId::LjV2Native => {
                shader!(
                    "lj_v2_native",
                    ["common", "lj_common", "tiles", "lj_v2_common"]
                )
            }
            KernelId::LjV2Cas => shader!(
                "lj_v2_cas",
                ["common", "lj_common", "tiles", "lj_v2_common"]
            ),
            KernelId::LjKick => shader!("lj_kick", ["common", "lj_force_plain"]),
            KernelId::Drift => shader!("drift", ["common"]),
            KernelId::EnergyReduce => shader!("energy_reduce", ["common"]),
            KernelId::CalibFma => shader!("calib_fma", ["common"]),
            KernelId::CalibCopy => shader!("calib_copy", ["common"]),
        }
    }

    /// The binding slots the kernel's entry point uses (the automatic layout has exactly these).
    pub fn bindings(self) -> &'static [u32] {
        use slot::*;
        match self {
            KernelId::UpdatePosition | KernelId::UpdatePositionAtom => &[PARAMS, POS, SPEED],
            KernelId::Border => &[PARAMS, POS, SPEED],
            KernelId::Gravity => &[PARAMS, SPEED],
            KernelId::MoveVertices => &[PARAMS, SPEED, VBO],
            KernelId::Eating => &[PARAMS, VBO],
            KernelId::Freeze => &[PARAMS, SPEED, FLAGS],
            KernelId::CollisionV1 | KernelId::CollisionV2 | KernelId::CollisionV3 => {
                &[PARAMS, POS, FLAGS, PAIRS, COUNTERS, CONTACTS]
            }
            KernelId::CollisionGrid => &[PARAMS, POS, FLAGS, PAIRS, COUNTERS, CONTACTS],
            KernelId::LjCell => &[PARAMS, POS, FORCE, EPOT],
            KernelId::LjVerlet => &[PARAMS, POS, FORCE, EPOT],
            KernelId::ContactSelect => &[PARAMS, POS, FLAGS, SPEED_PREV, CONTACTS, CHOICE],
            KernelId::ElasticRotation | KernelId::ElasticProjection => {
                &[PARAMS, POS, SPEED, FLAGS, SPEED_PREV, CONTACTS, CHOICE]
            }
            KernelId::LjV1 | KernelId::LjV1x2 => &[PARAMS, POS, FORCE, EPOT],
            KernelId::LjV2Native | KernelId::LjV2Cas => &[PARAMS, POS, FORCE, EPOT_ATOMIC],
            KernelId::LjKick => &[PARAMS, SPEED, FORCE],
            KernelId::Drift => &[PARAMS, POS, SPEED],
            KernelId::EnergyReduce => &[PARAMS, SPEED, EPOT, PARTIALS],
            KernelId::CalibFma => &[PARAMS, SCRATCH_A],
            KernelId::CalibCopy => &[PARAMS, SCRATCH_A, SCRATCH_B],
        }
    }

    pub fn threads(self) -> Threads {
        match self {
            KernelId::UpdatePosition => Threads::SoaFloats,
            KernelId::MoveVertices => Threads::VertexFloats,
            KernelId::Eating => Threads::Vertices,
            KernelId::CollisionV2 => Threads::HalfRows,
            KernelId::CollisionV3 | KernelId::LjV2Native | KernelId::LjV2Cas => Threads::TilePairs,
            KernelId::LjKick => Threads::SoaFloats,
            _ => Threads::Atoms,
        }
    }

    /// Whether the kernel reads `speed_prev`, which is refreshed from `speed` before its pass.
    pub fn needs_speed_snapshot(self) -> bool {
        matches!(
            self,
            KernelId::ContactSelect | KernelId::ElasticRotation | KernelId::ElasticProjection
        )
    }

    /// Bytes of workgroup memory one workgroup of `wg` threads uses.
    pub fn workgroup_bytes(self, wg: u32) -> u32 {
        match self {
            KernelId::CollisionV3 | KernelId::LjV1 | KernelId::LjV1x2 | KernelId::EnergyReduce => {
                16 * wg
            }
            KernelId::LjV2Native | KernelId::LjV2Cas => 32 * wg,
            _ => 0,
        }
    }

    /// Whether `unchecked` (trusted) shader modules may be used: only kernels whose indexing
    /// the contract tests cover at odd sizes and tile edges.
    pub fn allows_unchecked(self) -> bool {
        matches!(
            self,
            KernelId::CollisionV1
                | KernelId::CollisionV2
                | KernelId::CollisionV3
                | KernelId::CollisionGrid
                | KernelId::LjV1
                | KernelId::LjV1x2
                | KernelId::LjV2Native
                | KernelId::LjV2Cas
                | KernelId::LjCell
                | KernelId::LjVerlet
        )
    }

    /// Pipeline-override options (beyond WG) the kernel's WGSL declares, as (name, bit in
    /// `PipelineKey::options`).
    pub fn overrides(self) -> &'static [(&'static str, u32)] {
        match self {
            KernelId::LjV1 | KernelId::LjV1x2 | KernelId::LjV2Native | KernelId::LjV2Cas => &[
                ("USE_CUTOFF", options::CUTOFF),
                ("PERIODIC", options::PERIODIC),
                ("WITH_ENERGY", options::ENERGY),
                ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
            ],
            KernelId::Drift => &[("PERIODIC", options::PERIODIC)],
            KernelId::CollisionV1 | KernelId::CollisionV2 | KernelId::CollisionV3 => {
                &[("RECORD_CONTACTS", options::CONTACTS)]
            }
            KernelId::LjCell | KernelId::LjVerlet => &[
                ("PERIODIC", options::PERIODIC),
                ("WITH_ENERGY", options::ENERGY),
                ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
            ],
            _ => &[],
        }
    }

    /// Whether the kernel runs through the cell lists of `src/grid/` (several passes).
    pub fn is_grid(self) -> bool {
        matches!(self, KernelId::CollisionGrid | KernelId::LjCell)
    }

    /// Whether the kernel runs over the Verlet neighbour list of `src/grid/verlet.rs`.
    pub fn is_verlet(self) -> bool {
        self == KernelId::LjVerlet
    }

    /// Whether the kernel finds colliding pairs (feeds the collision responses).
    pub fn is_detection(self) -> bool {
        matches!(
            self,
            KernelId::CollisionV1
                | KernelId::CollisionV2
                | KernelId::CollisionV3
                | KernelId::CollisionGrid
        )
    }

    /// Whether the kernel computes Lennard-Jones forces.
    pub fn is_lj_force(self) -> bool {
        matches!(
            self,
            KernelId::LjV1
                | KernelId::LjV1x2
                | KernelId::LjV2Native
                | KernelId::LjV2Cas
                | KernelId::LjCell
                | KernelId::LjVerlet
        )
    }

    /// Whether the kernel accumulates into the force buffer with atomics (it must be cleared first).
    pub fn accumulates_forces(self) -> bool {
        matches!(self, KernelId::LjV2Native | KernelId::LjV2Cas)
    }

    /// Number of workgroups for a state of `n_atoms` atoms (`round_n` padded) at size `wg`.
    pub fn workgroups(self, n_atoms: u32, round_n: u32, vpa: u32, wg: u32) -> u64 {
        let wg = wg as u64;
        let n = n_atoms as u64;
        let threads = match self.threads() {
            Threads::Atoms if matches!(self, KernelId::LjV1 | KernelId::EnergyReduce) => {
                return n.div_ceil(wg).max(1)
            }
            Threads::Atoms if self == KernelId::LjV1x2 => return n.div_ceil(2 * wg).max(1),
            Threads::Atoms => n,
            Threads::SoaFloats => 3 * round_n as u64,
            Threads::VertexFloats => 3 * vpa as u64 * n,
            Threads::Vertices => vpa as u64 * n,
            Threads::HalfRows => n.div_ceil(2),
            Threads::TilePairs => {
                let t = n.div_ceil(wg);
                return t * (t + 1) / 2;
            }
        };
        threads.div_ceil(wg)
    }
}

/// Parses a kernel list: `collision-v1,v2,v3` means collision-v1, collision-v2, collision-v3
/// (a bare `vK` continues the family of the name before it).
pub fn parse_kernel_list(list: &str) -> Result<Vec<KernelId>, String> {
    let mut out = Vec::new();
    let mut family: Option<String> = None;
    for raw in list.split(',') {
        let item = raw.trim();
        if item.is_empty() {
            return Err(format!("empty kernel name in list {list:?}"));
        }
        // `v2` or `v2-cas`: a version (and variant) of the family named before it.
        let version = item
            .strip_prefix('v')
            .map(|rest| rest.split('-').next().unwrap_or(""));
        let is_bare_version =
            version.is_some_and(|v| !v.is_empty() && v.chars().all(|c| c.is_ascii_digit()));
        let full = if is_bare_version {
            match &family {
                Some(f) => format!("{f}-{item}"),
                None => {
                    return Err(format!(
                        "{item:?} in {list:?} has no family before it; write e.g. collision-{item}"
                    ))
                }
            }
        } else {
            item.to_string()
        };
        let id = KernelId::from_name(&full).ok_or_else(|| {
            format!(
                "unknown kernel {full:?}; known kernels: {}",
                KernelId::ALL.map(|k| k.name()).join(", ")
            )
        })?;
        // The family is the name before its `-vK` part: collision-v3 -> collision, lj-v2-cas -> lj.
        if let Some(pos) = full.find("-v") {
            if full[pos + 2..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
            {
                family = Some(full[..pos].to_string());
            }
        }
        if !out.contains(&id) {
            out.push(id);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_lists_continue_the_family() {
        assert_eq!(
            parse_kernel_list("collision-v1,v2,v3").unwrap(),
            vec![
                KernelId::CollisionV1,
                KernelId::CollisionV2,
                KernelId::CollisionV3
            ]
        );
        assert_eq!(
            parse_kernel_list("lj-v1,v2-native,v2-cas,collision-v3").unwrap(),
            vec![
                KernelId::LjV1,
                KernelId::LjV2Native,
                KernelId::LjV2Cas,
                KernelId::CollisionV3
            ]
        );
        assert!(parse_kernel_list("v2").unwrap_err().contains("no family"));
        assert!(parse_kernel_list("collision-v9")
            .unwrap_err()
            .contains("collision-v9"));
        assert!(parse_kernel_list("collision-v1,,v2").is_err());
    }
}
