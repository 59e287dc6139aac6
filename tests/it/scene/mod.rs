//! Tests of the scene module, one file per subject; the helpers they share live here.

mod builtins;
mod conf;
mod physics;

use atoms_bench::scene::*;

/// Asserts that `spec` fails to load with every fragment in the message.
pub(super) fn check_load_err(spec: &str, fragments: &[&str]) {
    match load(spec, 1) {
        Ok(scene) => panic!(
            "expected an error for {spec}, got {} atoms",
            scene.n_atoms()
        ),
        Err(e) => {
            let msg = e.to_string();
            for f in fragments {
                assert!(msg.contains(f), "missing '{f}' in: {msg}");
            }
        }
    }
}

pub(super) fn same_bits(a: &[[f64; 3]], b: &[[f64; 3]]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (0..3).all(|c| x[c].to_bits() == y[c].to_bits()))
}
