//! Scene-file (`.conf`) parsing and its errors, the dump round trip, and files with sidecars.

use std::path::PathBuf;

use atoms_bench::scene::*;

use super::{check_load_err, same_bits};

/// Parses `text` as the file `bad.conf` and asserts that it fails with a
/// message holding the file name and every fragment (line numbers are given
/// as `bad.conf:LINE:` fragments).
fn check_err(text: &str, fragments: &[&str]) {
    match parse_conf(text, "bad.conf", 1) {
        Ok(scene) => panic!("expected an error, parsed {} atoms", scene.n_atoms()),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("bad.conf"), "no file name in: {msg}");
            for f in fragments {
                assert!(msg.contains(f), "missing '{f}' in: {msg}");
            }
        }
    }
}

/// A valid two-atom header and body, for cases that break one field.
const GOOD: &str = "2\n0 5\n0 5\n0 5\n1\n1 1 1 0 0 0\n2 2 2 0.1 0 0\n";

// ---------------------------------------------------------------- bad input

#[test]
fn conf_truncated_in_atoms() {
    check_err(
        "2\n0 5\n0 5\n0 5\n1\n1 1 1 0 0 0\n2 2 2 0.1\n",
        &[
            "bad.conf:7:",
            "ends too early",
            "vy of atom 1",
            "after 1 of 2 atoms",
        ],
    );
}

#[test]
fn conf_truncated_in_header() {
    check_err(
        "3\n0 5\n0 5\n",
        &["bad.conf:3:", "z min of the box", "0 of 3 atoms"],
    );
}

#[test]
fn conf_truncated_before_flag() {
    check_err("1\n0 5\n0 5\n0 5\n", &["bad.conf:4:", "speed flag S"]);
}

#[test]
fn conf_empty_file() {
    check_err("", &["bad.conf:1:", "empty", "number of atoms"]);
}

#[test]
fn conf_only_comments() {
    check_err("# nothing here\n\n", &["bad.conf:2:", "empty"]);
}

#[test]
fn conf_non_numeric_box() {
    check_err(
        "1\n0 5\n0 five\n0 5\n0\n1 1 1\n",
        &["bad.conf:3:", "y max of the box", "'five'"],
    );
}

#[test]
fn conf_non_numeric_atom() {
    check_err(
        "1\n0 5\n0 5\n0 5\n1\n1 1 1,5 0 0 0\n",
        &["bad.conf:6:", "z of atom 0", "'1,5'"],
    );
}

#[test]
fn conf_non_numeric_count() {
    check_err("abc\n", &["bad.conf:1:", "number of atoms", "'abc'"]);
}

#[test]
fn conf_fewer_atoms_than_n() {
    check_err(
        "3\n0 5\n0 5\n0 5\n1\n1 1 1 0 0 0\n2 2 2 0 0 0\n",
        &["bad.conf:7:", "x of atom 2", "after 2 of 3 atoms"],
    );
}

#[test]
fn conf_more_atoms_than_n() {
    check_err(
        "1\n0 5\n0 5\n0 5\n1\n1 1 1 0 0 0\n2 2 2 0 0 0\n",
        &[
            "bad.conf:7:",
            "after the 1 atoms",
            "'2'",
            "5 more",
            "more atoms than N",
        ],
    );
}

#[test]
fn conf_empty_range() {
    check_err(
        "1\n0 5\n5 5\n0 5\n0\n1 1 1\n",
        &["bad.conf:3:", "y range is empty", "min = 5, max = 5"],
    );
}

#[test]
fn conf_reversed_range() {
    check_err(
        "1\n0 5\n0 5\n4 1\n0\n1 1 1\n",
        &["bad.conf:4:", "z range is empty", "min = 4, max = 1"],
    );
}

#[test]
fn conf_atom_outside_box() {
    check_err(
        "2\n0 5\n0 5\n0 5\n0\n1 1 1\n5.3 1 1\n",
        &[
            "bad.conf:7:",
            "atom 1 (0-based)",
            "x axis",
            "5.3",
            "[-0.2, 5.2]",
        ],
    );
}

#[test]
fn conf_atom_below_box() {
    check_err(
        "1\n0 5\n0 5\n0 5\n0\n1 -0.3 1\n",
        &["bad.conf:6:", "atom 0 (0-based)", "y axis", "-0.3"],
    );
}

#[test]
fn conf_atom_in_radius_margin_is_accepted() {
    let s = parse_conf("1\n0 5\n0 5\n0 5\n0\n5.15 -0.15 0\n", "ok.conf", 1).unwrap();
    assert_eq!(s.pos[0], [5.15, -0.15, 0.0]);
}

#[test]
fn conf_nan_position() {
    check_err(
        "1\n0 5\n0 5\n0 5\n0\n1 nan 1\n",
        &["bad.conf:6:", "y of atom 0", "'nan'", "NaN and infinite"],
    );
}

#[test]
fn conf_inf_speed() {
    check_err(
        "1\n0 5\n0 5\n0 5\n1\n1 1 1\n0 inf 0\n",
        &["bad.conf:7:", "vy of atom 0", "'inf'", "NaN and infinite"],
    );
}

#[test]
fn conf_overflowing_number() {
    check_err(
        "1\n-1e999 5\n0 5\n0 5\n0\n1 1 1\n",
        &["bad.conf:2:", "x min of the box", "'-1e999'", "finite"],
    );
}

#[test]
fn conf_nan_count() {
    check_err("NaN\n", &["bad.conf:1:", "'NaN'", "finite"]);
}

#[test]
fn conf_negative_count() {
    check_err(
        "-5\n0 5\n0 5\n0 5\n0\n",
        &["bad.conf:1:", "negative", "'-5'"],
    );
}

#[test]
fn conf_non_integer_count() {
    check_err(
        "2.5\n0 5\n0 5\n0 5\n0\n",
        &["bad.conf:1:", "non-integer", "'2.5'"],
    );
}

#[test]
fn conf_zero_atoms() {
    check_err(
        "0\n0 5\n0 5\n0 5\n0\n",
        &["bad.conf:1:", "at least one atom"],
    );
}

#[test]
fn conf_too_many_atoms() {
    check_err(
        "268435457\n0 5\n0 5\n0 5\n0\n",
        &["bad.conf:1:", "2^28", "268435457"],
    );
    check_err("99999999999999999999999\n", &["bad.conf:1:", "2^28"]);
}

#[test]
fn conf_huge_n_in_short_file_is_truncation() {
    check_err(
        "268435456\n0 5\n0 5\n0 5\n0\n1 1 1\n",
        &["bad.conf:6:", "x of atom 1", "after 1 of 268435456 atoms"],
    );
}

#[test]
fn conf_bad_flag() {
    check_err(
        "1\n0 5\n0 5\n0 5\n2\n1 1 1\n",
        &["bad.conf:5:", "speed flag S", "'2'"],
    );
    check_err("1\n0 5\n0 5\n0 5\n1.0\n1 1 1\n", &["bad.conf:5:", "'1.0'"]);
    check_err("1\n0 5\n0 5\n0 5\nyes\n1 1 1\n", &["bad.conf:5:", "'yes'"]);
}

#[test]
fn conf_comments_crlf_and_free_layout() {
    let text =
        "# two atoms\r\n2 0 5 # N then x range\r\n0 5 0 5\r\n1 1 1 1\r\n0 0 0 2 2 2 0.1 0 0\r\n";
    let s = parse_conf(text, "dir/ok.conf", 3).unwrap();
    assert_eq!(s.n_atoms(), 2);
    assert_eq!(s.name, "ok");
    assert_eq!(s.origin, "dir/ok.conf");
    assert_eq!(s.speed[1], [0.1, 0.0, 0.0]);
    assert!(s.speeds_given);
    assert_eq!(s.seed, 3);
    // A comment line still counts for the line numbers.
    check_err("# header\n1\n0 5\n0 5\n0 x\n", &["bad.conf:5:", "'x'"]);
}

#[test]
fn conf_good_input_parses() {
    let s = parse_conf(GOOD, "good.conf", 1).unwrap();
    assert_eq!(s.box_min, [0.0; 3]);
    assert_eq!(s.box_max, [5.0; 3]);
    assert_eq!(s.min_ext, [-ATOM_RADIUS; 3]);
    assert_eq!(s.max_ext, [5.0 + ATOM_RADIUS; 3]);
    assert_eq!(s.physics, Physics::default());
}

// ---------------------------------------------------------------- round trip

#[test]
fn conf_string_round_trips_bit_exactly() {
    let mut scenes: Vec<Scene> = ["default", "plan", "huge", "lj-liquid:n=500", "gas:n=300"]
        .iter()
        .map(|s| load(s, 11).unwrap())
        .collect();
    // Awkward values: subnormal, negative zero, long mantissas.
    let mut odd = load("bounce", 0).unwrap();
    odd.speed[0] = [5e-324, -0.0, 1.0 / 3.0];
    odd.pos[0] = [0.1 + 0.2, 2.0f64.sqrt(), 1e-17];
    scenes.push(odd);
    for s in scenes {
        let text = s.to_conf_string();
        let back = parse_conf(&text, "dump.conf", 99).unwrap();
        assert_eq!(back.n_atoms(), s.n_atoms());
        assert!(back.speeds_given);
        assert!(same_bits(&back.pos, &s.pos), "{} positions", s.name);
        assert!(same_bits(&back.speed, &s.speed), "{} speeds", s.name);
        assert_eq!(back.box_min, s.box_min);
        assert_eq!(back.box_max, s.box_max);
    }
}

#[test]
fn dump_with_physics_sidecar_reloads_the_same_scene() {
    let dir = temp_dir("dump");
    let s = load("lj-liquid:n=256", 5).unwrap();
    let conf = dir.join("state.conf");
    std::fs::write(&conf, s.to_conf_string()).unwrap();
    std::fs::write(dir.join("state.toml"), s.physics_toml()).unwrap();
    let back = load(conf.to_str().unwrap(), 5).unwrap();
    assert_eq!(back.physics, s.physics);
    assert_eq!(back.min_ext, s.min_ext);
    assert_eq!(back.max_ext, s.max_ext);
    assert!(same_bits(&back.pos, &s.pos) && same_bits(&back.speed, &s.speed));
}

// ---------------------------------------------------------------- files

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("atoms-bench-scene-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn file_without_sidecar_gets_default_physics() {
    let dir = temp_dir("plain");
    let path = dir.join("two.conf");
    std::fs::write(&path, GOOD).unwrap();
    let s = load(path.to_str().unwrap(), 1).unwrap();
    assert_eq!(s.name, "two");
    assert_eq!(s.physics, Physics::default());
}

#[test]
fn file_with_sidecar_reads_it() {
    let dir = temp_dir("sidecar");
    std::fs::write(dir.join("two.conf"), GOOD).unwrap();
    std::fs::write(
        dir.join("two.toml"),
        "gravity = 0.005\nresponse = \"freeze\"\n",
    )
    .unwrap();
    let s = load(dir.join("two.conf").to_str().unwrap(), 1).unwrap();
    assert_eq!(s.physics.gravity, 0.005);
    assert_eq!(s.physics.response, Response::Freeze);
    assert_eq!(s.physics.boundary, Boundary::Walls);
}

#[test]
fn file_with_bad_sidecar_names_the_sidecar() {
    let dir = temp_dir("badsidecar");
    std::fs::write(dir.join("two.conf"), GOOD).unwrap();
    std::fs::write(dir.join("two.toml"), "# c\ngravty = 0.005\n").unwrap();
    let spec = dir.join("two.conf");
    check_load_err(spec.to_str().unwrap(), &["two.toml:2:", "gravty"]);
}

#[test]
fn missing_file_is_an_error_naming_it() {
    check_load_err(
        "/nonexistent/dir/scene.conf",
        &["/nonexistent/dir/scene.conf", "cannot read"],
    );
}

#[test]
fn bad_file_error_names_the_path() {
    let dir = temp_dir("badfile");
    let path = dir.join("bad.conf");
    std::fs::write(&path, "2\n0 5\n0 5\n0 5\n1\n1 1 1 0 0 0\n").unwrap();
    let p = path.to_str().unwrap();
    check_load_err(p, &[&format!("{p}:6:"), "x of atom 1"]);
}

#[test]
fn unknown_scene_lists_builtins_and_generators() {
    check_load_err(
        "plane",
        &["'plane'", "default, bounce", "gas, fcc, lj-liquid"],
    );
    check_load_err("builtin:nope", &["'builtin:nope'", "plan"]);
}
