//! The physics settings: the TOML sidecar format, the option names, and how scenes apply them.

use atoms_bench::scene::*;

// ---------------------------------------------------------------- physics

fn full_physics() -> Physics {
    Physics {
        boundary: Boundary::Periodic,
        gravity: 0.005,
        response: Response::ElasticProjection,
        lj: Some(LjParams {
            sigma: 0.45,
            epsilon: 0.1 + 0.2,
            cutoff: Some(1.0 / 3.0),
            attraction_only: true,
            shift: false,
            mass: 2.5,
        }),
        integrator: Integrator::VelocityVerlet,
        dt: 0.001,
        force_k: 1e-7,
        move_vertices: false,
        eating: true,
    }
}

#[test]
fn physics_toml_round_trips() {
    for p in [Physics::default(), full_physics()] {
        let text = p.to_toml();
        assert_eq!(parse_physics_toml(&text, "p.toml").unwrap(), p, "{text}");
    }
    let mut s = load("plan", 0).unwrap();
    s.physics = full_physics();
    let text = s.physics_toml();
    assert!(text.starts_with("# "));
    assert_eq!(parse_physics_toml(&text, "p.toml").unwrap(), s.physics);
}

#[test]
fn physics_toml_defaults_fill_missing_keys() {
    assert_eq!(
        parse_physics_toml("", "p.toml").unwrap(),
        Physics::default()
    );
    let p = parse_physics_toml("[lj]\nsigma = 0.5\nepsilon = 1.0\n", "p.toml").unwrap();
    let lj = p.lj.unwrap();
    assert_eq!((lj.cutoff, lj.attraction_only, lj.mass), (None, false, 1.0));
}

/// Asserts that physics TOML `text` fails with every fragment.
fn check_toml_err(text: &str, fragments: &[&str]) {
    let msg = parse_physics_toml(text, "phys.toml")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("phys.toml"), "{msg}");
    for f in fragments {
        assert!(msg.contains(f), "missing '{f}' in: {msg}");
    }
}

#[test]
fn physics_toml_errors_name_file_line_and_key() {
    check_toml_err("gravity = 0.0\ndt = \n", &["phys.toml:2:"]);
    check_toml_err("# a comment\ngravty = 0.005\n", &["phys.toml:2:", "gravty"]);
    check_toml_err(
        "response = \"bounce\"\n",
        &["phys.toml:1:", "bounce", "elastic-rotation"],
    );
    check_toml_err("gravity = \"high\"\n", &["phys.toml:1:"]);
    check_toml_err(
        "integrator = \"velocity-verlet\"\ndt = 0.0\n",
        &["phys.toml:2:", "'dt'", "> 0", "0.0"],
    );
    check_toml_err(
        "dt = 0.5\n",
        &["phys.toml:1:", "'dt'", "assignment integrator"],
    );
    check_toml_err("gravity = nan\n", &["phys.toml:1:", "'gravity'", "finite"]);
    check_toml_err("[lj]\nepsilon = 1.0\n", &["phys.toml:1:", "sigma"]);
    check_toml_err(
        "[lj]\nsigma = -1.0\nepsilon = 1.0\n",
        &["phys.toml:2:", "'lj.sigma'"],
    );
    check_toml_err(
        "[lj]\nsigma = 1.0\nepsilon = 1.0\ncutoff = 0.0\n",
        &["phys.toml:4:", "'lj.cutoff'"],
    );
    check_toml_err(
        "[lj]\nsigma = 1.0\nepsilon = 1.0\nspring = 2\n",
        &["phys.toml:4:", "spring"],
    );
}

#[test]
fn physics_names_parse_and_display() {
    for name in Boundary::NAMES {
        assert_eq!(name.parse::<Boundary>().unwrap().to_string(), *name);
    }
    for name in Response::NAMES {
        assert_eq!(name.parse::<Response>().unwrap().to_string(), *name);
    }
    for name in Integrator::NAMES {
        assert_eq!(name.parse::<Integrator>().unwrap().to_string(), *name);
    }
    let e = "elastic".parse::<Response>().unwrap_err().to_string();
    assert!(
        e.contains("'elastic'") && e.contains("none, freeze, elastic-rotation, elastic-projection")
    );
    let e = "verlet".parse::<Integrator>().unwrap_err().to_string();
    assert!(e.contains("assignment, velocity-verlet"));
    let e = "torus".parse::<Boundary>().unwrap_err().to_string();
    assert!(e.contains("walls, periodic"));
    // serde and Display agree.
    assert_eq!(
        serde_json::to_string(&Response::ElasticRotation).unwrap(),
        "\"elastic-rotation\""
    );
}

#[test]
fn set_physics_widens_only_walls() {
    let mut s = load("bounce", 0).unwrap();
    let walls = s.physics;
    s.set_physics(Physics {
        boundary: Boundary::Periodic,
        ..walls
    });
    assert_eq!((s.min_ext, s.max_ext), (s.box_min, s.box_max));
    s.set_physics(walls);
    assert_eq!(s.min_ext, [-ATOM_RADIUS; 3]);
}

/// The generated scenes move their sphere mesh only while frames would draw spheres (the mesh
/// of 4M atoms would not fit one storage binding); `mesh=on|off` overrides that.
#[test]
fn generated_scenes_move_the_mesh_only_while_frames_draw_spheres() {
    let max = atoms_bench::render::AUTO_SPHERES_MAX_ATOMS as usize;
    let cases = [
        (format!("gas:n={max}"), true),
        (format!("gas:n={}", max + 1), false),
        (format!("gas:n={},mesh=on", max + 1), true),
        ("gas:n=100,mesh=off".to_string(), false),
        ("fcc:cells=3".to_string(), true),
        ("fcc:cells=20".to_string(), false),
        ("fcc:cells=20,mesh=on".to_string(), true),
    ];
    for (spec, want) in cases {
        let s = load(&spec, 1).unwrap();
        assert_eq!(s.physics.move_vertices, want, "{spec}");
    }
    assert!(load("default", 1).unwrap().physics.move_vertices);
}
