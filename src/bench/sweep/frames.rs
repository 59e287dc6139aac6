//! Sanity frames of a sweep, drawn on a device of their own.

use crate::cpu::{self};
use crate::gpu::{GpuContext, GpuState, StateDesc};
use crate::scene::{self, ATOM_RADIUS};

/// Where `sweep --frames DIR` writes its sanity frames: the input of each scene and size
/// once (`..._first.png`) and the state each point's kernel left behind (`..._last.png`).
///
/// Frames are drawn on a device of their own: on lavapipe, timestamp queries of a device that
/// has rendered come back far too small (seen here: 24 us for a 23 ms detection), so the
/// timed device never renders. Each frame copies the state across through the host.
pub struct FrameSink {
    pub ctx: GpuContext,
    pub renderer: crate::render::Renderer,
    pub dir: std::path::PathBuf,
    pub seen: std::collections::HashSet<String>,
}

impl FrameSink {
    fn file_name(s: &str) -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }

    /// Renders `state` (points or spheres, chosen by N) with a legend naming what it shows.
    pub(super) fn write(
        &mut self,
        ctx: &GpuContext,
        state: &GpuState,
        sc: &scene::Scene,
        what: &str,
        name: &str,
    ) -> Result<(), String> {
        let soa = state.read_soa(ctx).map_err(|e| e.to_string())?;
        let n = soa.n_atoms;
        let desc = StateDesc {
            with_mesh: crate::render::RenderMode::auto(n as u32)
                == crate::render::RenderMode::Spheres,
            ..StateDesc::plain(sc.min_ext, sc.max_ext, ATOM_RADIUS, 1)
        };
        let copy = GpuState::new(&self.ctx, &soa, &desc).map_err(|e| e.to_string())?;
        let ctx = &self.ctx;
        let state = &copy;
        let opts = crate::render::FrameOptions {
            width: 480,
            height: 360,
            mode: crate::render::RenderMode::auto_for(state),
            legend: vec![
                sc.name.clone(),
                format!("N={}", sc.n_atoms()),
                what.to_string(),
            ],
            ..Default::default()
        };
        let img = self
            .renderer
            .render(ctx, state, sc.min_ext, sc.max_ext, &opts)
            .map_err(|e| e.to_string())?;
        img.write_png(&self.dir.join(format!("{}.png", Self::file_name(name))))
            .map_err(|e| e.to_string())
    }
}

/// Twin pair sets by scene spec: every detection variant of a sweep runs on the same inputs,
/// so the (expensive at large N) twin runs once per scene.
pub type TwinCache = std::collections::HashMap<String, std::sync::Arc<cpu::collision::PairSets>>;
