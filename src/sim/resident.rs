//! Resident steps: the fused lj-verlet steps of a `run` call as few dispatches as its list has
//! rebuilds (`shaders/verlet_resident.wgsl`). A small system pays per pass, not per pair: on the
//! H100 a 4,000-atom step cost as much as a 32,000-atom one. Here one dispatch runs step after
//! step, its workgroups meeting at a barrier across the dispatch between them, until a rebuild is
//! due; the host's gated rebuild passes follow it, then the next dispatch goes on.
//!
//! Safe only where every workgroup of the dispatch is resident at once: a workgroup that waits
//! at the barrier for one that cannot start would wait forever. So the workgroup count is one
//! that a probe of the same pipeline has shown to meet at the barrier, and a wait that gives up
//! voids the call instead of hanging. Off on CPU adapters (lavapipe runs a dispatch's
//! workgroups on a few threads) and past [`MAX_ATOMS`], where a step's pairs cost more than
//! its passes and fewer threads than atoms would only slow it.

use super::{SimError, Simulation};
use crate::kernels::KernelId;

/// How the fused lj-verlet steps of a `run` call are dispatched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resident {
    /// Six passes a step, as the fused lj-verlet step.
    Off,
    /// Resident dispatches on a GPU adapter for at most [`MAX_ATOMS`] atoms, with the most
    /// workgroups of [`CANDIDATES`] (no more than the atoms fill) that a probe shows resident
    /// together; otherwise off, with the reason recorded.
    Auto,
    /// Resident dispatches of this many workgroups, which a probe must show resident together
    /// (an error otherwise).
    Groups(u32),
}

impl std::str::FromStr for Resident {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "off" => Ok(Resident::Off),
            "auto" => Ok(Resident::Auto),
            _ => match s.parse::<u32>() {
                Ok(g) if (1..=65535).contains(&g) => Ok(Resident::Groups(g)),
                _ => Err(format!(
                    "{s:?}: expected off, auto or a workgroup count from 1 to 65535"
                )),
            },
        }
    }
}

/// The largest system that runs resident under `auto`.
pub const MAX_ATOMS: usize = 262_144;

/// Workgroup counts that `auto` probes, largest first.
pub const CANDIDATES: [u32; 4] = [1024, 512, 256, 128];

/// Barriers of one probe.
const PROBE_BARRIERS: u32 = 8;

/// Steps per round assumed before a call has measured its own (rounds are cheap when empty).
pub(super) const FIRST_INTERVAL: f64 = 4.0;

impl Simulation<'_> {
    /// Settles `resident_groups` from the options, the adapter and the probes.
    pub(super) fn choose_resident(&mut self) -> Result<(), SimError> {
        if self.opts.resident == Resident::Off {
            return Ok(());
        }
        let scene = format!("{} atoms", self.state.n_atoms);
        if self.fused_force() != Some(KernelId::LjVerlet) {
            if let Resident::Groups(_) = self.opts.resident {
                return Err(SimError::Unsupported {
                    scene,
                    message: "resident steps run fused lj-verlet steps only (--lj-kernel lj-verlet, a periodic box, not --unfused)".into(),
                });
            }
            self.resident_note = Some("off: the plan's steps are not fused lj-verlet steps".into());
            return Ok(());
        }
        let n = self.state.n_atoms as usize;
        let wg = self.opts.workgroup;
        match self.opts.resident {
            Resident::Off => {}
            Resident::Groups(g) => {
                if !self.probe_resident(g)? {
                    return Err(SimError::Unsupported {
                        scene,
                        message: format!(
                            "{g} workgroups of {wg} threads did not all meet at a barrier across the dispatch: they are not resident together on this adapter; use fewer, or --resident off"
                        ),
                    });
                }
                self.resident_groups = Some(g);
                self.resident_note = Some(format!(
                    "on: {g} workgroups of {wg} threads, resident together (probe passed)"
                ));
            }
            Resident::Auto => {
                if self.ctx.record.device_type == "Cpu" {
                    self.resident_note = Some(
                        "off: a CPU adapter runs a dispatch's workgroups on a few threads".into(),
                    );
                } else if n > MAX_ATOMS {
                    self.resident_note = Some(format!(
                        "off: {n} atoms, more than {MAX_ATOMS}, where a step's pairs outweigh its passes"
                    ));
                } else {
                    let needed = (n as u64).div_ceil(wg as u64).max(1) as u32;
                    let mut tried = Vec::new();
                    for g in CANDIDATES.map(|c| c.min(needed)) {
                        if tried.contains(&g) {
                            continue;
                        }
                        tried.push(g);
                        if self.probe_resident(g)? {
                            self.resident_groups = Some(g);
                            self.resident_note = Some(format!(
                                "on: {g} workgroups of {wg} threads, resident together (probe passed)"
                            ));
                            return Ok(());
                        }
                    }
                    self.resident_note = Some(format!(
                        "off: no probe passed ({tried:?} workgroups of {wg})"
                    ));
                }
            }
        }
        Ok(())
    }

    /// Whether `groups` workgroups of the resident pipeline all meet at its barrier.
    fn probe_resident(&mut self, groups: u32) -> Result<bool, SimError> {
        let key = self.key(KernelId::LjVerlet);
        let ctx = self.ctx;
        let (pipelines, atoms, list) = self.pipelines.verlet_for(ctx, &mut self.state, key)?;
        list.start_resident(ctx, 0, PROBE_BARRIERS);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        pipelines.encode_resident(ctx, &mut enc, atoms, list, key.options, groups, 1)?;
        ctx.queue.submit([enc.finish()]);
        let (_, timed_out) = list.resident_progress(ctx)?;
        Ok(!timed_out)
    }

    /// `steps` fused lj-verlet steps (at least 2): step 0's opening kick, drift and lj-verlet
    /// call as the fused plan does them, then rounds of resident dispatches and gated rebuilds
    /// until the steps are done, then the closing kick. The state after is the fused plan's.
    pub(super) fn run_resident(&mut self, steps: u32, groups: u32) -> Result<(), SimError> {
        let ctx = self.ctx;
        let target = steps - 1;
        let open = self.step_keys(Some(KernelId::LjVerlet), 0, steps);
        let key = self.key(KernelId::LjVerlet);
        self.state.set_params(ctx, self.opts.workgroup, self.step);
        let builds_before = self.verlet_builds()?;
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        self.pipelines
            .encode_plan(ctx, &mut enc, &mut self.state, &open, None)?;
        let mut rounds = rounds_for(target, self.resident_interval);
        let mut recorded = 0;
        loop {
            let (pipelines, atoms, list) = self.pipelines.verlet_for(ctx, &mut self.state, key)?;
            if recorded == 0 {
                list.start_resident(ctx, target, 0);
            }
            pipelines.encode_resident(ctx, &mut enc, atoms, list, key.options, groups, rounds)?;
            ctx.queue.submit([enc.finish()]);
            recorded += rounds;
            let (done, timed_out) = list.resident_progress(ctx)?;
            if timed_out {
                return Err(SimError::Unsupported {
                    scene: format!("{} atoms", self.state.n_atoms),
                    message: format!(
                        "a wait at the resident steps' barrier gave up ({groups} workgroups): they were not all resident, and the call's state is void; rerun with --resident off"
                    ),
                });
            }
            if done >= target {
                break;
            }
            // Every round was used: at least one more per rebuild still to come.
            let interval = (done as f64 / recorded as f64).max(1.0);
            rounds = rounds_for(target - done, interval);
            enc = ctx.device.create_command_encoder(&Default::default());
        }
        let used = self.verlet_builds()?.saturating_sub(builds_before) + 1;
        self.resident_interval = (target as f64 / used as f64).max(1.0);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let close = [self.key(KernelId::LjKick)];
        self.pipelines
            .encode_plan(ctx, &mut enc, &mut self.state, &close, None)?;
        ctx.queue.submit([enc.finish()]);
        self.step += steps;
        self.fused_steps += target as u64;
        Ok(())
    }

    fn verlet_builds(&self) -> Result<u32, SimError> {
        Ok(self
            .state
            .verlet_stats(self.ctx)?
            .first()
            .map_or(0, |s| s.builds))
    }
}

/// Rounds to record for `steps` steps at about `interval` steps a round: a quarter more, and two
/// spare (an empty round costs a dispatch that returns at once and four that do nothing).
fn rounds_for(steps: u32, interval: f64) -> u32 {
    ((steps as f64 / interval.max(1.0)) * 1.25).ceil() as u32 + 2
}
