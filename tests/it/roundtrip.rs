//! Property tests of the scene writers against the scene readers: a random
//! scene written with `Scene::to_conf_string` and `Scene::physics_toml` (or
//! `Physics::to_toml`) and read back with `parse_conf` and
//! `parse_physics_toml` is the same scene, bit for bit.  The writers print
//! every f64 in Rust's shortest round-trip form, so the promise is exact
//! equality of the bits (-0.0 and subnormals included), not a tolerance.
//!
//! The `.conf` format needs N >= 1, so N = 0 is checked separately: its dump
//! is refused.  The dump is always written with S = 1, so a scene whose
//! speeds were drawn from its seed (S = 0) reads back with the same speeds
//! and `speeds_given` set.

use atoms_bench::scene::rng::random_speeds;
use atoms_bench::scene::*;
use proptest::num::f64 as fclass;
use proptest::prelude::*;
use proptest::test_runner::Config;

/// The path the dump is read back as: the scene's origin, and its stem the name.
const PATH: &str = "rt.conf";

fn config() -> Config {
    Config {
        cases: 192,
        // A failure must not write proptest-regressions/ into the source tree.
        failure_persistence: None,
        ..Config::default()
    }
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.map(f64::to_bits)).collect()
}

/// Any finite f64: mostly ordinary values, sometimes any normal, subnormal or
/// zero of either sign, sometimes a value with a long shortest form.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        2 => fclass::POSITIVE | fclass::NEGATIVE | fclass::NORMAL | fclass::SUBNORMAL | fclass::ZERO,
        1 => prop::sample::select(vec![
            0.0,
            -0.0,
            0.1 + 0.2,
            1.0 / 3.0,
            5e-324,
            -f64::MAX,
            f64::MAX,
            f64::MIN_POSITIVE,
        ]),
    ]
}

/// A finite f64 > 0.
fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 1e-3..1e3f64,
        1 => fclass::POSITIVE | fclass::NORMAL | fclass::SUBNORMAL,
    ]
}

/// A finite f64 >= 0 (`-0.0 >= 0.0`, so -0.0 is accepted too).
fn non_negative() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 1 => Just(-0.0), 4 => positive()]
}

/// Puts `lo`, `hi` in order and makes the range non-empty and finite.
fn fix_range(a: f64, b: f64) -> (f64, f64) {
    let (lo, hi) = if b < a { (b, a) } else { (a, b) };
    if hi > lo {
        (lo, hi)
    } else if lo.next_up().is_finite() {
        (lo, lo.next_up())
    } else {
        (lo.next_down(), lo)
    }
}

/// One `min max` pair of the box: ordinary, arbitrary finite, or one ulp wide.
fn axis() -> impl Strategy<Value = (f64, f64)> {
    prop_oneof![
        4 => (-1e3..1e3f64, 1e-3..1e3f64).prop_map(|(lo, w)| fix_range(lo, lo + w)),
        1 => (finite(), finite()).prop_map(|(a, b)| fix_range(a, b)),
        1 => finite().prop_map(|a| fix_range(a, a)),
    ]
}

/// The inputs of one coordinate: a choice, a fraction and a raw value, turned
/// into a coordinate inside `[lo, hi]` by [`coordinate`].
type Pick = (u8, f64, f64);

fn pick() -> impl Strategy<Value = Pick> {
    (0u8..8, 0.0..=1.0f64, finite())
}

/// A coordinate in `[lo, hi]`: either end, a raw value clamped, or a point
/// in between.
fn coordinate((choice, t, raw): Pick, lo: f64, hi: f64) -> f64 {
    let v = match choice {
        0 => lo,
        1 => hi,
        2 => raw,
        _ => lo + t * (hi - lo),
    };
    if v.is_finite() {
        v.clamp(lo, hi)
    } else {
        lo
    }
}

/// Any physics that `Physics::check` accepts.
fn physics() -> impl Strategy<Value = Physics> {
    let lj = (
        positive(),
        non_negative(),
        prop::option::of(positive()),
        any::<bool>(),
        any::<bool>(),
        positive(),
    )
        .prop_map(
            |(sigma, epsilon, cutoff, attraction_only, shift, mass)| LjParams {
                sigma,
                epsilon,
                cutoff,
                attraction_only,
                shift: shift && cutoff.is_some(),
                mass,
            },
        );
    (
        prop::sample::select(vec![Boundary::Walls, Boundary::Periodic]),
        finite(),
        prop::sample::select(vec![
            Response::None,
            Response::Freeze,
            Response::ElasticRotation,
            Response::ElasticProjection,
        ]),
        prop::option::of(lj),
        any::<bool>(),
        positive(),
        finite(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(boundary, gravity, response, lj, verlet, dt, force_k, move_vertices, eating)| {
                Physics {
                    boundary,
                    gravity,
                    response,
                    lj,
                    // The assignment integrator only accepts dt = 1.
                    integrator: if verlet {
                        Integrator::VelocityVerlet
                    } else {
                        Integrator::Assignment
                    },
                    dt: if verlet { dt } else { 1.0 },
                    force_k,
                    move_vertices,
                    eating,
                }
            },
        )
}

/// A scene as `load` would give it for `rt.conf` and its sidecar: the box
/// extents follow the physics' boundary, the atoms lie inside them, and the
/// speeds are either given or drawn from the seed (S = 0).
fn scene() -> impl Strategy<Value = Scene> {
    (
        [axis(), axis(), axis()],
        physics(),
        prop_oneof![1 => Just(1usize), 2 => 1usize..=8, 2 => 1usize..=64],
        any::<bool>(),
        any::<u64>(),
    )
        .prop_flat_map(|(axes, physics, n, speeds_given, seed)| {
            let atoms = prop::collection::vec(
                ([pick(), pick(), pick()], [finite(), finite(), finite()]),
                n,
            );
            (Just((axes, physics, speeds_given, seed)), atoms)
        })
        .prop_map(|((axes, physics, speeds_given, seed), atoms)| {
            let mut s = Scene {
                name: "rt".to_string(),
                origin: PATH.to_string(),
                box_min: axes.map(|a| a.0),
                box_max: axes.map(|a| a.1),
                min_ext: [0.0; 3],
                max_ext: [0.0; 3],
                pos: Vec::new(),
                speed: Vec::new(),
                speeds_given,
                seed,
                physics: Physics::default(),
            };
            s.set_physics(physics);
            s.pos = atoms
                .iter()
                .map(|(p, _)| [0, 1, 2].map(|c| coordinate(p[c], s.min_ext[c], s.max_ext[c])))
                .collect();
            s.speed = if speeds_given {
                atoms.iter().map(|(_, v)| *v).collect()
            } else {
                random_speeds(atoms.len(), seed)
            };
            s
        })
}

proptest! {
    #![proptest_config(config())]

    /// The dump and its sidecar read back to the same scene, bit for bit.
    #[test]
    fn conf_and_sidecar_read_back_bit_exactly(s in scene()) {
        let conf = s.to_conf_string();
        let toml = s.physics_toml();
        let mut back = parse_conf(&conf, PATH, s.seed)
            .map_err(|e| TestCaseError::fail(format!("{e}\n{conf}")))?;
        let physics = parse_physics_toml(&toml, "rt.toml")
            .map_err(|e| TestCaseError::fail(format!("{e}\n{toml}")))?;
        back.set_physics(physics);

        prop_assert_eq!(back.n_atoms(), s.n_atoms());
        prop_assert!(back.speeds_given, "the dump is written with S = 1");
        prop_assert_eq!(bits(&back.pos), bits(&s.pos), "positions\n{}", conf);
        prop_assert_eq!(bits(&back.speed), bits(&s.speed), "speeds\n{}", conf);
        prop_assert_eq!(
            bits(&[back.box_min, back.box_max, back.min_ext, back.max_ext]),
            bits(&[s.box_min, s.box_max, s.min_ext, s.max_ext]),
            "box\n{}", conf
        );
        prop_assert_eq!(back.physics, s.physics, "physics\n{}", toml);
        // Everything else too; Debug prints f64 in shortest round-trip form,
        // so equal text means equal bits (this tells -0.0 from 0.0).
        let expected = Scene { speeds_given: true, ..s.clone() };
        prop_assert_eq!(format!("{back:?}"), format!("{expected:?}"));
        // Writing what was read gives the same files.
        prop_assert_eq!(back.to_conf_string(), conf);
        prop_assert_eq!(back.physics_toml(), toml);
    }

    /// The same atoms written with S = 0 (positions only) read back with the
    /// speeds of the seed.
    #[test]
    fn conf_without_speeds_draws_them_from_the_seed(s in scene()) {
        let dump = s.to_conf_string();
        let mut lines = dump.lines();
        let mut text: String = lines.by_ref().take(4).map(|l| format!("{l}\n")).collect();
        prop_assert_eq!(lines.next(), Some("1"));
        text.push_str("0\n");
        for l in lines {
            let xyz: Vec<&str> = l.split(' ').take(3).collect();
            text.push_str(&xyz.join(" "));
            text.push('\n');
        }
        let back = parse_conf(&text, PATH, s.seed)
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert!(!back.speeds_given);
        prop_assert_eq!(bits(&back.pos), bits(&s.pos));
        prop_assert_eq!(bits(&back.speed), bits(&random_speeds(s.n_atoms(), s.seed)));
    }

    /// `Physics::to_toml` reads back to the same physics, bit for bit.
    #[test]
    fn physics_toml_reads_back_bit_exactly(p in physics()) {
        prop_assert!(p.check().is_ok(), "the strategy made a bad physics: {:?}", p);
        let text = p.to_toml();
        let back = parse_physics_toml(&text, "rt.toml")
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(back, p, "{}", text);
        prop_assert_eq!(format!("{back:?}"), format!("{p:?}"), "{}", text);
        prop_assert_eq!(back.to_toml(), text);
    }
}

/// N = 0 is outside the format: the dump of an empty scene is refused, not
/// read back as some other scene.
#[test]
fn empty_scene_dump_is_refused() {
    let mut s = load("bounce", 0).unwrap();
    s.pos.clear();
    s.speed.clear();
    let text = s.to_conf_string();
    match parse_conf(&text, PATH, 0) {
        Err(SceneError::NoAtoms { .. }) => {}
        other => panic!("expected NoAtoms for\n{text}\ngot {other:?}"),
    }
}

/// A name or origin with control characters (from a file name or a generator spec) once made
/// the sidecar's header comment invalid TOML.
#[test]
fn sidecar_with_control_characters_in_the_name_reads_back() {
    let mut s = load("bounce", 0).unwrap();
    s.name = "a\u{0}b\u{b}c\u{c}d\u{1b}e\u{7f}".into();
    s.origin = "o\rr\ni\tgin".into();
    let text = s.physics_toml();
    let back = parse_physics_toml(&text, "rt.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back, s.physics);
}
