//! The binary's contract: bad input exits non-zero with a message naming the file and line;
//! `run --dump` writes a scene that `run` reads back.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("atoms-bench-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `run FILE` and asserts exit code 2 and that stderr contains each fragment.
fn check_bad(name: &str, text: &str, fragments: &[&str]) {
    let p = write(name, text);
    let out = bin()
        .args(["run", p.to_str().unwrap(), "--steps", "1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{name}: exit code, stderr: {err}"
    );
    for f in fragments {
        assert!(err.contains(f), "{name}: stderr lacks {f:?}: {err}");
    }
}

#[test]
fn bad_scenes_exit_2_with_file_and_line() {
    check_bad(
        "trunc.conf",
        "2\n0 5 0 5 0 5\n1\n1 1 1 0 0 0\n",
        &["trunc.conf:4", "ends too early"],
    );
    check_bad(
        "token.conf",
        "1\n0 5 0 5\n0 x5\n0\n1 1 1\n",
        &["token.conf:3", "'x5'"],
    );
    check_bad(
        "more.conf",
        "1\n0 5 0 5 0 5\n0\n1 1 1\n2 2 2\n",
        &["more.conf:5", "more atoms than N"],
    );
    check_bad(
        "minmax.conf",
        "1\n0 5 3 3 0 5\n0\n1 1 1\n",
        &["minmax.conf:2", "y range"],
    );
    check_bad(
        "outside.conf",
        "1\n0 5 0 5 0 5\n0\n1 9 1\n",
        &["outside.conf:4", "outside the box"],
    );
    check_bad(
        "nan.conf",
        "1\n0 5 0 5 0 5\n0\nNaN 1 1\n",
        &["nan.conf:4", "NaN"],
    );
    check_bad("neg.conf", "-3\n0 5 0 5 0 5\n0\n", &["neg.conf:1"]);
}

#[test]
fn unknown_kernel_and_scene_are_input_errors() {
    let out = bin()
        .args(["run", "default", "--kernels", "collision-v9"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("collision-v9"));
    let out = bin().args(["run", "no-such-scene"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-scene"));
}

#[test]
fn dump_round_trips_through_run() {
    if crate::gpu().is_none() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("atoms-bench-dump-{}", std::process::id()));
    let dump = dir.join("state.conf");
    let out = bin()
        .args([
            "run",
            "collide",
            "--steps",
            "20",
            "--response",
            "freeze",
            "--dump",
            dump.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Continuing 20 + 20 from the dump equals running 40 at once.
    let cont = bin()
        .args(["run", dump.to_str().unwrap(), "--steps", "20"])
        .output()
        .unwrap();
    let full = bin()
        .args(["run", "collide", "--steps", "40", "--response", "freeze"])
        .output()
        .unwrap();
    let checksum = |o: &std::process::Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .find(|l| l.starts_with("checksum"))
            .map(str::to_string)
    };
    assert!(
        cont.status.success(),
        "{}",
        String::from_utf8_lossy(&cont.stderr)
    );
    assert_eq!(checksum(&cont), checksum(&full));
    assert!(checksum(&full).is_some());
}

#[test]
fn lj_verlet_runs_record_rebuilds_and_sweep_refuses_them() {
    let out = bin()
        .args(["sweep", "--kernels", "lj-cell,lj-verlet", "--atoms", "1k"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("lj-verlet") && err.contains("run"), "{err}");
    let out = bin()
        .args([
            "run",
            "lj-liquid:n=500",
            "--lj-kernel",
            "lj-verlet",
            "--verlet-skin=-1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--verlet-skin"));
    if crate::gpu().is_none() {
        return;
    }
    let json = write("verlet-run.json", "");
    let out = bin()
        .args([
            "run",
            "lj-liquid:n=2048",
            "--steps",
            "60",
            "--lj-kernel",
            "lj-verlet",
        ])
        .args(["--json", json.to_str().unwrap()])
        .output()
        .unwrap();
    let doc = document_of(&out, &json);
    let builds = doc["verlet"]["stats"]["builds"].as_u64().unwrap();
    assert!((2..60).contains(&builds), "{builds} builds in 60 steps");
    assert_eq!(doc["verlet"]["skin"].as_f64(), Some(0.3));
    assert!(doc["wall_s"].as_f64().is_some_and(|w| w > 0.0));
    assert!(doc["atom_steps_per_s"].as_f64().is_some_and(|r| r > 0.0));
    assert_eq!(doc["kernels"][2], "lj-verlet");
}

/// Runs a short sweep (`args` after `sweep`, a 50 ms budget and 3 samples a point) into the
/// temporary file `name`, asserts that it succeeded, and returns the document.
fn quick_sweep(name: &str, args: &[&str]) -> serde_json::Value {
    let out_json = write(name, "");
    let out = bin()
        .arg("sweep")
        .args(args)
        .args(["--budget-s", "0.05", "--min-samples", "3"])
        .args(["--out", out_json.to_str().unwrap()])
        .output()
        .unwrap();
    document_of(&out, &out_json)
}

/// The JSON document a command that must have succeeded wrote to `path`.
fn document_of(out: &std::process::Output, path: &std::path::Path) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The integrator kernels are checked against their twins in a sweep: drift on a walled gas and
/// on the periodic liquid, lj-kick with the field the sweep gives it.
#[test]
fn sweep_checks_the_integrator_kernels() {
    if crate::gpu().is_none() {
        return;
    }
    for scene in ["gas", "lj-liquid"] {
        let doc = quick_sweep(
            &format!("integrators-{scene}.json"),
            &[
                "--kernels",
                "drift,lj-kick",
                "--atoms",
                "2k",
                "--scene",
                scene,
            ],
        );
        let points: Vec<&serde_json::Value> = doc["points"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["kernel"] == "drift" || p["kernel"] == "lj-kick")
            .collect();
        assert_eq!(points.len(), 2, "{scene}");
        for p in points {
            let c = &p["correctness"];
            assert_eq!(c["ok"], true, "{scene}: {c}");
            assert!(c["value"].as_f64().unwrap() <= c["tolerance"].as_f64().unwrap());
        }
    }
}

/// A point of detection with a response is split by kernel (`kernels_ns`): the plan's kernels
/// in order, with the number of passes the step plan gives each, every kernel inside the span.
#[test]
fn response_points_are_timed_kernel_by_kernel() {
    if crate::gpu().is_none() {
        return;
    }
    let doc = quick_sweep(
        "kernel-times.json",
        &[
            "--kernels",
            "collision-v3",
            "--atoms",
            "512",
            "--response",
            "none,freeze,elastic-rotation",
        ],
    );
    let point = |kernel: &str| {
        doc["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["kernel"] == kernel)
            .unwrap_or_else(|| panic!("no {kernel} point"))
            .clone()
    };
    assert!(point("collision-v3").get("kernels_ns").is_none());
    let rounds = atoms_bench::sim::CONTACT_ROUNDS as u64;
    for (kernel, expected) in [
        (
            "collision-v3+freeze",
            vec![("collision-v3", 1), ("freeze", 1)],
        ),
        (
            "collision-v3+elastic-rotation",
            vec![
                ("collision-v3", 1),
                ("contact-select", rounds),
                ("elastic-rotation", rounds),
            ],
        ),
    ] {
        let k = &point(kernel)["kernels_ns"];
        let got: Vec<(&str, u64)> = k["kernels"]
            .as_array()
            .unwrap_or_else(|| panic!("{kernel}: no kernels_ns"))
            .iter()
            .map(|x| (x["kernel"].as_str().unwrap(), x["passes"].as_u64().unwrap()))
            .collect();
        assert_eq!(got, expected, "{kernel}");
        let span = k["span_ns"].as_f64().unwrap();
        for x in k["kernels"].as_array().unwrap() {
            let t = x["median_ns"].as_f64().unwrap();
            assert!(
                t > 0.0 && t <= span,
                "{kernel}: {x} against a span of {span} ns"
            );
        }
    }
}

/// The clock warm-up: none by default on a CPU adapter (0.2 s on a GPU), recorded in the
/// document's settings; `--warmup-s` sets it, and every point then spends at least that long.
#[test]
fn the_clock_warm_up_is_recorded_and_spent() {
    if crate::gpu().is_none() {
        return;
    }
    let args = ["--kernels", "gravity", "--atoms", "4096"];
    let doc = quick_sweep("warmup-default.json", &args);
    let default = match doc["adapter"]["device_type"].as_str() {
        Some("Cpu") => 0.0,
        _ => 0.2,
    };
    assert_eq!(doc["settings"]["warmup_s"].as_f64(), Some(default));
    let settle = if default > 0.0 { 0.3 } else { 0.0 };
    assert_eq!(doc["settings"]["warmup_settle_s"].as_f64(), Some(settle));
    let doc = quick_sweep(
        "warmup-set.json",
        &[&args[..], &["--warmup-s", "0.3"]].concat(),
    );
    assert_eq!(doc["settings"]["warmup_s"].as_f64(), Some(0.3));
    let points = doc["points"].as_array().unwrap();
    assert!(points.iter().any(|p| p["kernel"] == "gravity"));
    for p in points.iter().filter(|p| p["kernel"] == "gravity") {
        let wall = p["timing"]["wall_s"].as_f64().unwrap();
        assert!(
            wall >= 0.3,
            "{}: {wall} s for a point with 0.3 s of warm-up",
            p["id"]
        );
    }
}

/// `--cells-per-atom` widens the grid's cells: the setting is recorded, the pairs still equal
/// the twin's, and a value that is not positive is an input error.
#[test]
fn the_grids_cells_per_atom_is_recorded_and_keeps_the_pairs() {
    if crate::gpu().is_none() {
        return;
    }
    let args = ["--kernels", "collision-grid", "--atoms", "4096"];
    let doc = quick_sweep("cells-per-atom-default.json", &args);
    let default = match doc["adapter"]["device_type"].as_str() {
        Some("Cpu") => 8.0,
        _ => 1.0,
    };
    assert_eq!(doc["settings"]["cells_per_atom"].as_f64(), Some(default));
    for c in ["1", "8"] {
        let doc = quick_sweep(
            &format!("cells-per-atom-{c}.json"),
            &[&args[..], &["--cells-per-atom", c]].concat(),
        );
        assert_eq!(
            doc["settings"]["cells_per_atom"].as_f64(),
            Some(c.parse().unwrap())
        );
        let grid: Vec<&serde_json::Value> = doc["points"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["kernel"] == "collision-grid")
            .collect();
        assert_eq!(grid.len(), 1);
        assert_eq!(
            grid[0]["correctness"]["ok"], true,
            "{c}: {}",
            grid[0]["correctness"]
        );
    }
    let out = bin()
        .args(["sweep", "--cells-per-atom", "-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--cells-per-atom"));
}

/// `run` fuses the steps of lj-cell and of lj-verlet by default and says so in the document
/// and on stdout; `--unfused` does not, records null, and ends in the same state.
#[test]
fn fused_steps_are_recorded_and_end_where_unfused_ones_do() {
    if crate::gpu().is_none() {
        return;
    }
    for kernel in ["lj-cell", "lj-verlet"] {
        let mut docs = Vec::new();
        for unfused in [false, true] {
            let json = write(&format!("{kernel}-unfused-{unfused}.json"), "");
            let mut cmd = bin();
            cmd.args([
                "run",
                "lj-liquid:n=500",
                "--steps",
                "12",
                "--lj-kernel",
                kernel,
            ]);
            if unfused {
                cmd.arg("--unfused");
            }
            let out = cmd
                .args(["--json", json.to_str().unwrap()])
                .output()
                .unwrap();
            let doc = document_of(&out, &json);
            let printed = String::from_utf8_lossy(&out.stdout)
                .contains(&format!("fused      {kernel} also ends each step"));
            assert_eq!(
                printed, !unfused,
                "{kernel}, unfused {unfused}: the fused line"
            );
            docs.push(doc);
        }
        assert_eq!(docs[0]["fused_step"], kernel);
        assert!(docs[1]["fused_step"].is_null(), "{kernel}");
        assert_eq!(docs[0]["summary"], docs[1]["summary"], "{kernel}");
    }
}

/// A sweep whose stderr is no terminal prints a line per finished point; its table ends with
/// the fastest kernel per size, each ratio to the family's first, and the adapter's class; and
/// --resume with other axes is refused rather than merged into the document.
#[test]
fn a_sweep_says_what_it_found_and_resumes_only_itself() {
    if crate::gpu().is_none() {
        return;
    }
    let _g = crate::gpu_lock();
    let out = std::env::temp_dir().join(format!("atoms-bench-concl-{}.json", std::process::id()));
    let args = [
        "sweep",
        "--kernels",
        "collision-v1,v3",
        "--atoms",
        "256",
        "--budget-s",
        "0.05",
    ];
    let o = bin().args(args).arg("--out").arg(&out).output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("[1/3]") && stderr.contains("[3/3]"),
        "{stderr}"
    );
    assert!(stderr.contains("--resume"), "{stderr}");
    assert!(
        stdout.contains("N = 256")
            && stdout.contains("fastest collision-v")
            && stdout.contains("v3/v1"),
        "{stdout}"
    );
    assert!(
        stdout.contains(" is a ") && stdout.contains("One process"),
        "{stdout}"
    );
    let other = bin()
        .args([
            "sweep",
            "--kernels",
            "collision-v1,v3",
            "--atoms",
            "512",
            "--budget-s",
            "0.05",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--resume")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(2), "{err}");
    assert!(err.contains("same arguments"), "{err}");
    let same = bin()
        .args(args)
        .arg("--out")
        .arg(&out)
        .arg("--resume")
        .output()
        .unwrap();
    assert_eq!(
        same.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&same.stderr)
    );
    let _ = std::fs::remove_file(&out);
}

/// Options that used to drop each other now work together, and every output is announced:
/// `--check` with `--energy-every` samples the energies, a run without a timing says why,
/// `--json -` writes the document to stdout (the text to stderr), a written file gets a line,
/// and a `.conf` without its `.toml` names the physics it runs with.
#[test]
fn run_options_work_together_and_say_what_they_wrote() {
    if crate::gpu().is_none() {
        return;
    }
    let _g = crate::gpu_lock();
    let o = bin()
        .args([
            "run",
            "lj-liquid:n=500",
            "--steps",
            "6",
            "--check",
            "--energy-every",
            "3",
        ])
        .args(["--json", "-"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let doc: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is the document alone");
    let steps: Vec<u64> = doc["energy"]["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["step"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, vec![0, 3, 6], "energy samples with --check");
    assert!(doc["check"]["lockstep_ok"].as_bool().unwrap());
    assert!(
        err.contains("throughput not measured") && err.contains("--check"),
        "{err}"
    );
    assert_eq!(doc["kind"], "run");
    assert!(doc["created_utc"].is_string() && doc["schema_version"] == 1);

    let dir = std::env::temp_dir().join(format!("atoms-bench-alone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let conf = dir.join("bounce.conf");
    std::fs::copy(
        format!("{}/scenarios/bounce.conf", env!("CARGO_MANIFEST_DIR")),
        &conf,
    )
    .unwrap();
    let json = dir.join("run.json");
    let o = bin()
        .arg("run")
        .arg(&conf)
        .args(["--steps", "2", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("no physics sidecar") && err.contains("response = \"none\""),
        "{err}"
    );
    assert!(out.contains("wrote") && out.contains("run.json"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}
