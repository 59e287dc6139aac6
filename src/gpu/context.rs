//! The one long-lived GPU state: instance, adapter, device and queue, plus what the adapter
//! can do. Everything that talks to wgpu gets a `&GpuContext`.

use serde::{Deserialize, Serialize};

/// Environment variable that turns "no GPU adapter" from a failure into a loud skip in tests.
pub const ALLOW_NO_GPU_ENV: &str = "ATOMS_BENCH_ALLOW_NO_GPU";

/// What a result file records about the adapter that produced it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdapterRecord {
    pub index: usize,
    pub name: String,
    pub vendor: u32,
    pub device: u32,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    pub backend: String,
}

impl AdapterRecord {
    fn from_info(index: usize, info: &wgpu::AdapterInfo) -> Self {
        Self {
            index,
            name: info.name.clone(),
            vendor: info.vendor,
            device: info.device,
            device_type: format!("{:?}", info.device_type),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
            backend: format!("{:?}", info.backend),
        }
    }
}

/// The capabilities of the opened device that kernels and the timer care about.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Capabilities {
    pub timestamps: bool,
    pub timestamps_inside_passes: bool,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f32,
    pub f32_atomics: bool,
    pub f64: bool,
    pub subgroups: bool,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_workgroups_per_dimension: u32,
    pub max_workgroup_storage_bytes: u32,
    pub max_invocations_per_workgroup: u32,
    pub max_storage_buffers_per_stage: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found (backends tried: {backends}); install a Vulkan driver (for a CPU one: `apt-get install mesa-vulkan-drivers`), or pick a backend with WGPU_BACKEND")]
    NoAdapter { backends: String },
    #[error("no adapter matches --adapter {selector:?}; available: {available}")]
    AdapterNotFound { selector: String, available: String },
    #[error("could not open a device on adapter {adapter:?}: {source}")]
    RequestDevice {
        adapter: String,
        #[source]
        source: wgpu::RequestDeviceError,
    },
    #[error("{what} needs {needed} but the adapter's limit {limit} is {available}")]
    Limit {
        what: String,
        limit: &'static str,
        needed: u64,
        available: u64,
    },
    #[error("kernel {kernel}: {message}")]
    Kernel { kernel: String, message: String },
    #[error("GPU validation error in {context}: {message}")]
    Validation { context: String, message: String },
    #[error("reading back {what} failed: {message}")]
    Readback { what: String, message: String },
}

pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub record: AdapterRecord,
    pub caps: Capabilities,
    /// Why the device was lost, once it is: set by wgpu's device-lost callback.
    lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

/// Backends to search: all that wgpu was built with, unless `WGPU_BACKEND` narrows them.
/// Vulkan comes first in the listing because adapters are sorted by backend below.
fn backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all())
}

/// The native compute backends, tried before OpenGL: GL is a last resort for compute, and
/// probing it costs EGL start-up (and its noise) on every run.
fn native_backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all() - wgpu::Backends::GL)
}

fn instance() -> wgpu::Instance {
    instance_for(backends())
}

fn instance_for(backends: wgpu::Backends) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    desc.flags = wgpu::InstanceFlags::from_build_config().with_env();
    wgpu::Instance::new(desc)
}

fn backend_rank(b: wgpu::Backend) -> u8 {
    match b {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal => 1,
        wgpu::Backend::Dx12 => 2,
        wgpu::Backend::Gl => 3,
        _ => 4,
    }
}

fn type_rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// All adapters, in the order `--adapter N` indexes them: Vulkan first, then by device type.
fn sorted_adapters(instance: &wgpu::Instance, backends: wgpu::Backends) -> Vec<wgpu::Adapter> {
    let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
    adapters.sort_by_key(|a| {
        let info = a.get_info();
        (backend_rank(info.backend), type_rank(info.device_type))
    });
    adapters
}

/// The adapters wgpu can see, for `atoms-bench list`.
pub fn list_adapters() -> Vec<AdapterRecord> {
    let instance = instance();
    sorted_adapters(&instance, backends())
        .iter()
        .enumerate()
        .map(|(i, a)| AdapterRecord::from_info(i, &a.get_info()))
        .collect()
}

impl GpuContext {
    /// Blocks until the queue has finished everything submitted so far.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Readback {
                what: "queue".into(),
                message: e.to_string(),
            })
    }

    /// Opens a device on the adapter named by `selector` (an index from `list`, or a
    /// case-insensitive substring of its name or backend), or on the first one.
    pub fn new(selector: Option<&str>) -> Result<Self, GpuError> {
        // With a selector, search every backend, in the order `list` prints them, so that the
        // index `list` shows selects that adapter. Without one, GL joins the search only when
        // nothing native exists: probing it costs EGL start-up (and its noise) on every run.
        let first = if selector.is_some() {
            backends()
        } else {
            native_backends()
        };
        let mut instance = instance_for(first);
        let mut adapters = sorted_adapters(&instance, first);
        if adapters.is_empty() && first != backends() {
            instance = instance_for(backends());
            adapters = sorted_adapters(&instance, backends());
        }
        if adapters.is_empty() {
            return Err(GpuError::NoAdapter {
                backends: format!("{:?}", backends()),
            });
        }
        let records: Vec<AdapterRecord> = adapters
            .iter()
            .enumerate()
            .map(|(i, a)| AdapterRecord::from_info(i, &a.get_info()))
            .collect();
        let chosen = match selector {
            None => 0,
            Some(sel) => pick(&records, sel).ok_or_else(|| GpuError::AdapterNotFound {
                selector: sel.to_string(),
                available: records
                    .iter()
                    .map(|r| format!("[{}] {} ({})", r.index, r.name, r.backend))
                    .collect::<Vec<_>>()
                    .join(", "),
            })?,
        };
        let adapter = adapters
            .into_iter()
            .nth(chosen)
            .expect("index from records");
        let record = records[chosen].clone();

        // Ask for every optional feature we can use, and the adapter's real limits: the
        // WebGPU defaults cap workgroup memory at 16 KiB and storage bindings at 128 MiB.
        let offered = adapter.features();
        let wanted = wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
            | wgpu::Features::SHADER_FLOAT32_ATOMIC
            | wgpu::Features::SHADER_F64
            | wgpu::Features::SUBGROUP;
        let features = offered & wanted;
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("atoms:device"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|source| GpuError::RequestDevice {
            adapter: record.name.clone(),
            source,
        })?;
        let timestamps = features.contains(wgpu::Features::TIMESTAMP_QUERY);
        let caps = Capabilities {
            timestamps,
            timestamps_inside_passes: features
                .contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES),
            timestamp_period_ns: if timestamps {
                queue.get_timestamp_period()
            } else {
                0.0
            },
            f32_atomics: features.contains(wgpu::Features::SHADER_FLOAT32_ATOMIC),
            f64: features.contains(wgpu::Features::SHADER_F64),
            subgroups: features.contains(wgpu::Features::SUBGROUP),
            max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
            max_buffer_size: limits.max_buffer_size,
            max_workgroups_per_dimension: limits.max_compute_workgroups_per_dimension,
            max_workgroup_storage_bytes: limits.max_compute_workgroup_storage_size,
            max_invocations_per_workgroup: limits.max_compute_invocations_per_workgroup,
            max_storage_buffers_per_stage: limits.max_storage_buffers_per_shader_stage,
        };
        // A lost device (a driver reset, an unplugged card) is recorded, so that a sweep can
        // mark the points it can no longer run; errors of a lost device's objects are expected
        // then. Any other uncaptured error still panics, as wgpu's default handler does.
        let lost = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
        let on_lost = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            let mut l = on_lost.lock().unwrap_or_else(|p| p.into_inner());
            l.get_or_insert(format!("{reason:?}: {message}"));
        });
        let on_error = lost.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            if on_error.lock().map(|l| l.is_none()).unwrap_or(true) {
                panic!("wgpu error not handled by an error scope: {e}");
            }
        }));
        Ok(Self {
            adapter,
            device,
            queue,
            record,
            caps,
            lost,
        })
    }

    /// Why the device was lost, or None while it works.
    pub fn lost_reason(&self) -> Option<String> {
        self.lost.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Destroys the device as a driver reset would (the `lose-device-after` fault).
    pub fn lose_device(&self, why: &str) {
        self.lost
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get_or_insert_with(|| why.to_string());
        self.device.destroy();
    }

    /// Fails with a message naming the limit when a storage binding of `bytes` does not fit.
    pub fn check_storage_binding(&self, what: &str, bytes: u64) -> Result<(), GpuError> {
        let limit = self
            .caps
            .max_storage_buffer_binding_size
            .min(self.caps.max_buffer_size);
        if bytes > limit {
            return Err(GpuError::Limit {
                what: what.to_string(),
                limit: "max_storage_buffer_binding_size",
                needed: bytes,
                available: limit,
            });
        }
        Ok(())
    }

    /// Fails when a workgroup size exceeds the adapter's limits.
    pub fn check_workgroup(
        &self,
        kernel: &str,
        size: u32,
        shared_bytes: u32,
    ) -> Result<(), GpuError> {
        if size > self.caps.max_invocations_per_workgroup {
            return Err(GpuError::Limit {
                what: format!("kernel {kernel} with workgroup size {size}"),
                limit: "max_compute_invocations_per_workgroup",
                needed: size as u64,
                available: self.caps.max_invocations_per_workgroup as u64,
            });
        }
        if shared_bytes > self.caps.max_workgroup_storage_bytes {
            return Err(GpuError::Limit {
                what: format!("kernel {kernel} with workgroup size {size}"),
                limit: "max_compute_workgroup_storage_size",
                needed: shared_bytes as u64,
                available: self.caps.max_workgroup_storage_bytes as u64,
            });
        }
        Ok(())
    }

    /// Folds `groups` workgroups into a 2-D grid that respects the per-dimension limit.
    /// Shaders rebuild the linear index as `wg.x + wg.y * num_workgroups.x`.
    pub fn fold_dispatch(&self, kernel: &str, groups: u64) -> Result<[u32; 3], GpuError> {
        fold_dispatch(kernel, groups, self.caps.max_workgroups_per_dimension)
    }
}

/// See [`GpuContext::fold_dispatch`]; separate so that it can be tested without a GPU.
pub fn fold_dispatch(kernel: &str, groups: u64, max_dim: u32) -> Result<[u32; 3], GpuError> {
    let max = max_dim as u64;
    if groups == 0 {
        return Ok([0, 1, 1]);
    }
    if groups <= max {
        return Ok([groups as u32, 1, 1]);
    }
    let y = groups.div_ceil(max);
    if y > max {
        return Err(GpuError::Limit {
            what: format!("kernel {kernel} dispatching {groups} workgroups"),
            limit: "max_compute_workgroups_per_dimension (squared, for a 2-D dispatch)",
            needed: groups,
            available: max * max,
        });
    }
    let x = groups.div_ceil(y);
    Ok([x as u32, y as u32, 1])
}

fn pick(records: &[AdapterRecord], sel: &str) -> Option<usize> {
    if let Ok(i) = sel.parse::<usize>() {
        return records.iter().position(|r| r.index == i);
    }
    let s = sel.to_lowercase();
    records
        .iter()
        .position(|r| r.name.to_lowercase().contains(&s) || r.backend.to_lowercase() == s)
}
