//! One integration-test binary, one module per area. GPU tests take their context from
//! `gpu()`: when no adapter exists they fail, unless ATOMS_BENCH_ALLOW_NO_GPU=1 is set, in
//! which case they print why and skip.

mod ab;
mod cli;
mod collision;
mod compare;
mod elastic;
mod faults;
mod grid;
mod inputs;
mod layers;
mod lj;
mod per_atom;
mod points;
mod render;
mod roundtrip;
mod scene;
mod schema;
mod shaders;
mod study;
mod study_lj;
mod suite;
mod twins;

use atoms_bench::gpu::{GpuContext, ALLOW_NO_GPU_ENV};

/// The shared GPU context for tests, or None (after a loud message) when the opt-out is set.
pub fn gpu() -> Option<&'static GpuContext> {
    use std::sync::OnceLock;
    static CTX: OnceLock<Result<GpuContext, String>> = OnceLock::new();
    let ctx = CTX.get_or_init(|| {
        GpuContext::new(std::env::var("ATOMS_BENCH_ADAPTER").ok().as_deref())
            .map_err(|e| e.to_string())
    });
    match ctx {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var(ALLOW_NO_GPU_ENV).is_ok_and(|v| v == "1") {
                eprintln!("SKIPPED GPU TEST: no usable adapter ({e}); {ALLOW_NO_GPU_ENV}=1 allows the skip");
                None
            } else {
                panic!("no GPU adapter: {e}. Install mesa-vulkan-drivers (lavapipe), or set {ALLOW_NO_GPU_ENV}=1 to skip GPU tests loudly");
            }
        }
    }
}

/// GPU access is serialised: lavapipe runs each dispatch on all cores anyway, and one device
/// shared by parallel test threads would interleave their submissions.
pub fn gpu_lock() -> std::sync::MutexGuard<'static, ()> {
    use std::sync::Mutex;
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// Parses WGSL with naga, panicking with the rendered error and `name` (no GPU needed).
pub fn parse_wgsl(name: &str, src: &str) -> wgpu::naga::Module {
    wgpu::naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)))
}

/// Parses and validates WGSL with naga (all capabilities), the shader compile check of every
/// kernel family.
pub fn validate_wgsl(name: &str, src: &str) -> wgpu::naga::Module {
    use wgpu::naga::valid::{Capabilities, ValidationFlags, Validator};
    let module = parse_wgsl(name, src);
    Validator::new(ValidationFlags::all(), Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name} does not validate: {e:?}"));
    module
}
