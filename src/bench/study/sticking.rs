//! Sticking: see the module documentation of `bench::study`.

use super::{bad, param, sim_err, Series, StudyError, StudyName, StudyOutcome, MAX_STUDY_ATOMS};
use crate::gpu::GpuContext;
use crate::kernels::KernelId;
use crate::scene::{self, Response};
use crate::sim::{ContactScheme, SimOptions, Simulation};

#[derive(Clone, Debug, PartialEq)]
pub struct StickingParams {
    /// A scene spec, normally a dense random gas.
    pub scene: String,
    pub steps: u32,
    /// Count the overlapping pairs every this many steps.
    pub every: u32,
    pub seed: u64,
}

impl StickingParams {
    /// 2000 atoms at density 2 (about 0.5 contacts per atom), 300 steps, counted every step.
    pub fn standard(seed: u64) -> Self {
        Self {
            scene: "gas:n=2000,layout=random,density=2".into(),
            steps: 300,
            every: 1,
            seed,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct StickingResult {
    pub params: StickingParams,
    pub n_atoms: usize,
    /// (step, overlapping pairs at the start of that step) with the approach test.
    pub with_test: Vec<(u32, u64)>,
    pub without_test: Vec<(u32, u64)>,
}

/// Overlapping pairs over time, with and without the approach test.
///
/// The scene runs with elastic-rotation and the sequential scheme, walls on. After each counted
/// step the GPU pair list (pairs closer than 2r at the start of that step) is read back; its
/// length is the number of overlapping pairs.
pub fn sticking(ctx: &GpuContext, p: &StickingParams) -> Result<StickingResult, StudyError> {
    let study = StudyName::Sticking;
    if p.steps == 0 || p.every == 0 || p.steps > 100_000 {
        return Err(bad(
            study,
            format!(
                "need 1 <= steps <= 100000 and every >= 1, got {} and {}",
                p.steps, p.every
            ),
        ));
    }
    let mut scene = scene::load(&p.scene, p.seed).map_err(|source| StudyError::Scene {
        study: study.name(),
        spec: p.scene.clone(),
        source: Box::new(source),
    })?;
    if scene.n_atoms() > MAX_STUDY_ATOMS {
        return Err(bad(
            study,
            format!(
                "{} has {} atoms, at most {MAX_STUDY_ATOMS}",
                p.scene,
                scene.n_atoms()
            ),
        ));
    }
    let mut physics = scene.physics;
    physics.response = Response::ElasticRotation;
    physics.move_vertices = false;
    physics.gravity = 0.0;
    physics.eating = false;
    scene.set_physics(physics);
    let mut runs = Vec::new();
    for approach_test in [true, false] {
        let opts = SimOptions {
            detection: KernelId::CollisionV3,
            contact_scheme: ContactScheme::Sequential,
            approach_test,
            ..SimOptions::default()
        };
        let mut simulation = Simulation::new(ctx, &scene, opts).map_err(sim_err(
            study,
            format!("creating the simulation of {}", p.scene),
        ))?;
        // Steps 0, every, 2·every, ... and the last one; the steps in between run in one batch.
        let mut targets: Vec<u32> = (0..p.steps).step_by(p.every as usize).collect();
        if targets.last() != Some(&(p.steps - 1)) {
            targets.push(p.steps - 1);
        }
        let mut counts = Vec::with_capacity(targets.len());
        let mut next = 0;
        for t in targets {
            simulation
                .run(t + 1 - next)
                .map_err(sim_err(study, format!("running steps {next} to {t}")))?;
            next = t + 1;
            let n = match simulation
                .state
                .read_pairs(ctx)
                .map_err(sim_err(study, "reading the pair list"))?
            {
                Ok(pairs) => pairs.len() as u64,
                Err(count) => count as u64,
            };
            counts.push((t, n));
        }
        runs.push(counts);
    }
    let without_test = runs.pop().unwrap_or_default();
    let with_test = runs.pop().unwrap_or_default();
    Ok(StickingResult {
        params: p.clone(),
        n_atoms: scene.n_atoms(),
        with_test,
        without_test,
    })
}

impl StickingResult {
    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "step";
        let y_label = "overlapping pairs (centres closer than 2r)";
        let mut with = Series::new("with the approach test", x_label, y_label, false, false);
        let mut without = Series::new("without the approach test", x_label, y_label, false, false);
        for &(k, n) in &self.with_test {
            with.push(k as f64, n as f64);
        }
        for &(k, n) in &self.without_test {
            without.push(k as f64, n as f64);
        }
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "scene", p.scene.clone());
        param(&mut parameters, "n_atoms", self.n_atoms as u64);
        param(&mut parameters, "steps", p.steps as u64);
        param(&mut parameters, "every", p.every as u64);
        param(&mut parameters, "method", "elastic-rotation");
        param(&mut parameters, "contact_scheme", "sequential");
        StudyOutcome {
            study: StudyName::Sticking,
            description: format!(
                "Without the approach test, a pair that still overlaps after exchanging its normal speeds exchanges them back at the next step, and so on: the pair stays together. A random gas ({}, {} atoms, uniform centres, overlaps allowed) ran {} steps with walls, elastic-rotation and the sequential contact scheme, once with the approach test (a pair responds only while (V_B − V_A)·(C_B − C_A) < 0) and once without; the number of overlapping pairs (the length of the GPU's pair list, pairs closer than 2r) was read back every {} step(s).",
                p.scene,
                self.n_atoms,
                p.steps,
                p.every
            ),
            parameters,
            series: vec![with, without],
            notes: vec!["The count at step k is taken from positions at the start of step k (detection runs before the position update).".into()],
        }
    }
}
