//! The stability studies (`atoms-bench study`) at small sizes: each study must show the failure
//! it provokes, and must not show it where the physics says it cannot happen.

use atoms_bench::bench::study::{
    self, ClustersParams, SingularityParams, StickingParams, StudyDocument, StudyName,
    TunnellingParams,
};
use atoms_bench::cpu::elastic::Method;
use atoms_bench::sim::ContactScheme;

use crate::{gpu, gpu_lock};

/// Away from −x both methods agree with f64 to f32 rounding; near −x the rotation's 1/(1 + x_i)
/// blows its error up, and below the f32 spacing of 1 + x_i the identity fallback takes over
/// with an error of about sqrt(2δ); the projection never leaves f32 rounding.
#[test]
fn singularity_ruins_the_rotation_but_not_the_projection() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let params = SingularityParams {
        deltas: vec![1e-1, 1e-3, 1e-5, 2e-7, 1e-8],
        pairs_per_delta: 16,
        speed: 0.03,
        seed: 3,
    };
    let r = study::singularity(ctx, &params).unwrap();
    for p in &r.points {
        println!(
            "δ = {:.2e}: rotation {:.2e} (median {:.2e}), projection {:.2e}",
            p.delta_achieved, p.rotation_max, p.rotation_median, p.projection_max
        );
        assert!(
            p.projection_max < 1e-5,
            "projection error {:.3e} at δ = {:.2e}",
            p.projection_max,
            p.delta
        );
        assert!(
            (p.delta_achieved / p.delta - 1.0).abs() < 0.1,
            "δ {:.3e} asked, {:.3e} given",
            p.delta,
            p.delta_achieved
        );
    }
    let (first, last) = (&r.points[0], &r.points[r.points.len() - 1]);
    assert!(
        first.rotation_max < 1e-5,
        "rotation at δ = 0.1 is accurate: {:.3e}",
        first.rotation_max
    );
    assert!(
        last.rotation_max > 20.0 * first.rotation_max,
        "rotation at δ = 1e-8 ({:.3e}) against δ = 0.1 ({:.3e})",
        last.rotation_max,
        first.rotation_max
    );
    let worst = r.points.iter().map(|p| p.rotation_max).fold(0.0, f64::max);
    assert!(
        worst > 1e-2,
        "near −x the rotation loses all precision: worst {worst:.3e}"
    );

    // The document: kind, study, the series the report looks for, finite points.
    let doc = StudyDocument::new(ctx, r.outcome(), vec!["test".into()]);
    let json: serde_json::Value = serde_json::to_value(&doc).unwrap();
    assert_eq!(json["kind"], "study");
    assert_eq!(json["study"], "singularity");
    assert_eq!(json["schema_version"], 1);
    let names: Vec<&str> = json["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"rotation") && names.contains(&"projection"),
        "{names:?}"
    );
    for s in json["series"].as_array().unwrap() {
        assert_eq!(s["points"].as_array().unwrap().len(), params.deltas.len());
    }
}

/// Binomial tolerance for a fraction measured on n pairs against its expectation p.
fn tolerance(p: f64, n: usize) -> f64 {
    4.0 * (p * (1.0 - p) / n as f64).sqrt() + 1.0 / n as f64
}

#[test]
fn tunnelling_misses_follow_the_uniform_phase_model() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let params = TunnellingParams {
        ratios: vec![0.1, 0.25, 0.45, 1.0, 1.5, 1.9, 3.0],
        pairs: 512,
        head_on_pairs: 64,
        seed: 5,
    };
    let r = study::tunnelling(ctx, &params).unwrap();
    for p in &r.points {
        let (f, e) = (p.missed_fraction(), p.expected);
        println!(
            "s/2r = {}: missed {}/{} = {f:.4} (expected {e:.4}), head-on {}/{} (expected {:.3})",
            p.ratio, p.missed, p.pairs, p.head_on_missed, p.head_on_pairs, p.head_on_expected
        );
        assert_eq!(p.pairs, params.pairs);
        assert!(
            (f - e).abs() <= tolerance(e, p.pairs),
            "s/2r = {}: measured {f:.4}, expected {e:.4}",
            p.ratio
        );
        // A head-on pair overlaps over 4r of its relative path: it cannot be missed below s = 4r.
        if p.ratio < 2.0 {
            assert_eq!(
                p.head_on_missed, 0,
                "head-on pairs missed at s/2r = {}",
                p.ratio
            );
        } else {
            let e = p.head_on_expected;
            assert!(
                (p.head_on_missed_fraction() - e).abs() <= tolerance(e, p.head_on_pairs),
                "head-on at s/2r = {}",
                p.ratio
            );
        }
        // Below s/(2r) = 0.5 only grazing pairs (b within s²/(32r) of 2r) can slip through.
        if p.ratio < 0.5 {
            assert!(f <= 0.01, "s/2r = {}: {f:.4} of the pairs missed", p.ratio);
        }
    }
    let fast = r.points.iter().find(|p| p.ratio == 3.0).unwrap();
    assert!(
        fast.missed > 0 && fast.head_on_missed > 0,
        "at s/2r = 3 pairs tunnel"
    );
}

#[test]
fn sequential_conserves_energy_and_jacobi_does_not_in_clusters() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let params = ClustersParams {
        n_atoms: 1024,
        contacts: vec![0.5, 2.0, 6.0],
        seed: 2,
        timing: None,
    };
    let r = study::clusters(ctx, &params).unwrap();
    for q in &r.points {
        println!(
            "{:?} {:?}: {:.2} contacts/atom, ΔE/E {:+.3e}, |Δp|/|p| {:.3e}, unresolved {}/{}, dropped {}",
            q.scheme, q.method, q.mean_contacts, q.energy_change, q.momentum_change, q.unresolved, q.pairs, q.dropped_contacts
        );
    }
    let seq: Vec<_> = r.of(ContactScheme::Sequential, Method::Rotation).collect();
    let jac: Vec<_> = r.of(ContactScheme::Jacobi, Method::Rotation).collect();
    let proj: Vec<_> = r
        .of(ContactScheme::Sequential, Method::Projection)
        .collect();
    assert_eq!((seq.len(), jac.len(), proj.len()), (3, 3, 3));
    assert!(
        seq[0].mean_contacts < seq[1].mean_contacts && seq[1].mean_contacts < seq[2].mean_contacts
    );
    assert!(
        seq[1].mean_contacts > 1.0,
        "moderate density: {} contacts per atom",
        seq[1].mean_contacts
    );
    for q in seq.iter().chain(&proj) {
        assert!(
            q.energy_change.abs() < 1e-5,
            "sequential {:?} at {:.2} contacts: ΔE/E {:.3e}",
            q.method,
            q.mean_contacts,
            q.energy_change
        );
    }
    for q in &proj {
        assert!(
            q.momentum_change < 1e-6,
            "sequential projection at {:.2} contacts: |Δp|/|p| {:.3e}",
            q.mean_contacts,
            q.momentum_change
        );
    }
    let je: Vec<f64> = jac.iter().map(|q| q.energy_change.abs()).collect();
    assert!(
        je[0] < je[1] && je[1] < je[2],
        "Jacobi's energy error grows with the contacts: {je:?}"
    );
    assert!(
        je[2] > 1e-2 && je[2] > 1e3 * seq[2].energy_change.abs(),
        "Jacobi at {:.2} contacts: {:.3e}",
        jac[2].mean_contacts,
        je[2]
    );
}

#[test]
fn approach_test_keeps_overlaps_from_piling_up() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let params = StickingParams {
        scene: "gas:n=500,layout=random,density=2".into(),
        steps: 100,
        every: 5,
        seed: 4,
    };
    let r = study::sticking(ctx, &params).unwrap();
    let (w0, w1) = (r.with_test[0].1, r.with_test.last().unwrap().1);
    let (n0, n1) = (r.without_test[0].1, r.without_test.last().unwrap().1);
    println!("overlapping pairs, step 0 -> {}: with the approach test {w0} -> {w1}, without {n0} -> {n1}", r.with_test.last().unwrap().0);
    assert_eq!(w0, n0, "both runs start from the same state");
    assert_eq!(r.with_test.len(), 21, "steps 0, 5, ..., 95 and 99");
    assert!(n0 > 50, "the gas starts with many overlaps: {n0}");
    assert!(
        n1 * 2 > n0,
        "without the test overlapping pairs stay together: {n0} -> {n1}"
    );
    assert!(
        w1 * 4 < n1,
        "with the test the overlaps resolve: {w1} against {n1}"
    );
}

#[test]
fn study_command_rejects_unknown_names() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
        .args(["study", "nope"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for name in StudyName::ALL.iter().chain(&StudyName::LJ) {
        assert!(err.contains(name.name()), "{err}");
    }
}

/// One study format: every committed study, the LJ ones included, reads back as the
/// `StudyDocument` that `atoms-bench study` writes, and names its study.
#[test]
fn every_committed_study_is_a_study_document() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/report/data");
    let mut seen = Vec::new();
    for e in std::fs::read_dir(data).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.starts_with("study-") && name.ends_with(".json")) {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let doc: StudyDocument =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            name.contains(doc.study.name()),
            "{name} holds {}",
            doc.study
        );
        seen.push(doc.study);
    }
    for name in StudyName::ALL.iter().chain(&StudyName::LJ) {
        assert!(seen.contains(name), "no committed study {name}");
    }
}
