//! Bind groups made once per (kernel, buffers) and kept with the buffers they bind, so that a
//! dispatch records no `create_bind_group` after its first call on a state.

use std::collections::HashMap;
use std::sync::Mutex;

use super::GpuContext;

/// The bind groups of the passes over one set of buffers (a state's atoms, its cell lists, its
/// Verlet list, a scan plan's levels). Its owner holds the buffers it binds, so a bind group
/// never outlives the state it was made for. Keyed by the kernel's name and the buffer of every
/// slot: a pipeline's layout is its row's bindings (pooled by wgpu, so every pipeline of a kernel
/// shares one), and a pass that binds other buffers gets its own entry.
#[derive(Default)]
pub struct BindGroupCache {
    groups: Mutex<HashMap<(&'static str, Vec<wgpu::Buffer>), wgpu::BindGroup>>,
}

impl BindGroupCache {
    /// The bind group of `kernel`'s `bindings` over the buffers `resolve` names, made on first use
    /// with `pipeline`'s layout.
    pub fn get<'b>(
        &self,
        ctx: &GpuContext,
        kernel: &'static str,
        pipeline: &wgpu::ComputePipeline,
        bindings: &[u32],
        resolve: impl Fn(u32) -> &'b wgpu::Buffer,
    ) -> wgpu::BindGroup {
        let buffers: Vec<wgpu::Buffer> = bindings.iter().map(|&b| resolve(b).clone()).collect();
        let mut groups = self.groups.lock().unwrap_or_else(|e| e.into_inner());
        groups
            .entry((kernel, buffers))
            .or_insert_with_key(|(_, buffers)| {
                let entries: Vec<wgpu::BindGroupEntry> = bindings
                    .iter()
                    .zip(buffers)
                    .map(|(&binding, buffer)| wgpu::BindGroupEntry {
                        binding,
                        resource: buffer.as_entire_binding(),
                    })
                    .collect();
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&format!("atoms:bind:{kernel}")),
                    layout: &pipeline.get_bind_group_layout(0),
                    entries: &entries,
                })
            })
            .clone()
    }

    /// Bind groups made so far (for the test that a second call makes none).
    pub fn len(&self) -> usize {
        self.groups.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
