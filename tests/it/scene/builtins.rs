//! The builtin scenes, the scene generators (gas, fcc, lj-liquid) and their random speeds.

use std::collections::HashMap;
use std::path::PathBuf;

use atoms_bench::scene::*;

use super::{check_load_err, same_bits};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The smallest distance between two atom centres, found with a cell grid
/// so that the 16384-atom scene is checked in milliseconds.
fn min_distance(pos: &[[f64; 3]]) -> f64 {
    let cell = 1.0;
    let key = |p: [f64; 3]| p.map(|v| (v / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in pos.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i);
    }
    let mut best = f64::INFINITY;
    for (i, p) in pos.iter().enumerate() {
        let k = key(*p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &j in list {
                            if j > i {
                                best = best.min(dist(*p, pos[j]));
                            }
                        }
                    }
                }
            }
        }
    }
    best
}

/// Sums with Neumaier's compensation, so that a net momentum of 1e-14 is
/// not hidden under the rounding of a naive sum of 32000 terms.
fn exact_sum(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut comp) = (0.0f64, 0.0f64);
    for v in values {
        let t = sum + v;
        comp += if sum.abs() >= v.abs() {
            (sum - t) + v
        } else {
            (v - t) + sum
        };
        sum = t;
    }
    sum + comp
}

fn assert_inside(scene: &Scene) {
    for (i, p) in scene.pos.iter().enumerate() {
        for c in 0..3 {
            assert!(
                p[c] >= scene.min_ext[c] && p[c] <= scene.max_ext[c],
                "atom {i} outside on axis {c}: {p:?}"
            );
        }
    }
}

// ---------------------------------------------------------------- builtins

#[test]
fn builtins_load_with_documented_size_and_box() {
    let expected: &[(&str, usize, f64, f64, Response)] = &[
        ("default", 108, 0.0, 5.129928, Response::ElasticRotation),
        ("bounce", 2, 0.0, 5.0, Response::ElasticRotation),
        ("collide", 2, 0.0, 5.0, Response::ElasticRotation),
        ("plan", 401, 0.0, 5.0, Response::ElasticRotation),
        ("huge", 16384, 0.0, 27.359616, Response::Freeze),
    ];
    let listed: Vec<&str> = builtin_scenes().iter().map(|(n, _)| *n).collect();
    assert_eq!(listed, ["default", "bounce", "collide", "plan", "huge"]);
    for &(name, n, lo, hi, response) in expected {
        let s = load(name, 42).unwrap();
        assert_eq!(s.n_atoms(), n, "{name}");
        assert_eq!(s.speed.len(), n, "{name}");
        assert_eq!(s.name, name);
        assert_eq!(s.origin, format!("builtin:{name}"));
        assert_eq!(s.box_min, [lo; 3], "{name}");
        assert_eq!(s.box_max, [hi; 3], "{name}");
        assert_eq!(s.min_ext, [lo - ATOM_RADIUS; 3], "{name}");
        assert_eq!(s.max_ext, [hi + ATOM_RADIUS; 3], "{name}");
        assert_eq!(s.physics.boundary, Boundary::Walls, "{name}");
        assert_eq!(s.physics.response, response, "{name}");
        assert_inside(&s);
        assert!(min_distance(&s.pos) > 2.0 * ATOM_RADIUS, "{name} overlaps");
        // The origin loads the same scene back.
        assert_eq!(load(&s.origin, 42).unwrap(), s);
    }
}

#[test]
fn bounce_and_collide_are_as_specified() {
    let b = load("bounce", 0).unwrap();
    assert_eq!(b.pos, [[2.5, 2.5, 2.5], [4.5, 2.5, 2.5]]);
    assert_eq!(b.speed, [[0.0; 3], [-0.05, 0.0, 0.0]]);
    let c = load("collide", 0).unwrap();
    assert_eq!(c.pos, [[0.5, 2.45, 2.5], [4.5, 2.55, 2.5]]);
    assert_eq!(c.speed, [[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]]);
    assert!(b.speeds_given && c.speeds_given);
}

#[test]
fn plan_has_four_layers_and_a_falling_atom() {
    let s = load("plan", 0).unwrap();
    for (layer, (y, offset)) in [(1.0, 0.0), (1.25, 0.25), (1.5, 0.0), (1.75, 0.25)]
        .into_iter()
        .enumerate()
    {
        let atoms: Vec<_> = s.pos.iter().filter(|p| p[1] == y).collect();
        assert_eq!(atoms.len(), 100, "layer {layer}");
        for p in atoms {
            for c in [0, 2] {
                let k = (p[c] - offset) / 0.5;
                assert!(k == k.round() && (0.0..=9.0).contains(&k), "{p:?}");
            }
        }
    }
    assert_eq!(s.pos[400], [2.5, 5.0, 2.5]);
    assert_eq!(s.speed[400], [0.0, -0.03, 0.0]);
    assert!(s.speed[..400].iter().all(|v| *v == [0.0; 3]));
}

/// The text of an `S = 0` scene file with six-decimal positions, the form
/// of the generated builtins.
fn s0_text(scene: &Scene, box_max: &str) -> String {
    let mut t = format!("{}\n", scene.n_atoms());
    for _ in 0..3 {
        t.push_str(&format!("0 {box_max}\n"));
    }
    t.push_str("0\n");
    for p in &scene.pos {
        t.push_str(&format!("{:.6} {:.6} {:.6}\n", p[0], p[1], p[2]));
    }
    t
}

/// `default.conf` and `huge.conf` were written by this recipe; the test
/// keeps the files and the recipe in agreement.  Run it with
/// `ATOMS_BENCH_BLESS=1` to rewrite the files after changing the recipe.
#[test]
fn generated_builtins_match_their_recipes() {
    let default = load("fcc:cells=3,jitter=0.05,seed=1", 0).unwrap();
    let huge = load("gas:n=16384,seed=1", 0).unwrap();
    let files = [
        ("default.conf", s0_text(&default, "5.129928")),
        (
            "huge.conf",
            s0_text(&huge, &format!("{:.6}", huge.box_max[0])),
        ),
    ];
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for (file, text) in files {
        let path = dir.join(file);
        if std::env::var_os("ATOMS_BENCH_BLESS").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap();
        assert!(on_disk == text, "{file} differs from its recipe");
    }
}

#[test]
fn default_is_a_disordered_fcc_crystal() {
    let s = load("default", 0).unwrap();
    let perfect = load("fcc:cells=3", 0).unwrap();
    let mut moved = 0;
    for (p, q) in s.pos.iter().zip(&perfect.pos) {
        for c in 0..3 {
            let d = (p[c] - q[c]).abs();
            assert!(d <= 0.05 + 1e-6, "{p:?} vs {q:?}");
            if d > 1e-3 {
                moved += 1;
            }
        }
    }
    assert!(moved > 200, "only {moved} coordinates jittered");
}

// ---------------------------------------------------------------- speeds

#[test]
fn random_speeds_follow_the_rule_and_the_seed() {
    let a = load("default", 7).unwrap();
    assert!(!a.speeds_given);
    assert_eq!(a.seed, 7);
    for v in &a.speed {
        let s = dist(*v, [0.0; 3]);
        assert!((0.01 - 1e-15..=0.04 + 1e-15).contains(&s), "{s}");
    }
    let b = load("default", 7).unwrap();
    assert!(same_bits(&a.speed, &b.speed));
    let c = load("default", 8).unwrap();
    assert!(a.speed.iter().zip(&c.speed).all(|(x, y)| x != y));
    assert_eq!(a.pos, c.pos);
}

#[test]
fn random_speeds_cover_all_directions() {
    let s = load("huge", 3).unwrap();
    let mean = |c: usize| s.speed.iter().map(|v| v[c]).sum::<f64>() / s.n_atoms() as f64;
    for c in 0..3 {
        assert!(mean(c).abs() < 1e-3, "axis {c} mean {}", mean(c));
        assert!(s.speed.iter().any(|v| v[c] > 0.02));
        assert!(s.speed.iter().any(|v| v[c] < -0.02));
    }
}

#[test]
fn rng_is_splitmix64() {
    let mut rng = SplitMix64::new(1234567);
    assert_eq!(rng.next_u64(), 6457827717110365317);
    assert_eq!(rng.next_u64(), 3203168211198807973);
}

// ---------------------------------------------------------------- generators

#[test]
fn generators_are_listed() {
    let names: Vec<&str> = generators().iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["gas", "fcc", "lj-liquid"]);
    assert!(generators().iter().all(|(n, usage)| usage.starts_with(n)));
}

#[test]
fn gas_has_requested_size_density_and_no_overlap() {
    let d0 = 108.0 / 5.129928f64.powi(3);
    for (spec, n, density) in [
        ("gas:n=1000", 1000, d0),
        ("gas:n=1024", 1024, d0),
        ("gas:n=27", 27, d0),
        ("gas:n=5000,density=0.2", 5000, 0.2),
        ("gas:n=1,density=0.8", 1, 0.8),
    ] {
        let s = load(spec, 4).unwrap();
        assert_eq!(s.n_atoms(), n, "{spec}");
        assert_eq!(s.name, spec);
        assert_eq!(s.origin, spec);
        let volume: f64 = (0..3).map(|c| s.box_max[c] - s.box_min[c]).product();
        assert!((n as f64 / volume / density - 1.0).abs() < 1e-12, "{spec}");
        if n > 1 {
            assert!(min_distance(&s.pos) > 2.0 * ATOM_RADIUS, "{spec}");
        }
        // Every atom lies a full radius inside the unwidened box.
        for p in &s.pos {
            for ((v, lo), hi) in p.iter().zip(s.box_min).zip(s.box_max) {
                assert!(*v > lo + ATOM_RADIUS && *v < hi - ATOM_RADIUS, "{p:?}");
            }
        }
        assert_eq!(s.physics.response, Response::Freeze);
        assert!(s
            .speed
            .iter()
            .all(|v| (0.01 - 1e-15..=0.04 + 1e-15).contains(&dist(*v, [0.0; 3]))));
    }
}

#[test]
fn gas_is_deterministic_and_seed_key_overrides() {
    let a = load("gas:n=500", 9).unwrap();
    assert_eq!(a, load("gas:n=500", 9).unwrap());
    let b = load("gas:n=500", 10).unwrap();
    assert_ne!(a.pos, b.pos);
    let c = load("gas:n=500,seed=9", 10).unwrap();
    assert_eq!(c.seed, 9);
    assert!(same_bits(&a.pos, &c.pos) && same_bits(&a.speed, &c.speed));
    assert_eq!(c.name, "gas:n=500");
}

#[test]
fn gas_speeds_match_a_conf_file_with_random_speeds() {
    let g = load("gas:n=108", 21).unwrap();
    let d = load("default", 21).unwrap();
    assert!(same_bits(&g.speed, &d.speed));
}

#[test]
fn gas_too_dense_is_refused() {
    check_load_err(
        "gas:n=1000,density=20",
        &["gas:n=1000,density=20", "too high", "density <"],
    );
}

#[test]
fn fcc_rounds_down_and_names_the_actual_count() {
    let s = load("fcc:n=300", 1).unwrap();
    assert_eq!(s.n_atoms(), 256);
    assert_eq!(s.name, "fcc:n=256");
    assert_eq!(s.origin, "fcc:n=300");
    let s = load("fcc:cells=3", 1).unwrap();
    assert_eq!(s.n_atoms(), 108);
    assert_eq!(s.name, "fcc:n=108");
    assert_eq!(s.box_max, [3.0 * 1.709976; 3]);
    assert_eq!(s.physics.response, Response::ElasticRotation);
    let s = load("fcc:n=500,a=2", 1).unwrap();
    assert_eq!(s.n_atoms(), 500);
    assert_eq!(s.name, "fcc:n=500,a=2");
    assert_eq!(s.box_max, [10.0; 3]);
    assert!((min_distance(&s.pos) - 2.0 / 2f64.sqrt()).abs() < 1e-12);
    assert_inside(&s);
}

#[test]
fn lj_liquid_is_the_lammps_benchmark() {
    let s = load("lj-liquid:n=32000", 87287).unwrap();
    assert_eq!(s.n_atoms(), 32000);
    let a = (4.0f64 / 0.8442).cbrt();
    assert_eq!(s.box_max, [20.0 * a; 3]);
    assert_eq!(s.min_ext, s.box_min, "a periodic box is not widened");
    assert_eq!(s.max_ext, s.box_max, "a periodic box is not widened");
    assert!(s
        .pos
        .iter()
        .all(|p| p.iter().all(|&v| (0.0..20.0 * a).contains(&v))));
    let n = s.n_atoms() as f64;
    for c in 0..3 {
        let p = exact_sum(s.speed.iter().map(|v| v[c]));
        assert!(p.abs() < 1e-12, "momentum {c}: {p:e}");
    }
    let sum_sq: f64 = s.speed.iter().flat_map(|v| v.iter().map(|x| x * x)).sum();
    let t = sum_sq / (3.0 * (n - 1.0));
    assert!((t - 1.44).abs() < 1e-12, "T = {t}");
    let ph = s.physics;
    assert_eq!(ph.boundary, Boundary::Periodic);
    assert_eq!(ph.integrator, Integrator::VelocityVerlet);
    assert_eq!(ph.dt, 0.005);
    assert_eq!(ph.response, Response::None);
    assert!(!ph.move_vertices);
    assert_eq!(
        ph.lj,
        Some(LjParams {
            sigma: 1.0,
            epsilon: 1.0,
            cutoff: Some(2.5),
            attraction_only: false,
            shift: false,
            mass: 1.0
        })
    );
    // The density is the requested one.
    assert!((n / (20.0 * a).powi(3) - 0.8442).abs() < 1e-12);
    // The bare name is the benchmark itself.
    assert_eq!(load("lj-liquid", 87287).unwrap().pos, s.pos);
}

#[test]
fn lj_liquid_custom_temperature() {
    let s = load("lj-liquid:cells=4,temp=0.7,density=0.5", 2).unwrap();
    assert_eq!(s.n_atoms(), 256);
    assert_eq!(s.name, "lj-liquid:n=256,temp=0.7,density=0.5");
    let sum_sq: f64 = s.speed.iter().flat_map(|v| v.iter().map(|x| x * x)).sum();
    assert!((sum_sq / (3.0 * 255.0) - 0.7).abs() < 1e-12);
}

#[test]
fn generator_errors_name_the_spec_and_key() {
    check_load_err(
        "foam:n=10",
        &[
            "'foam:n=10'",
            "unknown generator 'foam'",
            "gas, fcc, lj-liquid",
        ],
    );
    check_load_err(
        "gas:n=10,dens=1",
        &[
            "'gas:n=10,dens=1'",
            "unknown key 'dens'",
            "n, density, layout, gravity, mesh, seed",
        ],
    );
    check_load_err(
        "gas:n=abc",
        &["'gas:n=abc'", "'n'", "whole number", "'abc'"],
    );
    check_load_err("gas:n=0", &["'n'", "from 1 to 268435456", "'0'"]);
    check_load_err("gas:n=268435457", &["'n'", "268435456"]);
    check_load_err("gas:n=10,density=-1", &["'density'", "> 0", "'-1'"]);
    check_load_err("gas:n=10,density=nan", &["'density'", "finite", "'nan'"]);
    check_load_err("gas:n=10,seed=x", &["'seed'", "'x'"]);
    check_load_err("gas:n=10,mesh=yes", &["'mesh'", "on or off", "'yes'"]);
    check_load_err(
        "gas:density=1",
        &["'gas:density=1'", "'n' is required", "gas:n=N"],
    );
    check_load_err("gas", &["'n' is required"]);
    check_load_err("gas:n=10,n=11", &["'n' is given twice"]);
    check_load_err("gas:n", &["expected key=value, found 'n'"]);
    check_load_err("fcc:n=10,cells=2", &["either n or cells"]);
    check_load_err("fcc:n=3", &["'n'", "from 4"]);
    check_load_err("fcc:cells=2,a=0.5", &["a = 0.5", "more than 2·radius"]);
    check_load_err("fcc:cells=2,jitter=0.5", &["jitter = 0.5"]);
    check_load_err("lj-liquid:temp=0", &["'temp'", "> 0", "'0'"]);
}

#[test]
fn with_atom_count_rewrites_generator_specs() {
    assert_eq!(with_atom_count("gas", 4096).unwrap(), "gas:n=4096");
    assert_eq!(
        with_atom_count("gas:n=10,density=0.5", 4096).unwrap(),
        "gas:n=4096,density=0.5"
    );
    assert_eq!(
        with_atom_count("fcc:cells=3,a=2", 500).unwrap(),
        "fcc:n=500,a=2"
    );
    assert_eq!(
        with_atom_count("lj-liquid:seed=3", 4000).unwrap(),
        "lj-liquid:n=4000,seed=3"
    );
    let s = load(&with_atom_count("gas:density=0.5", 777).unwrap(), 1).unwrap();
    assert_eq!(s.n_atoms(), 777);
    for fixed in ["plan", "builtin:plan", "scenarios/plan.conf", "x.conf"] {
        let msg = with_atom_count(fixed, 10).unwrap_err().to_string();
        assert!(
            msg.contains(fixed) && msg.contains("fixed number of atoms"),
            "{msg}"
        );
    }
    let msg = with_atom_count("nope", 10).unwrap_err().to_string();
    assert!(msg.contains("unknown scene 'nope'"), "{msg}");
    let msg = with_atom_count("gas:m=3", 10).unwrap_err().to_string();
    assert!(msg.contains("unknown key 'm'"), "{msg}");
}
