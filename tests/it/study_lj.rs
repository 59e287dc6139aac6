//! Small versions of the LJ stability studies: the measured quantities behave as the
//! integrators' theory says, so the full studies' curves mean what the report says.

use atoms_bench::bench::study::{lj, StudyOutcome};

use crate::{gpu, gpu_lock};

fn points(doc: &StudyOutcome, name: &str) -> Vec<(f64, f64)> {
    doc.series
        .iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("series {name} missing"))
        .points
        .clone()
}

#[test]
fn energy_error_grows_with_dt_and_large_steps_blow_up() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let doc = lj::lj_stability(ctx, 256, 0.2, &[0.002, 0.01, 0.05], 1).unwrap();
    println!("{:?}", doc.notes);
    for form in ["truncated", "shifted"] {
        let vv = points(&doc, &format!("energy error, velocity Verlet, {form}"));
        let blown = points(
            &doc,
            &format!(
                "blow-up (|dE/E| > {}), velocity Verlet, {form}",
                atoms_bench::sim::thermo::BLOW_UP
            ),
        );
        assert!(vv.len() >= 2, "{form}: {vv:?}");
        assert!(
            vv[0].1 < vv[1].1,
            "{form}: error at dt 0.002 ({}) below error at 0.01 ({})",
            vv[0].1,
            vv[1].1
        );
        assert_eq!(
            vv.len() + blown.len(),
            3,
            "{form}: every dt is a point or a blow-up"
        );
    }
    // Without the cutoff's jump, velocity Verlet's error at a small step is smaller.
    let plain = points(&doc, "energy error, velocity Verlet, truncated")[0].1;
    let shifted = points(&doc, "energy error, velocity Verlet, shifted")[0].1;
    assert!(
        shifted < plain,
        "shifted {shifted} vs truncated {plain} at dt = 0.002"
    );
}

#[test]
fn attraction_only_needs_the_collisions() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let doc = lj::lj_attraction(ctx, 300, 2000, 1).unwrap();
    let with = points(&doc, "closest approach, with elastic collisions");
    let without = points(&doc, "closest approach, without collisions");
    println!("{:?}", doc.notes);
    let last_with = with.last().unwrap().1;
    let min_without = without.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    assert!(
        last_with > 0.25,
        "with collisions atoms stay near contact: {last_with}"
    );
    assert!(
        min_without < last_with,
        "without collisions atoms come closer ({min_without} vs {last_with})"
    );
}
