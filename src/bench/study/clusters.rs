//! Dense clusters: see the module documentation of `bench::study`.

use std::f64::consts::PI;

use wgpu::util::DeviceExt;

use super::{
    bad, f32r, param, sim_err, widen, Series, StudyError, StudyName, StudyOutcome, MAX_STUDY_ATOMS,
};
use crate::bench::stats::Summary;
use crate::bench::timing::{self, TimingMethod, TimingSettings};
use crate::cpu::elastic::{self, Method};
use crate::gpu::{GpuContext, GpuError, SoaState};
use crate::kernels::pipelines::PipelineKey;
use crate::kernels::{Family, KernelId};
use crate::scene::{self, Response, ATOM_RADIUS};
use crate::sim::{self, ContactScheme, SimOptions, Simulation, CONTACT_ROUNDS};
use crate::vec3::{norm, sub};

/// Volume of the sphere of radius 2r around an atom inside which another centre is a contact,
/// in cubic length units: a uniform gas of number density D has D times this many contacts per
/// atom on average.
pub fn contact_volume() -> f64 {
    4.0 / 3.0 * PI * (2.0 * ATOM_RADIUS).powi(3)
}

#[derive(Clone, Debug, PartialEq)]
pub struct ClustersParams {
    pub n_atoms: usize,
    /// Mean contacts per atom aimed at; the density of each gas is this over [`contact_volume`].
    pub contacts: Vec<f64>,
    pub seed: u64,
    /// GPU timing of detection + response, or None to skip it (tests).
    pub timing: Option<TimingSettings>,
}

impl ClustersParams {
    /// 4096 atoms, 8 densities from 0.1 to 8 mean contacts per atom, short timing budgets.
    pub fn standard(seed: u64) -> Self {
        Self {
            n_atoms: 4096,
            contacts: (0..8).map(|k| 0.1 * 80f64.powf(k as f64 / 7.0)).collect(),
            seed,
            timing: Some(TimingSettings {
                warmup: 2,
                warmup_s: 0.0,
                warmup_settle_s: 0.0,
                min_samples: 5,
                max_samples: 200,
                target_rel_noise: 0.01,
                budget_s: 0.6,
            }),
        }
    }
}

/// The runs of every density: the two schemes with the assignment's rotation (timed), and the
/// sequential scheme with the projection, which separates the scheme's conservation error
/// from the method's rounding.
const CLUSTER_RUNS: [(ContactScheme, Method); 3] = [
    (ContactScheme::Sequential, Method::Rotation),
    (ContactScheme::Jacobi, Method::Rotation),
    (ContactScheme::Sequential, Method::Projection),
];

#[derive(Clone, Debug, PartialEq)]
pub struct ClusterPoint {
    pub scheme: ContactScheme,
    pub method: Method,
    /// Number density of the gas, atoms per cubic length unit.
    pub density: f64,
    pub n_atoms: usize,
    /// Colliding pairs found by detection (GPU pair list, or the f64 twin's set when the list
    /// overflowed).
    pub pairs: usize,
    pub pairs_from_twin: bool,
    /// 2·pairs / N.
    pub mean_contacts: f64,
    /// (E_after − E_before) / E_before of the total kinetic energy (signed).
    pub energy_change: f64,
    /// |p_after − p_before| / |p_before| of the total momentum.
    pub momentum_change: f64,
    /// Pairs still approaching after the response.
    pub unresolved: usize,
    /// Contacts dropped because an atom had more than the per-atom capacity.
    pub dropped_contacts: u64,
    /// Median GPU time of detection + response (ns), when timed.
    pub time_ns: Option<f64>,
    /// Relative noise of that median, 1.4826·MAD / (median·√n).
    pub time_rel_noise: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ClustersResult {
    pub params: ClustersParams,
    pub points: Vec<ClusterPoint>,
    /// Median GPU time of detection alone per density (ns) and its relative noise, when timed.
    pub detection_ns: Vec<(f64, Option<Summary>)>,
    pub timing_method: Option<TimingMethod>,
}

/// Median time of one call of `kernels` (detection first), in ns. Every call first restores the
/// speeds from `speed0` and clears the detection buffers (both outside the timed passes), so
/// each call resolves the same contacts as the measured step, not a state already resolved.
fn time_kernels(
    ctx: &GpuContext,
    settings: &TimingSettings,
    simulation: &mut Simulation<'_>,
    speed0: &wgpu::Buffer,
    kernels: &[KernelId],
) -> Result<(Option<Summary>, TimingMethod), GpuError> {
    // The keys and pipelines the step itself uses (compiled already, so no compilation lands in
    // the timing): with an elastic response the detection records the contacts it reads.
    let plan: Vec<PipelineKey> = kernels.iter().map(|&k| simulation.key(k)).collect();
    let (pipelines, state) = (&mut simulation.pipelines, &mut simulation.state);
    let measured = timing::measure(ctx, settings, false, |enc, ts| {
        enc.copy_buffer_to_buffer(speed0, 0, &state.speed, 0, None);
        pipelines.encode_plan(ctx, enc, state, &plan, ts)
    })?;
    Ok((measured.samples.summary(), measured.method))
}

/// Conservation error and cost of the multi-contact schemes as the contacts per atom grow.
///
/// For each density, `gas:n=N,layout=random,density=D` (uniform centres, overlaps allowed) gets
/// an elastic response; for each run (sequential and Jacobi with the rotation, sequential with
/// the projection) one step's detection and response run on the GPU (no walls, no position
/// update), and the read-back speeds give the change of total kinetic energy and momentum. Pairs of the detection's list that still approach after the
/// response are unresolved: the sequential scheme leaves the ones its fixed number of rounds
/// did not reach and those a later exchange of one of their atoms turned around (a contact is
/// resolved at most once per step); the Jacobi pass leaves those its simultaneous impulses did
/// not separate.
/// The sizes a clusters study takes: 2 to MAX_STUDY_ATOMS atoms, 0 to 20 contacts per atom.
fn check_params(p: &ClustersParams) -> Result<(), StudyError> {
    let study = StudyName::Clusters;
    if p.n_atoms < 2 || p.n_atoms > MAX_STUDY_ATOMS {
        return Err(bad(
            study,
            format!(
                "n_atoms must be in 2..={MAX_STUDY_ATOMS}, got {}",
                p.n_atoms
            ),
        ));
    }
    if p.contacts.is_empty()
        || p.contacts
            .iter()
            .any(|c| !(c.is_finite() && *c > 0.0 && *c <= 20.0))
    {
        return Err(bad(
            study,
            format!(
                "mean contacts per atom must be in (0, 20]; got {:?}",
                p.contacts
            ),
        ));
    }
    Ok(())
}

/// The colliding pairs of one step and what the response left of them.
struct StepPairs {
    pairs: Vec<(u32, u32)>,
    /// Counted on the f64 twin's pair set: the GPU's list overflowed.
    from_twin: bool,
    /// Pairs still approaching after the response.
    unresolved: usize,
}

/// The colliding pairs of one step (the GPU's list, or the f64 twin's set of the same f32
/// positions where the list overflowed: the flag says which) and how many of them are still
/// approaching after the response.
fn pairs_after(
    ctx: &GpuContext,
    simulation: &Simulation,
    before: &SoaState,
    after: &SoaState,
) -> Result<StepPairs, StudyError> {
    let study = StudyName::Clusters;
    let (pairs, from_twin) = match simulation
        .state
        .read_pairs(ctx)
        .map_err(sim_err(study, "reading the pair list"))?
    {
        Ok(pairs) => (pairs, false),
        Err(_) => {
            let sets =
                crate::cpu::collision::colliding_pairs_grid(&before.pos_aos(), f32r(ATOM_RADIUS));
            let mut all: Vec<(u32, u32)> = sets.certain.into_iter().chain(sets.ambiguous).collect();
            all.sort_unstable();
            (all, true)
        }
    };
    let unresolved = pairs
        .iter()
        .filter(|&&(i, j)| {
            let (i, j) = (i as usize, j as usize);
            elastic::approaching(
                widen(after.pos_of(i)),
                widen(after.pos_of(j)),
                widen(after.speed_of(i)),
                widen(after.speed_of(j)),
            )
        })
        .count();
    Ok(StepPairs {
        pairs,
        from_twin,
        unresolved,
    })
}

pub fn clusters(ctx: &GpuContext, p: &ClustersParams) -> Result<ClustersResult, StudyError> {
    let study = StudyName::Clusters;
    check_params(p)?;
    let mut points = Vec::new();
    let mut detection_ns = Vec::new();
    let mut timing_method = None;
    for &target in &p.contacts {
        let density = target / contact_volume();
        let spec = format!("gas:n={},layout=random,density={density}", p.n_atoms);
        let base = scene::load(&spec, p.seed).map_err(|source| StudyError::Scene {
            study: study.name(),
            spec: spec.clone(),
            source: Box::new(source),
        })?;
        let mut det_time: Option<Summary> = None;
        for (scheme, method) in CLUSTER_RUNS {
            let mut scene = base.clone();
            let mut physics = scene.physics;
            physics.response = if method == Method::Rotation {
                Response::ElasticRotation
            } else {
                Response::ElasticProjection
            };
            physics.move_vertices = false;
            physics.gravity = 0.0;
            scene.set_physics(physics);
            let opts = SimOptions {
                detection: KernelId::CollisionV3,
                contact_scheme: scheme,
                approach_test: true,
                ..SimOptions::default()
            };
            let mut simulation = Simulation::new(ctx, &scene, opts)
                .map_err(sim_err(study, format!("creating the simulation of {spec}")))?;
            let kernels: Vec<KernelId> = simulation
                .kernels
                .iter()
                .copied()
                .filter(|k| matches!(k.family(), Family::Collision | Family::Response))
                .collect();
            let before = simulation
                .state
                .read_soa(ctx)
                .map_err(sim_err(study, "reading the initial state"))?;
            simulation.run_kernels(&kernels).map_err(sim_err(
                study,
                format!("running detection and response on {spec}"),
            ))?;
            let after = simulation
                .state
                .read_soa(ctx)
                .map_err(sim_err(study, "reading the speeds back"))?;
            let dropped = simulation
                .state
                .read_contact_overflow(ctx)
                .map_err(sim_err(study, "reading the contact overflow counter"))?
                as u64;
            let StepPairs {
                pairs,
                from_twin,
                unresolved,
            } = pairs_after(ctx, &simulation, &before, &after)?;
            let (s0, s1) = (sim::summarize(&before, 0), sim::summarize(&after, 0));
            let timed = match &p.timing {
                Some(settings) => {
                    let speed0 = ctx
                        .device
                        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("atoms:study:speed0"),
                            contents: bytemuck::cast_slice(&before.speed),
                            usage: wgpu::BufferUsages::COPY_SRC,
                        });
                    let (t, m) =
                        time_kernels(ctx, settings, &mut simulation, &speed0, &kernels).map_err(
                            sim_err(study, format!("timing {} on {spec}", scheme_name(scheme))),
                        )?;
                    timing_method = Some(m);
                    if (scheme, method) == (ContactScheme::Sequential, Method::Rotation) {
                        let detection: Vec<KernelId> = kernels
                            .iter()
                            .copied()
                            .filter(|k| k.is_detection())
                            .collect();
                        det_time =
                            time_kernels(ctx, settings, &mut simulation, &speed0, &detection)
                                .map_err(sim_err(study, format!("timing detection on {spec}")))?
                                .0;
                    }
                    t
                }
                None => None,
            };
            let (time_ns, time_rel_noise) = (timed.map(|t| t.median), timed.map(|t| t.rel_noise));
            points.push(ClusterPoint {
                scheme,
                method,
                density,
                n_atoms: p.n_atoms,
                pairs: pairs.len(),
                pairs_from_twin: from_twin,
                mean_contacts: 2.0 * pairs.len() as f64 / p.n_atoms as f64,
                energy_change: (s1.kinetic_energy - s0.kinetic_energy) / s0.kinetic_energy,
                momentum_change: norm(sub(s1.momentum, s0.momentum)) / norm(s0.momentum),
                unresolved,
                dropped_contacts: dropped,
                time_ns,
                time_rel_noise,
            });
        }
        detection_ns.push((density, det_time));
    }
    Ok(ClustersResult {
        params: p.clone(),
        points,
        detection_ns,
        timing_method,
    })
}

impl ClustersResult {
    /// The points of one run, in density order.
    pub fn of(&self, scheme: ContactScheme, method: Method) -> impl Iterator<Item = &ClusterPoint> {
        self.points
            .iter()
            .filter(move |q| q.scheme == scheme && q.method == method)
    }

    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let series = self.series();
        let notes = self.notes(&series);
        let parameters = self.parameters();
        let contacts = || self.points.iter().map(|q| q.mean_contacts);
        StudyOutcome {
            study: StudyName::Clusters,
            description: format!(
                "When an atom touches several others in one step, the contacts must be resolved without two threads writing one speed. The sequential scheme resolves them as a sequence of two-body collisions (matching rounds), which conserves kinetic energy; the Jacobi scheme applies every contact's impulse at once from the speeds at the start of the step, which conserves momentum pair by pair but not energy. Random gases of {} atoms (uniform centres, overlaps allowed) were generated at densities giving {:.2} to {:.2} contacts per atom on average. For each scheme, one step's detection (collision-v3) and elastic response (the assignment's rotation; the projection too for the sequential scheme) ran on the GPU, without walls or position update. Measured: the relative change of total kinetic energy and of total momentum, the fraction of contacts still approaching after the response, the fraction dropped by the per-atom contact capacity, and the GPU time of detection + response.",
                p.n_atoms,
                contacts().fold(f64::INFINITY, f64::min),
                contacts().fold(0.0, f64::max),
            ),
            parameters,
            series,
            notes,
        }
    }

    /// Conservation, unresolved and dropped contacts, and (when timed) the GPU times, against
    /// the mean contacts per atom.
    fn series(&self) -> Vec<Series> {
        let x_label = "mean contacts per atom (2·pairs / N)";
        let conservation = "relative change in one step";
        let fraction = "fraction of contacts";
        let time = "GPU time per call [ms]";
        let mut series = Vec::new();
        for (what, f) in [
            (
                "energy",
                (|q: &ClusterPoint| q.energy_change.abs()) as fn(&ClusterPoint) -> f64,
            ),
            ("momentum", |q: &ClusterPoint| q.momentum_change),
        ] {
            for (scheme, method) in CLUSTER_RUNS {
                let mut s = Series::new(
                    &format!("{what}, {}", run_label(scheme, method)),
                    x_label,
                    conservation,
                    true,
                    true,
                );
                for q in self.of(scheme, method) {
                    s.push(q.mean_contacts, f(q));
                }
                series.push(s);
            }
        }
        for scheme in [ContactScheme::Sequential, ContactScheme::Jacobi] {
            let mut s = Series::new(
                &format!("unresolved, {}", scheme_name(scheme)),
                x_label,
                fraction,
                true,
                true,
            );
            for q in self.of(scheme, Method::Rotation) {
                s.push(q.mean_contacts, q.unresolved as f64 / q.pairs.max(1) as f64);
            }
            series.push(s);
        }
        let mut dropped = Series::new(
            "dropped by the contact capacity",
            x_label,
            fraction,
            true,
            true,
        );
        for q in self.of(ContactScheme::Sequential, Method::Rotation) {
            dropped.push(
                q.mean_contacts,
                q.dropped_contacts as f64 / (2 * q.pairs).max(1) as f64,
            );
        }
        series.push(dropped);
        if self.points.iter().any(|q| q.time_ns.is_some()) {
            for (scheme, method) in CLUSTER_RUNS {
                let mut s = Series::new(&run_label(scheme, method), x_label, time, true, true);
                for q in self.of(scheme, method) {
                    if let Some(t) = q.time_ns {
                        s.push(q.mean_contacts, t * 1e-6);
                    }
                }
                series.push(s);
            }
            let mut det = Series::new("detection alone", x_label, time, true, true);
            for (q, (_, t)) in self
                .of(ContactScheme::Sequential, Method::Rotation)
                .zip(&self.detection_ns)
            {
                if let Some(t) = t {
                    det.push(q.mean_contacts, t.median * 1e-6);
                }
            }
            series.push(det);
        }
        series
    }

    /// The signed energy changes, what the schemes do, where contacts were dropped, the
    /// rotation's momentum error, the timing method and the exact zeros of the series.
    fn notes(&self, series: &[Series]) -> Vec<String> {
        let p = &self.params;
        let signs = |scheme: ContactScheme, method: Method| {
            let v: Vec<String> = self
                .of(scheme, method)
                .map(|q| format!("{:+.2e}", q.energy_change))
                .collect();
            v.join(", ")
        };
        let mut notes: Vec<String> = CLUSTER_RUNS
            .iter()
            .map(|&(s, m)| {
                format!(
                    "Signed energy change ΔE/E per density, {}: {}.",
                    run_label(s, m),
                    signs(s, m)
                )
            })
            .collect();
        notes.push(format!(
            "Series without a method name use the assignment's rotation. The sequential scheme runs {CONTACT_ROUNDS} matching rounds per step (contact-select + the elastic kernel each); the Jacobi scheme one elastic pass. Each atom keeps at most {} contacts; contacts beyond that are dropped and counted.",
            crate::gpu::CONTACT_CAPACITY
        ));
        if self.points.iter().any(|q| q.pairs_from_twin) {
            let at: Vec<String> = self
                .of(ContactScheme::Sequential, Method::Rotation)
                .filter(|q| q.pairs_from_twin)
                .map(|q| format!("{:.2}", q.mean_contacts))
                .collect();
            notes.push(format!("The GPU pair list (capacity 4N) overflowed at {} contacts per atom; there, pairs and unresolved contacts were counted on the f64 twin's pair set of the same f32 positions.", at.join(", ")));
        }
        let seq: Vec<&ClusterPoint> = self
            .of(ContactScheme::Sequential, Method::Rotation)
            .collect();
        let jac: Vec<&ClusterPoint> = self.of(ContactScheme::Jacobi, Method::Rotation).collect();
        let proj: Vec<&ClusterPoint> = self
            .of(ContactScheme::Sequential, Method::Projection)
            .collect();
        let dropped_at: Vec<String> = seq
            .iter()
            .zip(&jac)
            .filter(|(s, _)| s.dropped_contacts > 0)
            .map(|(s, j)| format!("{:.2} contacts per atom ({} dropped; momentum change {:.2e} Jacobi, {:.2e} sequential)", s.mean_contacts, s.dropped_contacts, j.momentum_change, s.momentum_change))
            .collect();
        if !dropped_at.is_empty() {
            notes.push(format!(
                "Contacts were dropped by the capacity at {}. The Jacobi pass sums, for each atom, the impulses of its own contact list only, so a contact dropped from one full list acts on the partner and not on the atom, and momentum is no longer conserved; the sequential scheme resolves a pair only when both atoms pick it, so a dropped contact is skipped on both sides. Which of an atom's contacts are dropped depends on the order in which the detection threads append them, so results at these densities are not reproducible bit for bit.",
                dropped_at.join("; ")
            ));
        }
        let max_of =
            |v: &[&ClusterPoint]| v.iter().map(|q| q.momentum_change).fold(0.0f64, f64::max);
        let (mr, mp) = (max_of(&seq), max_of(&proj));
        if mp > 0.0 && mr > 10.0 * mp {
            notes.push(format!(
                "With the sequential scheme the rotation's largest momentum change ({mr:.2e}) is {:.0} times the projection's ({mp:.2e}): among thousands of random pairs some lie close to −x, where the f32 rotation is inaccurate (see the singularity study), and an inaccurate M is not orthogonal, so the exchange gives the pair the momentum MᵀM(v_A + v_B) instead of v_A + v_B.",
                mr / mp
            ));
        }
        match (self.timing_method, &p.timing) {
            (Some(m), Some(t)) => notes.push(format!(
                "Times: median of at least {} calls ({}), each call detection (collision-v3) + the response kernels of one step, the speeds restored before each call outside the timed passes; the relative noise of the medians (1.4826·MAD/(median·√n)) is at most {:.1}%.",
                t.min_samples,
                match m {
                    TimingMethod::GpuTimestamp => "GPU timestamps around the passes",
                    TimingMethod::WallClock => "host wall clock around submit and wait: the adapter has no timestamps",
                },
                100.0 * self.points.iter().filter_map(|q| q.time_rel_noise).chain(self.detection_ns.iter().filter_map(|d| d.1.map(|t| t.rel_noise))).fold(0.0f64, f64::max)
            )),
            _ => notes.push("Not timed.".into()),
        }
        for s in series {
            let zeros = s.points.iter().filter(|pt| pt.1 == 0.0).count();
            if zeros > 0 {
                notes.push(format!(
                    "`{}` is exactly 0 at {zeros} of its {} points.",
                    s.name,
                    s.points.len()
                ));
            }
        }
        notes
    }

    fn parameters(&self) -> serde_json::Map<String, serde_json::Value> {
        let p = &self.params;
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "n_atoms", p.n_atoms as u64);
        param(
            &mut parameters,
            "densities",
            serde_json::Value::from(self.detection_ns.iter().map(|d| d.0).collect::<Vec<f64>>()),
        );
        param(&mut parameters, "contact_rounds", CONTACT_ROUNDS as u64);
        param(
            &mut parameters,
            "contact_capacity",
            crate::gpu::CONTACT_CAPACITY as u64,
        );
        param(&mut parameters, "detection", "collision-v3");
        parameters
    }
}

/// A run's name: the scheme, and the method where it is not the assignment's rotation.
fn run_label(scheme: ContactScheme, method: Method) -> String {
    match method {
        Method::Rotation => scheme_name(scheme).to_string(),
        Method::Projection => format!("{}, projection", scheme_name(scheme)),
    }
}

fn scheme_name(s: ContactScheme) -> &'static str {
    match s {
        ContactScheme::Sequential => "sequential",
        ContactScheme::Jacobi => "jacobi",
    }
}
