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
}

/// Every kernel atoms-bench can dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelId {
    UpdatePosition,
    Border,
    Gravity,
    MoveVertices,
    Eating,
    Freeze,
    CollisionV1,
    CollisionV2,
    CollisionV3,
    ContactSelect,
    ElasticRotation,
    ElasticProjection,
    CalibFma,
    CalibCopy,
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
    pub const ALL: [KernelId; 14] = [
        KernelId::UpdatePosition,
        KernelId::Border,
        KernelId::Gravity,
        KernelId::MoveVertices,
        KernelId::Eating,
        KernelId::Freeze,
        KernelId::CollisionV1,
        KernelId::CollisionV2,
        KernelId::CollisionV3,
        KernelId::ContactSelect,
        KernelId::ElasticRotation,
        KernelId::ElasticProjection,
        KernelId::CalibFma,
        KernelId::CalibCopy,
    ];

    pub fn name(self) -> &'static str {
        match self {
            KernelId::UpdatePosition => "update-position",
            KernelId::Border => "border",
            KernelId::Gravity => "gravity",
            KernelId::MoveVertices => "move-vertices",
            KernelId::Eating => "eating",
            KernelId::Freeze => "freeze",
            KernelId::CollisionV1 => "collision-v1",
            KernelId::CollisionV2 => "collision-v2",
            KernelId::CollisionV3 => "collision-v3",
            KernelId::ContactSelect => "contact-select",
            KernelId::ElasticRotation => "elastic-rotation",
            KernelId::ElasticProjection => "elastic-projection",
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
            KernelId::Freeze | KernelId::ContactSelect | KernelId::ElasticRotation | KernelId::ElasticProjection => "response",
            KernelId::CalibFma | KernelId::CalibCopy => "calibration",
            _ => "per-atom",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            KernelId::UpdatePosition => "pos += speed; one thread per SoA float",
            KernelId::Border => "bounce off the walls when near AND approaching; one thread per atom",
            KernelId::Gravity => "vy -= g; one thread per atom",
            KernelId::MoveVertices => "add each atom's displacement to its sphere's vertices; one thread per float",
            KernelId::Eating => "the assignment's demo: even atoms' hemispheres move +-y, flipping every 9 steps",
            KernelId::Freeze => "collision response: flagged atoms stop (speed := 0)",
            KernelId::CollisionV1 => "detection, N threads, thread i tests j > i",
            KernelId::CollisionV2 => "detection, ceil(N/2) threads, rows i and N-1-i",
            KernelId::CollisionV3 => "detection, workgroup tiles in shared memory, one workgroup per tile pair",
            KernelId::ContactSelect => "response: one matching round of the sequential contact scheme (pick the smallest approaching pair)",
            KernelId::ElasticRotation => "response: elastic exchange by the assignment's rotation matrix, per-atom contact lists",
            KernelId::ElasticProjection => "response: elastic exchange by projection on the line of centres, per-atom contact lists",
            KernelId::CalibFma => "calibration: f32 FMA issue rate (the compute ceiling, and the reference of compare)",
            KernelId::CalibCopy => "calibration: copy bandwidth (the memory ceiling)",
        }
    }

    pub fn shader(self) -> ShaderSpec {
        match self {
            KernelId::UpdatePosition => shader!("update_position", ["common"]),
            KernelId::Border => shader!("border", ["common"]),
            KernelId::Gravity => shader!("gravity", ["common"]),
            KernelId::MoveVertices => shader!("move_vertices", ["common"]),
            KernelId::Eating => shader!("eating", ["common"]),
            KernelId::Freeze => shader!("freeze", ["common"]),
            KernelId::CollisionV1 => shader!("collision_v1", ["common", "pair_test"]),
            KernelId::CollisionV2 => shader!("collision_v2", ["common", "pair_test"]),
            KernelId::CollisionV3 => shader!("collision_v3", ["common", "pair_test"]),
            KernelId::ContactSelect => shader!("contact_select", ["common", "contacts"]),
            KernelId::ElasticRotation => shader!("elastic_rotation", ["common", "contacts", "elastic_common"]),
            KernelId::ElasticProjection => shader!("elastic_projection", ["common", "contacts", "elastic_common"]),
            KernelId::CalibFma => shader!("calib_fma", ["common"]),
            KernelId::CalibCopy => shader!("calib_copy", ["common"]),
        }
    }

    /// The binding slots the kernel's entry point uses (the automatic layout has exactly these).
    pub fn bindings(self) -> &'static [u32] {
        use slot::*;
        match self {
            KernelId::UpdatePosition => &[PARAMS, POS, SPEED],
            KernelId::Border => &[PARAMS, POS, SPEED],
            KernelId::Gravity => &[PARAMS, SPEED],
            KernelId::MoveVertices => &[PARAMS, SPEED, VBO],
            KernelId::Eating => &[PARAMS, VBO],
            KernelId::Freeze => &[PARAMS, SPEED, FLAGS],
            KernelId::CollisionV1 | KernelId::CollisionV2 | KernelId::CollisionV3 => {
                &[PARAMS, POS, FLAGS, PAIRS, COUNTERS, CONTACTS]
            }
            KernelId::ContactSelect => &[PARAMS, POS, FLAGS, SPEED_PREV, CONTACTS, CHOICE],
            KernelId::ElasticRotation | KernelId::ElasticProjection => &[PARAMS, POS, SPEED, FLAGS, SPEED_PREV, CONTACTS, CHOICE],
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
            KernelId::CollisionV3 => Threads::TilePairs,
            _ => Threads::Atoms,
        }
    }

    /// Whether the kernel reads `speed_prev`, which is refreshed from `speed` before its pass.
    pub fn needs_speed_snapshot(self) -> bool {
        matches!(self, KernelId::ContactSelect | KernelId::ElasticRotation | KernelId::ElasticProjection)
    }

    /// Bytes of workgroup memory one workgroup of `wg` threads uses.
    pub fn workgroup_bytes(self, wg: u32) -> u32 {
        match self {
            KernelId::CollisionV3 => 16 * wg,
            _ => 0,
        }
    }

    /// Whether `unchecked` (trusted) shader modules may be used: only kernels whose indexing
    /// the contract tests cover at odd sizes and tile edges.
    pub fn allows_unchecked(self) -> bool {
        matches!(
            self,
            KernelId::CollisionV1 | KernelId::CollisionV2 | KernelId::CollisionV3
        )
    }

    /// Number of workgroups for a state of `n_atoms` atoms (`round_n` padded) at size `wg`.
    pub fn workgroups(self, n_atoms: u32, round_n: u32, vpa: u32, wg: u32) -> u64 {
        let wg = wg as u64;
        let n = n_atoms as u64;
        let threads = match self.threads() {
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
        let is_bare_version = item.starts_with('v') && item[1..].chars().all(|c| c.is_ascii_digit()) && item.len() > 1;
        let full = if is_bare_version {
            match &family {
                Some(f) => format!("{f}-{item}"),
                None => return Err(format!("{item:?} in {list:?} has no family before it; write e.g. collision-{item}")),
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
        if let Some((fam, ver)) = full.rsplit_once('-') {
            if ver.starts_with('v') {
                family = Some(fam.to_string());
            }
        }
        if !out.contains(&id) {
            out.push(id);
        }
    }
    Ok(out)
}
