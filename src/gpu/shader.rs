//! WGSL sources and the one import mechanism: a kernel names the shared modules it needs,
//! and its source is those modules followed by the kernel's own file, in that order. No
//! text is substituted; per-pipeline values (the workgroup size) are WGSL `override`s.
//! Also the one compile function, the binding slots and the override bits every kernel shares.

use super::{GpuContext, GpuError};

/// Shared WGSL modules, by import name.
pub const MODULES: &[(&str, &str)] = &[
    ("common", include_str!("../../shaders/common.wgsl")),
    ("pair_test", include_str!("../../shaders/pair_test.wgsl")),
    ("tiles", include_str!("../../shaders/tiles.wgsl")),
    ("contacts", include_str!("../../shaders/contacts.wgsl")),
    (
        "elastic_common",
        include_str!("../../shaders/elastic_common.wgsl"),
    ),
    ("lj_common", include_str!("../../shaders/lj_common.wgsl")),
    (
        "lj_force_plain",
        include_str!("../../shaders/lj_force_plain.wgsl"),
    ),
    ("lj_store", include_str!("../../shaders/lj_store.wgsl")),
    (
        "lj_v2_common",
        include_str!("../../shaders/lj_v2_common.wgsl"),
    ),
    (
        "grid_common",
        include_str!("../../shaders/grid_common.wgsl"),
    ),
    (
        "workgroup_scan",
        include_str!("../../shaders/workgroup_scan.wgsl"),
    ),
    (
        "verlet_common",
        include_str!("../../shaders/verlet_common.wgsl"),
    ),
    ("verlet_max", include_str!("../../shaders/verlet_max.wgsl")),
];

/// One kernel's WGSL: the shared modules it imports, then its own file.
#[derive(Clone, Copy, Debug)]
pub struct ShaderSpec {
    /// The file stem under `shaders/`, e.g. `collision_v3`.
    pub file: &'static str,
    pub imports: &'static [&'static str],
    pub body: &'static str,
}

impl ShaderSpec {
    /// The full source handed to wgpu/naga.
    pub fn source(&self) -> String {
        let mut out = String::new();
        for import in self.imports {
            let (_, text) = MODULES
                .iter()
                .find(|(name, _)| name == import)
                .unwrap_or_else(|| panic!("shader {} imports unknown module {import}", self.file));
            out.push_str(&format!("// ---- module {import} ----\n"));
            out.push_str(text);
            out.push('\n');
        }
        out.push_str(&format!("// ---- kernel {} ----\n", self.file));
        out.push_str(self.body);
        out
    }
}

macro_rules! shader {
    ($file:literal, [$($import:literal),*]) => {
        ShaderSpec {
            file: $file,
            imports: &[$($import),*],
            body: include_str!(concat!("../../shaders/", $file, ".wgsl")),
        }
    };
}
pub(crate) use shader;

/// Whether a shader module keeps naga's runtime checks or is created trusted. `Checked` (wgpu's
/// default) keeps both the bounds checks (indices clamped) and the loop bounding (a 64-bit
/// counter on every loop iteration, so that no loop can run forever); `BoundsOnly` keeps the
/// bounds checks and drops the loop bounding; `Unchecked` drops both. The last two are only
/// offered for kernels whose indexing and loop bounds the tests cover; `BoundsOnly` exists to
/// tell the two checks' costs apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShaderChecks {
    Checked,
    BoundsOnly,
    Unchecked,
}

impl ShaderChecks {
    /// Whether the module is created trusted (some of naga's checks dropped), which only
    /// kernels that allow it may be.
    pub fn is_trusted(self) -> bool {
        self != ShaderChecks::Checked
    }
}

impl std::fmt::Display for ShaderChecks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ShaderChecks::Checked => "checked",
            ShaderChecks::BoundsOnly => "bounds-only",
            ShaderChecks::Unchecked => "unchecked",
        })
    }
}

impl std::str::FromStr for ShaderChecks {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "checked" => Ok(ShaderChecks::Checked),
            "bounds-only" => Ok(ShaderChecks::BoundsOnly),
            "unchecked" => Ok(ShaderChecks::Unchecked),
            _ => Err(format!(
                "unknown shader-checks mode {s:?}: expected checked, bounds-only or unchecked"
            )),
        }
    }
}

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

/// Bits of `PipelineKey::options`, mapped to the WGSL overrides of `KernelId::overrides`.
pub mod options {
    pub const CUTOFF: u32 = 1;
    pub const PERIODIC: u32 = 2;
    pub const ENERGY: u32 = 4;
    pub const ATTRACTION_ONLY: u32 = 8;
    /// Detection fills the per-atom contact lists (needed by the elastic responses only).
    pub const CONTACTS: u32 = 16;
    /// Whole velocity-Verlet steps in `run`: two half kicks and the drift of each atom fused
    /// into the force kernel. lj-cell's search does them after the forces, ending the step and
    /// starting the next (grid_lj.wgsl); lj-verlet's check does them before, from the forces
    /// that the previous step left in the same `run` call (verlet_check.wgsl).
    pub const KICK_DRIFT: u32 = 32;
    /// Detection neither counts nor lists its pairs (the flags and contact lists are
    /// unchanged): `run` sets it, since nothing in a run reads them; sweeps and studies check
    /// and count the pairs, so they leave it off.
    pub const NO_PAIR_LIST: u32 = 64;
}

/// Timestamp queries to write at the start and end of a pass.
#[derive(Clone, Copy)]
pub struct PassTimestamps<'a> {
    pub query_set: &'a wgpu::QuerySet,
    pub begin: Option<u32>,
    pub end: Option<u32>,
}

/// Creates a compute pipeline (entry point `main`) from WGSL source, with the given override
/// constants and an explicit layout of exactly `bindings` (see [`layout_entries`]), inside a
/// validation error scope so that a WGSL or validation error comes back as an error naming
/// `label`. The one place shader modules are created.
///
/// `Unchecked` and `BoundsOnly` create trusted modules without some of naga's runtime checks:
/// callers pass them only for kernels whose indexing is bounded by construction and covered by
/// tests at odd sizes (`KernelId::allows_unchecked`, and the grid kernels, see
/// `src/grid/kernels.rs`), and whose loops all end (see the SAFETY note below).
pub fn build_pipeline(
    ctx: &GpuContext,
    label: String,
    source: String,
    bindings: &[u32],
    checks: ShaderChecks,
    constants: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline, GpuError> {
    let entries = layout_entries(&source, bindings).map_err(|message| GpuError::Validation {
        context: label.clone(),
        message,
    })?;
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let group = ctx
        .device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(&label),
            entries: &entries,
        });
    let layout = ctx
        .device
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(&label),
            bind_group_layouts: &[Some(&group)],
            immediate_size: 0,
        });
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    };
    let module = match checks {
        ShaderChecks::Checked => ctx.device.create_shader_module(desc),
        // SAFETY (both trusted modes): wgpu requires that the module indexes in bounds and has
        // no infinite loop. Only kernels that allow it reach here (see the function's
        // documentation): their indexing is bounded by construction and covered by the tests,
        // and their loops end: counted loops over a tile, a row or a cell range; the bounded
        // corrections of `triangle_coords`; the Verlet insertion loop, which counts down to 0;
        // and lj-v2's compare-exchange retries, which end once no other invocation writes the
        // same word, as each writes it a bounded number of times.
        ShaderChecks::Unchecked => unsafe {
            ctx.device
                .create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked())
        },
        // SAFETY: as above; the bounds checks stay, and the loop bounding that is dropped
        // guards against loops that do not end, which these kernels do not have.
        ShaderChecks::BoundsOnly => unsafe {
            let checks = wgpu::ShaderRuntimeChecks {
                force_loop_bounding: false,
                ..wgpu::ShaderRuntimeChecks::checked()
            };
            ctx.device.create_shader_module_trusted(desc, checks)
        },
    };
    let pipeline = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&label),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        });
    if let Some(err) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Validation {
            context: label,
            message: err.to_string(),
        });
    }
    Ok(pipeline)
}

/// The bind-group layout of a kernel: one entry per slot of `bindings` (its registry row), typed
/// as the WGSL declares it (uniform, read-only or read-write storage). The layout is explicit,
/// not derived from what the entry point uses, so a binding that a variant's overrides leave
/// unused (the contact lists without `RECORD_CONTACTS`) stays in it. A slot the source does not
/// declare, or declares twice, is an error naming it.
pub fn layout_entries(
    source: &str,
    bindings: &[u32],
) -> Result<Vec<wgpu::BindGroupLayoutEntry>, String> {
    let module =
        wgpu::naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let mut entries = Vec::with_capacity(bindings.len());
    for &slot in bindings {
        let mut found = module.global_variables.iter().filter(|(_, v)| {
            v.binding
                .as_ref()
                .is_some_and(|b| b.group == 0 && b.binding == slot)
        });
        let (Some((_, var)), None) = (found.next(), found.next()) else {
            return Err(format!(
                "binding {slot} of the kernel's row is not declared exactly once in group 0"
            ));
        };
        let ty = match var.space {
            wgpu::naga::AddressSpace::Uniform => wgpu::BufferBindingType::Uniform,
            wgpu::naga::AddressSpace::Storage { access } => wgpu::BufferBindingType::Storage {
                read_only: !access.contains(wgpu::naga::StorageAccess::STORE),
            },
            other => {
                return Err(format!(
                    "binding {slot} is in address space {other:?}, not a buffer"
                ))
            }
        };
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: slot,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
    }
    Ok(entries)
}

/// The one compile path: checks the workgroup size and its workgroup memory against the
/// adapter's limits (and against 1024, the most any kernel's tiles are written for), then
/// assembles and builds the pipeline. The label names kernel, workgroup, checks and, where the
/// kernel has option overrides, their bits: `atoms:pipeline:grid-lj:wg128:checked:opt6`.
#[allow(clippy::too_many_arguments)]
pub fn compile(
    ctx: &GpuContext,
    name: &str,
    spec: &ShaderSpec,
    bindings: &[u32],
    wg: u32,
    workgroup_bytes: u32,
    checks: ShaderChecks,
    options: Option<u32>,
    constants: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline, GpuError> {
    let most = ctx.caps.max_invocations_per_workgroup.min(1024);
    if wg == 0 || wg > most {
        return Err(GpuError::Limit {
            what: format!("kernel {name} with workgroup size {wg}"),
            limit: "max_compute_invocations_per_workgroup (at most 1024)",
            needed: wg as u64,
            available: most as u64,
        });
    }
    ctx.check_workgroup(name, wg, workgroup_bytes)?;
    let mut label = format!("atoms:pipeline:{name}:wg{wg}:{checks}");
    if let Some(bits) = options {
        label.push_str(&format!(":opt{bits}"));
    }
    build_pipeline(ctx, label, spec.source(), bindings, checks, constants)
}

#[cfg(test)]
mod tests {
    use super::ShaderChecks;

    #[test]
    fn shader_modes_read_back_as_they_are_written() {
        for c in [
            ShaderChecks::Checked,
            ShaderChecks::BoundsOnly,
            ShaderChecks::Unchecked,
        ] {
            assert_eq!(c.to_string().parse::<ShaderChecks>(), Ok(c));
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(json, format!("\"{c}\""));
            assert_eq!(serde_json::from_str::<ShaderChecks>(&json).unwrap(), c);
        }
        let e = "bounds".parse::<ShaderChecks>().unwrap_err();
        assert!(e.contains("\"bounds\"") && e.contains("bounds-only"), "{e}");
    }
}
