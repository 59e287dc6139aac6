//! What each scene needs: the kernels its physics runs, each one's measured cost on that scene,
//! and what the assignment's full step would cost there instead. The evidence for "model no
//! more than a scene needs". Data: `data/scenes/*.json`, one sweep per builtin scene with
//! `--atoms scene` (the scene's own atoms), the detection timed alone and with each response.

use std::fmt::Write as _;

use atoms_bench::kernels::{KernelId, Role};

use crate::data::{DataFile, Point, SweepDoc};
use crate::stats::{cell, fmt_ci, fmt_n, fmt_pct, fmt_ratio, fmt_time_ns};

/// The assignment's full step, short of Lennard-Jones: detection with the elastic response (its
/// rotation), the walls, gravity, the position update and the sphere mesh.
const FULL_STEP: [KernelId; 7] = [
    KernelId::CollisionV3,
    KernelId::ContactSelect,
    KernelId::ElasticRotation,
    KernelId::Border,
    KernelId::Gravity,
    KernelId::UpdatePositionAtom,
    KernelId::MoveVertices,
];

/// A step's cost, term by term: the measured point of each part (the detection and its
/// response are timed together, as one point `collision-v3+RESPONSE`).
struct StepCost<'d> {
    parts: Vec<(String, Option<&'d Point>)>,
}

impl StepCost<'_> {
    /// The sum of the parts' median times, if every part was measured.
    fn total_ns(&self) -> Option<f64> {
        self.parts
            .iter()
            .map(|(_, p)| p.and_then(median_ns))
            .sum::<Option<f64>>()
    }

    fn names(&self) -> String {
        let names: Vec<&str> = self.parts.iter().map(|(n, _)| n.as_str()).collect();
        names.join(" + ")
    }
}

fn median_ns(p: &Point) -> Option<f64> {
    p.timing
        .as_ref()
        .filter(|_| p.status.is_timed())
        .map(|t| t.median_ns)
}

/// A collision response: timed with the detection before it, as one point.
fn is_response(k: KernelId) -> bool {
    matches!(
        k,
        KernelId::Freeze | KernelId::ElasticRotation | KernelId::ElasticProjection
    )
}

/// The parts of a step of `kernels` and the points of `doc` that measured them.
fn cost<'d>(doc: &'d SweepDoc, kernels: &[KernelId]) -> StepCost<'d> {
    let find = |name: &str| doc.points.iter().find(|p| p.kernel == name && !p.is_auto());
    let detection = kernels.iter().find(|k| k.facts().role == Role::Detection);
    let response = kernels.iter().find(|k| is_response(**k));
    let mut parts = Vec::new();
    if let Some(d) = detection {
        let name = match response {
            Some(r) => format!("{}+{}", d.name(), r.name()),
            None => d.name().to_string(),
        };
        let point = find(&name);
        parts.push((name, point));
    }
    let mut seen = Vec::new();
    for k in kernels {
        let with_detection =
            k.facts().role == Role::Detection || is_response(*k) || *k == KernelId::ContactSelect;
        if with_detection || seen.contains(k) {
            continue;
        }
        seen.push(*k);
        parts.push((k.name().to_string(), find(k.name())));
    }
    StepCost { parts }
}

/// The scene of a per-scene sweep (its points' scene, the calibration left aside) and its step.
fn scene_of(doc: &SweepDoc) -> Option<(String, u64, Vec<KernelId>)> {
    let p = doc.points.iter().find(|p| p.scene != "calibration")?;
    let scene = atoms_bench::scene::load(&p.scene, p.seed).ok()?;
    let kernels =
        atoms_bench::sim::plan(&scene.physics, KernelId::CollisionV3, &scene.name).ok()?;
    Some((p.scene.clone(), p.n_atoms, kernels))
}

/// The per-scene sweeps of the data directory.
fn scene_docs(files: &[DataFile]) -> Vec<(&str, &SweepDoc)> {
    files
        .iter()
        .filter_map(|f| match f {
            DataFile::Scene { file, doc } => Some((file.as_str(), doc.as_ref())),
            _ => None,
        })
        .collect()
}

/// The page: one row per scene, its step against the full step, then each scene's parts.
pub fn write_section(s: &mut String, files: &[DataFile]) {
    let docs = scene_docs(files);
    if docs.is_empty() {
        return;
    }
    s.push_str(
        "Each builtin scene runs only the kernels its physics needs (`sim::plan`): no gravity \
         kernel where g = 0, the freeze response where the scene asks for it instead of the \
         elastic one, no force kernel without `[lj]`. Each kernel was timed on the scene itself \
         (`atoms-bench sweep --scene NAME --atoms scene`, GPU timestamps, median per call); the \
         detection is timed together with its response, as the step runs them. A step's cost \
         here is the sum of its parts' medians: it leaves out what the host adds between \
         passes, which whole-step runs (`atoms-bench run`) include.\n\n\
         The full step is the assignment's, short of Lennard-Jones: \
         collision-v3 + the elastic rotation (8 contact-select rounds), the walls, gravity, the \
         position update and the sphere mesh.\n\n\
         | scene | N | its step | its step, measured | the full step | full / its | device | file |\n\
         | --- | ---: | --- | ---: | ---: | ---: | --- | --- |\n",
    );
    let mut details = String::new();
    for (file, doc) in &docs {
        let Some((scene, n, kernels)) = scene_of(doc) else {
            let _ = writeln!(
                s,
                "| — | — | not a builtin scene this build knows | — | — | — | {} | `{file}` |",
                cell(&doc.adapter.name)
            );
            continue;
        };
        let (its, full) = (cost(doc, &kernels), cost(doc, &FULL_STEP));
        let ratio = match (its.total_ns(), full.total_ns()) {
            (Some(a), Some(b)) if a > 0.0 => fmt_ratio(b / a),
            _ => "—".into(),
        };
        let time = |c: &StepCost| {
            c.total_ns()
                .map(fmt_time_ns)
                .unwrap_or("not measured".into())
        };
        let _ = writeln!(
            s,
            "| `{scene}` | {} | {} | {} | {} | {ratio} | {} | `{file}` |",
            fmt_n(n),
            cell(&its.names()),
            time(&its),
            time(&full),
            cell(&doc.adapter.name),
        );
        parts_table(&mut details, &scene, &its, &full);
        what_it_skips(&mut details, &its, &full);
    }
    s.push('\n');
    s.push_str(&details);
}

/// One scene's parts: each kernel (or detection + response) with its time, in its step, in
/// the full step, or in both.
fn parts_table(s: &mut String, scene: &str, its: &StepCost, full: &StepCost) {
    let _ = write!(
        s,
        "### `{scene}`\n\n| part | time per call | 95% CI of the median | in its step | in the full step |\n| --- | ---: | --- | :---: | :---: |\n"
    );
    let mut names: Vec<(&str, Option<&Point>)> = Vec::new();
    for (name, p) in its.parts.iter().chain(&full.parts) {
        if !names.iter().any(|(n, _)| n == name) {
            names.push((name, *p));
        }
    }
    for (name, p) in names {
        let has = |c: &StepCost| {
            if c.parts.iter().any(|(n, _)| n == name) {
                "yes"
            } else {
                ""
            }
        };
        let median = p.and_then(median_ns);
        let time = median
            .map(fmt_time_ns)
            .unwrap_or_else(|| "not measured".into());
        let samples = p
            .and_then(|p| p.timing.as_ref())
            .map(|t| t.samples_ns.as_slice());
        let ci = fmt_ci(samples.unwrap_or(&[]), median);
        let _ = writeln!(
            s,
            "| `{name}` | {time} | {ci} | {} | {} |",
            has(its),
            has(full)
        );
    }
    s.push('\n');
}

/// One sentence: what the scene's step leaves out of the full step and what that saves, and
/// which part its time goes to.
fn what_it_skips(s: &mut String, its: &StepCost, full: &StepCost) {
    let skipped: Vec<String> = full
        .parts
        .iter()
        .filter(|(n, _)| !its.parts.iter().any(|(m, _)| m == n))
        .map(|(n, p)| match p.and_then(median_ns) {
            Some(t) => format!("`{n}` ({})", fmt_time_ns(t)),
            None => format!("`{n}` (not measured)"),
        })
        .collect();
    let largest = its
        .parts
        .iter()
        .filter_map(|(n, p)| Some((n, p.and_then(median_ns)?)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let mut line = match skipped.as_slice() {
        [] => "Its step is the full step.".to_string(),
        _ => format!("Its step leaves out {}.", skipped.join(", ")),
    };
    if let (Some((name, t)), Some(total)) = (largest, its.total_ns()) {
        line.push_str(&format!(
            " Its largest part is `{name}`, {} of its step.",
            fmt_pct(t / total)
        ));
    }
    s.push_str(&line);
    s.push_str("\n\n");
}
