//! Host side of every GPU kernel: which WGSL it runs, which resources it binds, and how many
//! workgroups it launches. `shaders/<file>.wgsl` is the GPU face of a kernel and
//! `src/cpu/` holds its f64 twin under the same name.

mod facts;
pub mod pipelines;

pub use facts::*;

use crate::gpu::shader::{shader, ShaderSpec};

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
    CollisionV3x2,
    CollisionV1Tiled,
    CollisionV1Reversed,
    CollisionV3Untiled,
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

use crate::cpu::elastic::Method;
use crate::gpu::shader::options;
use crate::gpu::shader::slot::*;

/// The most slots in one chunk of a staged tile (the `CHUNK` of collision_v3.wgsl; v3-x2 uses 4,
/// which divides it).
pub const TILE_CHUNK: u32 = 8;

const LJ_OVERRIDES: &[(&str, u32)] = &[
    ("USE_CUTOFF", options::CUTOFF),
    ("PERIODIC", options::PERIODIC),
    ("WITH_ENERGY", options::ENERGY),
    ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
];
const VERLET_LJ_OVERRIDES: &[(&str, u32)] = &[
    ("PERIODIC", options::PERIODIC),
    ("WITH_ENERGY", options::ENERGY),
    ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
    // Taken by verlet-check (verlet_check.wgsl), not by the force pass.
    ("KICK_DRIFT", options::KICK_DRIFT),
];
const CELL_LJ_OVERRIDES: &[(&str, u32)] = &[
    ("PERIODIC", options::PERIODIC),
    ("WITH_ENERGY", options::ENERGY),
    ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
    ("KICK_DRIFT", options::KICK_DRIFT),
];
const DETECTION_OVERRIDES: &[(&str, u32)] = &[
    ("RECORD_CONTACTS", options::CONTACTS),
    ("SKIP_PAIRS", options::NO_PAIR_LIST),
];
const DETECTION_BINDINGS: &[u32] = &[PARAMS, POS, FLAGS, PAIRS, COUNTERS, CONTACTS];
const LJ_BINDINGS: &[u32] = &[PARAMS, POS, FORCE, EPOT];

/// A row with the common defaults: one pass, one thread per atom, checked modules only.
const fn row(
    id: KernelId,
    name: &'static str,
    family: Family,
    description: &'static str,
    shader: ShaderSpec,
    bindings: &'static [u32],
) -> KernelFacts {
    KernelFacts {
        id,
        name,
        family,
        description,
        shader,
        bindings,
        threads: Threads::Atoms,
        workgroup_bytes_per_thread: 0,
        allows_unchecked: false,
        overrides: &[],
        role: Role::Plain,
        passes: Passes::One,
        accumulates_forces: false,
        needs_speed_snapshot: false,
        work: Work::atoms(),
        twin: Twin::Missing,
    }
}

/// A detection kernel: its pair set is checked against the twin's, it may record contacts.
const fn detection(
    id: KernelId,
    name: &'static str,
    family: Family,
    description: &'static str,
    shader: ShaderSpec,
) -> KernelFacts {
    KernelFacts {
        twin: Twin::PairSet,
        work: Work::PairTests,
        allows_unchecked: true,
        overrides: DETECTION_OVERRIDES,
        role: Role::Detection,
        ..row(id, name, family, description, shader, DETECTION_BINDINGS)
    }
}

/// A Lennard-Jones force kernel: its forces are checked against the f64 twin.
const fn lj_force(
    id: KernelId,
    name: &'static str,
    family: Family,
    description: &'static str,
    shader: ShaderSpec,
    bindings: &'static [u32],
) -> KernelFacts {
    KernelFacts {
        twin: Twin::LjForces,
        work: Work::PairInteractions,
        allows_unchecked: true,
        overrides: LJ_OVERRIDES,
        role: Role::LjForce,
        ..row(id, name, family, description, shader, bindings)
    }
}

/// One row per kernel, in [`KernelId`] order (a test checks the order).
pub const KERNELS: &[KernelFacts] = &[
    KernelFacts {
        twin: Twin::UpdatePosition,
        work: Work::atoms_moving(36.0),
        threads: Threads::SoaFloats,
        ..row(KernelId::UpdatePosition, "update-position", Family::PerAtom,
            "pos += speed; one thread per SoA float",
            shader!("update_position", ["common"]), &[PARAMS, POS, SPEED])
    },
    KernelFacts {
        twin: Twin::UpdatePosition,
        work: Work::atoms_moving(36.0),
        ..row(KernelId::UpdatePositionAtom, "update-position-atom", Family::PerAtom,
        "pos += speed; one thread per atom (the other thread shape, for comparison)",
        shader!("update_position_atom", ["common"]), &[PARAMS, POS, SPEED])
    },
    KernelFacts {
        twin: Twin::Border,
        // Reads pos and speed; writes only the speeds of atoms at a wall and moving toward it,
        // which are too few to count.
        work: Work::atoms_moving(24.0),
        ..row(KernelId::Border, "border", Family::PerAtom,
        "bounce off the walls when near AND approaching; one thread per atom",
        shader!("border", ["common"]), &[PARAMS, POS, SPEED])
    },
    KernelFacts {
        twin: Twin::Gravity,
        work: Work::atoms_moving(8.0),
        threads: Threads::AtomsPerThread(4),
        ..row(KernelId::Gravity, "gravity", Family::PerAtom, "vy -= g; four atoms a thread",
        shader!("gravity", ["common"]), &[PARAMS, SPEED])
    },
    KernelFacts {
        twin: Twin::MoveVertices,
        work: Work::AtomSteps { bytes: Some((12.0, 24.0)) },
        threads: Threads::VertexFloats,
        ..row(KernelId::MoveVertices, "move-vertices", Family::PerAtom,
            "add each atom's displacement to its sphere's vertices; one thread per float",
            shader!("move_vertices", ["common"]), &[PARAMS, SPEED, VBO])
    },
    KernelFacts {
        twin: Twin::Eating,
        work: Work::AtomSteps { bytes: Some((0.0, 12.0)) },
        threads: Threads::Vertices,
        ..row(KernelId::Eating, "eating", Family::PerAtom,
            "the assignment's demo: even atoms' hemispheres move +-y, flipping every 9 steps",
            shader!("eating", ["common"]), &[PARAMS, VBO])
    },
    KernelFacts {
        twin: Twin::Freeze,
        work: Work::atoms_moving(4.0),
        ..row(KernelId::Freeze, "freeze", Family::Response,
        "collision response: flagged atoms stop (speed := 0)",
        shader!("freeze", ["common"]), &[PARAMS, SPEED, FLAGS])
    },
    detection(KernelId::CollisionV1, "collision-v1", Family::Collision,
        "detection, N threads, thread i tests j > i",
        shader!("collision_v1", ["common", "pair_test"])),
    KernelFacts {
        threads: Threads::HalfRows,
        ..detection(KernelId::CollisionV2, "collision-v2", Family::Collision,
            "detection, ceil(N/2) threads, rows i and N-1-i",
            shader!("collision_v2", ["common", "pair_test"]))
    },
    KernelFacts {
        threads: Threads::TilePairs { atoms_per_thread: 1 },
        workgroup_bytes_per_thread: 16,
        ..detection(KernelId::CollisionV3, "collision-v3", Family::Collision,
            "detection, workgroup tiles in shared memory, one workgroup per tile pair",
            shader!("collision_v3", ["common", "pair_test", "tiles"]))
    },
    KernelFacts {
        threads: Threads::TilePairs { atoms_per_thread: 2 },
        workgroup_bytes_per_thread: 32,
        ..detection(KernelId::CollisionV3x2, "collision-v3-x2", Family::Collision,
            "detection, collision-v3's tile pairs with two atoms per thread (tiles of 2 WG atoms)",
            shader!("collision_v3_x2", ["common", "pair_test", "tiles"]))
    },
    KernelFacts {
        workgroup_bytes_per_thread: 16,
        ..detection(KernelId::CollisionV1Tiled, "collision-v1-tiled", Family::Collision,
            "ablation: v1's launch (one thread per atom, unbalanced rows) with v3's tiles in workgroup memory",
            shader!("collision_v1_tiled", ["common", "pair_test"]))
    },
    detection(KernelId::CollisionV1Reversed, "collision-v1-reversed", Family::Collision,
        "experiment: v1 with its rows in the opposite order, the shortest rows in the first workgroups",
        shader!("collision_v1_reversed", ["common", "pair_test"])),
    KernelFacts {
        threads: Threads::TilePairs { atoms_per_thread: 1 },
        ..detection(KernelId::CollisionV3Untiled, "collision-v3-untiled", Family::Collision,
            "ablation: v3's launch (one workgroup per tile pair) with every position read from global memory",
            shader!("collision_v3_untiled", ["common", "pair_test", "tiles"]))
    },
    KernelFacts {
        work: Work::atoms(),
        passes: Passes::Grid,
        ..detection(KernelId::CollisionGrid, "collision-grid", Family::Grid,
            "detection through a uniform grid of cells >= 2r (counting sort on an own prefix scan, 27-cell search)",
            shader!("grid_collision", ["common", "pair_test", "grid_common"]))
    },
    KernelFacts {
        twin: Twin::ContactSelect,
        needs_speed_snapshot: true,
        ..row(KernelId::ContactSelect, "contact-select", Family::Response,
            "response: one matching round of the sequential contact scheme (pick the smallest approaching pair)",
            shader!("contact_select", ["common", "contacts"]),
            &[PARAMS, POS, FLAGS, SPEED_PREV, CONTACTS, CHOICE])
    },
    KernelFacts {
        twin: Twin::Elastic(Method::Rotation),
        needs_speed_snapshot: true,
        ..row(KernelId::ElasticRotation, "elastic-rotation", Family::Response,
            "response: elastic exchange by the assignment's rotation matrix, per-atom contact lists",
            shader!("elastic_rotation", ["common", "contacts", "elastic_common"]),
            &[PARAMS, POS, SPEED, FLAGS, SPEED_PREV, CONTACTS, CHOICE])
    },
    KernelFacts {
        twin: Twin::Elastic(Method::Projection),
        needs_speed_snapshot: true,
        ..row(KernelId::ElasticProjection, "elastic-projection", Family::Response,
            "response: elastic exchange by projection on the line of centres, per-atom contact lists",
            shader!("elastic_projection", ["common", "contacts", "elastic_common"]),
            &[PARAMS, POS, SPEED, FLAGS, SPEED_PREV, CONTACTS, CHOICE])
    },
    KernelFacts {
        workgroup_bytes_per_thread: 16,
        ..lj_force(KernelId::LjV1, "lj-v1", Family::Lj,
            "Lennard-Jones, all N(N-1) interactions, one thread per atom, tiles in workgroup memory",
            shader!("lj_v1", ["common", "lj_common", "lj_force_plain", "lj_store"]), LJ_BINDINGS)
    },
    KernelFacts {
        threads: Threads::HalfRows,
        workgroup_bytes_per_thread: 16,
        ..lj_force(KernelId::LjV1x2, "lj-v1-x2", Family::Lj,
            "Lennard-Jones, all N(N-1) interactions, two atoms per thread (register blocking), tiles in workgroup memory",
            shader!("lj_v1_x2", ["common", "lj_common", "lj_force_plain", "lj_store"]), LJ_BINDINGS)
    },
    KernelFacts {
        work: Work::SymmetricPairInteractions,
        threads: Threads::TilePairs { atoms_per_thread: 1 },
        workgroup_bytes_per_thread: 32,
        accumulates_forces: true,
        ..lj_force(KernelId::LjV2Native, "lj-v2-native", Family::Lj,
            "Lennard-Jones, symmetric N(N-1)/2, tile pairs, native f32 atomicAdd",
            shader!("lj_v2_native", ["common", "lj_common", "tiles", "lj_v2_common"]),
            &[PARAMS, POS, FORCE, EPOT_ATOMIC])
    },
    KernelFacts {
        work: Work::SymmetricPairInteractions,
        threads: Threads::TilePairs { atoms_per_thread: 1 },
        workgroup_bytes_per_thread: 32,
        accumulates_forces: true,
        ..lj_force(KernelId::LjV2Cas, "lj-v2-cas", Family::Lj,
            "Lennard-Jones, symmetric N(N-1)/2, tile pairs, compare-exchange loop on u32 bits",
            shader!("lj_v2_cas", ["common", "lj_common", "tiles", "lj_v2_common"]),
            &[PARAMS, POS, FORCE, EPOT_ATOMIC])
    },
    KernelFacts {
        work: Work::atoms(),
        overrides: CELL_LJ_OVERRIDES,
        passes: Passes::Grid,
        // The search's partial sums when threads share an atom (grid_lj.wgsl).
        workgroup_bytes_per_thread: 16,
        ..lj_force(KernelId::LjCell, "lj-cell", Family::Grid,
            "Lennard-Jones within the cutoff through a uniform grid of cells >= rc (cell lists)",
            shader!("grid_lj", ["common", "lj_common", "lj_force_plain", "lj_store", "grid_common"]),
            LJ_BINDINGS)
    },
    KernelFacts {
        work: Work::atoms(),
        overrides: VERLET_LJ_OVERRIDES,
        passes: Passes::Verlet,
        ..lj_force(KernelId::LjVerlet, "lj-verlet", Family::Grid,
            "Lennard-Jones within the cutoff over a Verlet neighbour list (rc + skin), rebuilt on the GPU when an atom has moved skin/2",
            shader!("lj_verlet", ["common", "lj_common", "lj_force_plain", "lj_store", "grid_common", "verlet_common"]),
            LJ_BINDINGS)
    },
    KernelFacts {
        twin: Twin::LjKick,
        work: Work::atoms_moving(36.0),
        threads: Threads::SoaFloats,
        ..row(KernelId::LjKick, "lj-kick", Family::Integrator,
            "integrator: speed += force * kick (Verlet half kick, or the assignment's k)",
            shader!("lj_kick", ["common", "lj_force_plain"]), &[PARAMS, SPEED, FORCE])
    },
    KernelFacts {
        twin: Twin::Drift,
        work: Work::atoms_moving(36.0),
        overrides: &[("PERIODIC", options::PERIODIC)],
        ..row(KernelId::Drift, "drift", Family::Integrator,
            "integrator: pos += speed * dt, periodic wrap when the box is periodic",
            shader!("drift", ["common"]), &[PARAMS, POS, SPEED])
    },
    KernelFacts {
        twin: Twin::NoStateChange,
        work: Work::atoms_moving(16.0),
        workgroup_bytes_per_thread: 8,
        ..row(KernelId::EnergyReduce, "energy-reduce", Family::Integrator,
            "per-workgroup sums of kinetic and potential energy (host adds them in f64)",
            shader!("energy_reduce", ["common"]), &[PARAMS, SPEED, EPOT, PARTIALS])
    },
    KernelFacts {
        twin: Twin::NoStateChange,
        work: Work::Fma,
        ..row(KernelId::CalibFma, "calib-fma", Family::Calibration,
        "calibration: f32 FMA issue rate (the compute ceiling, and the reference of compare)",
        shader!("calib_fma", ["common"]), &[PARAMS, SCRATCH_A])
    },
    KernelFacts {
        twin: Twin::NoStateChange,
        work: Work::Bytes,
        ..row(KernelId::CalibCopy, "calib-copy", Family::Calibration,
        "calibration: copy bandwidth (the memory ceiling)",
        shader!("calib_copy", ["common"]), &[PARAMS, SCRATCH_A, SCRATCH_B])
    },
];

impl KernelId {
    pub const ALL: [KernelId; KERNELS.len()] = {
        let mut all = [KernelId::UpdatePosition; KERNELS.len()];
        let mut i = 0;
        while i < KERNELS.len() {
            all[i] = KERNELS[i].id;
            i += 1;
        }
        all
    };

    /// This kernel's row of [`KERNELS`].
    pub const fn facts(self) -> &'static KernelFacts {
        &KERNELS[self as usize]
    }

    pub const fn name(self) -> &'static str {
        self.facts().name
    }

    pub fn from_name(name: &str) -> Option<KernelId> {
        KERNELS.iter().find(|k| k.name == name).map(|k| k.id)
    }

    pub fn family(self) -> Family {
        self.facts().family
    }

    pub fn description(self) -> &'static str {
        self.facts().description
    }

    pub fn shader(self) -> ShaderSpec {
        self.facts().shader
    }

    pub fn bindings(self) -> &'static [u32] {
        self.facts().bindings
    }

    pub fn needs_speed_snapshot(self) -> bool {
        self.facts().needs_speed_snapshot
    }

    /// Its roofline model at workgroup size `wg` (see [`facts::Roofline`]).
    pub fn roofline(self, wg: u32) -> Option<Roofline> {
        self.facts().roofline(wg)
    }

    /// Bytes of workgroup memory at workgroup size `wg`. The tiled loops stage their tiles in
    /// chunks of up to [`TILE_CHUNK`] slots (collision-v3: 8), the last chunk padded with
    /// sentinels, so the count rounds `wg` up to a whole chunk: an upper bound that is exact
    /// when `TILE_CHUNK` divides `wg` (a naga test checks both against every WGSL).
    pub fn workgroup_bytes(self, wg: u32) -> u32 {
        self.facts().workgroup_bytes_per_thread * wg.next_multiple_of(TILE_CHUNK)
    }

    pub fn allows_unchecked(self) -> bool {
        self.facts().allows_unchecked
    }

    pub fn overrides(self) -> &'static [(&'static str, u32)] {
        self.facts().overrides
    }

    /// Whether the kernel runs through the cell lists of `src/grid/` (several passes).
    pub fn is_grid(self) -> bool {
        self.facts().passes == Passes::Grid
    }

    /// Whether the kernel runs over the Verlet neighbour list of `src/grid/verlet.rs`.
    pub fn is_verlet(self) -> bool {
        self.facts().passes == Passes::Verlet
    }

    pub fn is_detection(self) -> bool {
        self.facts().role == Role::Detection
    }

    /// Whether it reads the per-atom contact lists (the elastic responses and their contact
    /// selection). Detection binds them too, but fills them only with `options::CONTACTS`.
    pub fn reads_contact_lists(self) -> bool {
        !self.is_detection() && self.bindings().contains(&CONTACTS)
    }

    pub fn is_lj_force(self) -> bool {
        self.facts().role == Role::LjForce
    }

    pub fn accumulates_forces(self) -> bool {
        self.facts().accumulates_forces
    }

    /// Number of workgroups for a state of `n_atoms` atoms (`round_n` padded) at size `wg`.
    pub fn workgroups(self, n_atoms: u32, round_n: u32, vpa: u32, wg: u32) -> u64 {
        let wg = wg as u64;
        let n = n_atoms as u64;
        let threads = match self.facts().threads {
            Threads::Atoms => n,
            Threads::SoaFloats => 3 * round_n as u64,
            Threads::VertexFloats => 3 * vpa as u64 * n,
            Threads::Vertices => vpa as u64 * n,
            Threads::HalfRows => n.div_ceil(2),
            Threads::AtomsPerThread(k) => n.div_ceil(k as u64),
            Threads::TilePairs { atoms_per_thread } => {
                let t = n.div_ceil(wg * atoms_per_thread as u64);
                return t * (t + 1) / 2;
            }
        };
        threads.div_ceil(wg).max(1)
    }
}

#[cfg(test)]
mod facts_tests {
    use super::*;

    #[test]
    fn rows_are_in_kernel_id_order_with_unique_names() {
        for (i, k) in KERNELS.iter().enumerate() {
            assert_eq!(k.id as usize, i, "row {i} is {:?}", k.id);
            assert_eq!(KernelId::from_name(k.name), Some(k.id));
        }
    }

    /// Every row states its twin and a work model that counts something; its WGSL file is
    /// included at compile time, and tests/it/shaders.rs validates it with naga.
    #[test]
    fn every_row_has_a_twin_and_a_work_model() {
        for k in KERNELS {
            assert_ne!(k.twin, Twin::Missing, "{} has no twin", k.name);
            let (unit, per_call, bytes) = k.work.per_call(1000, 4096);
            assert!(
                !unit.is_empty() && per_call > 0.0,
                "{}: work {per_call} {unit}",
                k.name
            );
            assert!(bytes.is_none_or(|b| b > 0.0), "{}: {bytes:?} bytes", k.name);
            assert!(
                !k.shader.body.is_empty() && !k.bindings.is_empty(),
                "{}",
                k.name
            );
        }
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
