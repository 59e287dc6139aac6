//! `atoms-bench ab`: what it refuses before anything runs (exit 2, no document written), how it
//! treats a sweep that fails a point (exit 3: a status for the verdicts) or fails otherwise
//! (fatal, its stderr shown), shown with a stand-in binary that writes a prepared document;
//! then on the real binary, which passes against itself and catches an injected slowdown of
//! one kernel by name. The two measured tests compare timings only through ab's own verdict
//! (paired rounds, a sign test) with a threshold of 50%, beyond the spread of one binary
//! against itself on a loaded machine, and well inside the injected factor of two.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
}

const BIN: &str = env!("CARGO_BIN_EXE_atoms-bench");

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("atoms-bench-ab-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `ab` with `args` and asserts its exit code.
fn ab<S: AsRef<str>>(args: &[S], code: i32) -> String {
    let args: Vec<&str> = args.iter().map(AsRef::as_ref).collect();
    let o = bin().arg("ab").args(&args).output().unwrap();
    let t = text(&o);
    assert_eq!(o.status.code(), Some(code), "ab {}: {t}", args.join(" "));
    t
}

/// The table row of the point whose id starts with `prefix`.
fn row<'t>(out: &'t str, prefix: &str) -> &'t str {
    let start = format!("| {prefix}");
    out.lines()
        .find(|l| l.starts_with(&start))
        .unwrap_or_else(|| panic!("no row for {prefix}: {out}"))
}

fn documents(d: &Path) -> usize {
    std::fs::read_dir(d)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "json")
        })
        .count()
}

/// Too few rounds, a binary that is missing or not executable, and sweep flags that would
/// take ab's own (`--out`, `--resume`) are refused with exit 2 before any sweep runs.
#[test]
fn ab_refuses_what_cannot_give_a_verdict_before_anything_runs() {
    let d = dir("refuse");
    let out = d.join("rounds");
    let out = out.to_str().unwrap();
    let sweep = ["--", "--kernels", "collision-v1", "--atoms", "256"];
    let with = |extra: &[&str]| -> Vec<String> {
        let all = [&["--out", out][..], extra, &sweep].concat();
        all.into_iter().map(str::to_string).collect()
    };

    let t = ab(&with(&[BIN, BIN, "--rounds", "4"]), 2);
    assert!(t.contains("--rounds 4") && t.contains("at least 5"), "{t}");

    let missing = d.join("no-such-binary");
    let t = ab(&with(&[missing.to_str().unwrap(), BIN]), 2);
    assert!(
        t.contains("BASE_BIN") && t.contains("no-such-binary"),
        "{t}"
    );

    let plain = d.join("not-executable");
    std::fs::write(&plain, "#!/bin/sh\nexit 0\n").unwrap();
    let t = ab(&with(&[BIN, plain.to_str().unwrap()]), 2);
    assert!(t.contains("NEW_BIN") && t.contains("not executable"), "{t}");

    for own in ["--out", "--resume"] {
        let o = bin()
            .args(["ab", BIN, BIN, "--out", out, "--"])
            .args(["--kernels", "collision-v1", own, "x.json"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(own), "{}", text(&o));
    }
    let t = ab(&with(&[BIN, BIN, "--new-env", "NOT-A-PAIR"]), 2);
    assert!(t.contains("KEY=VALUE"), "{t}");

    let ran = Path::new(out).exists().then(|| documents(Path::new(out)));
    assert!(ran.is_none_or(|n| n == 0), "documents written: {ran:?}");
}

/// compare's and ab's help state their exit codes.
#[test]
fn compare_and_ab_document_their_exit_codes() {
    for cmd in ["compare", "ab"] {
        let o = Command::new(BIN).args([cmd, "--help"]).output().unwrap();
        let t = text(&o);
        assert_eq!(o.status.code(), Some(0), "{t}");
        for f in [
            "Exit codes:",
            "0  no regression",
            "1  a clear slowdown",
            "2  bad input",
        ] {
            assert!(t.contains(f), "{cmd} --help lacks {f:?}: {t}");
        }
    }
}

/// A stand-in for a binary's `sweep`: copies `$FAKE_DOC` (else `base`) to the path after its
/// `--out`, prints `$FAKE_MESSAGE` on stderr and exits `$FAKE_CODE` (else 0).
#[cfg(unix)]
fn stand_in(d: &Path, base: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let script = d.join("fake-sweep");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\nwhile [ $# -gt 0 ]; do [ \"$1\" = --out ] && out=$2; shift; done\n\
             cp \"${{FAKE_DOC:-{}}}\" \"$out\" || exit 9\n\
             echo \"fake sweep: ${{FAKE_MESSAGE:-}}\" >&2\nexit \"${{FAKE_CODE:-0}}\"\n",
            base.display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    script
}

/// A committed sweep, and a copy of it whose collision-v2 points failed.
#[cfg(unix)]
fn documents_with_a_failed_point(d: &Path) -> (PathBuf, PathBuf) {
    let good = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/report/data/lavapipe-collision.json"
    ));
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&good).unwrap()).unwrap();
    for p in doc["points"].as_array_mut().unwrap() {
        if p["kernel"] == "collision-v2" {
            p["status"] = "failed".into();
            p["reason"] = "lost by the stand-in".into();
        }
    }
    let bad = d.join("failed-v2.json");
    std::fs::write(&bad, doc.to_string()).unwrap();
    (good, bad)
}

/// A sweep that exits 3 (a failed point) is kept as a round, and the point's status change
/// fails ab (exit 1) by name; the round's line says which side failed.
#[cfg(unix)]
#[test]
fn ab_reports_a_point_that_failed_in_the_new_sweep() {
    let d = dir("exit3");
    let (good, bad) = documents_with_a_failed_point(&d);
    let fake = stand_in(&d, &good);
    let fake = fake.to_str().unwrap();
    let out = d.join("rounds");
    let doc = format!("FAKE_DOC={}", bad.display());
    let t = ab(
        &[
            fake,
            fake,
            "--out",
            out.to_str().unwrap(),
            "--new-env",
            &doc,
            "--new-env",
            "FAKE_CODE=3",
            "--",
            "--kernels",
            "collision-v1,v2",
        ],
        1,
    );
    assert!(
        t.contains("a point failed in the new sweep (exit 3)"),
        "{t}"
    );
    let v2 = row(&t, "collision-v2/");
    assert!(v2.contains("Worse") && v2.contains("ok -> failed"), "{v2}");
    assert!(!row(&t, "collision-v1/").contains("Worse"), "{t}");
    assert_eq!(documents(&out), 10);
}

/// A sweep that ends otherwise stops ab, with its stderr: exit 2 when the sweep refused its
/// flags, 1 for anything else.
#[cfg(unix)]
#[test]
fn ab_stops_on_a_sweep_that_fails_and_shows_its_stderr() {
    let d = dir("fatal");
    let (good, _) = documents_with_a_failed_point(&d);
    let fake = stand_in(&d, &good);
    let fake = fake.to_str().unwrap();
    let out = d.join("rounds");
    for (code, expect) in [("1", 1), ("2", 2)] {
        let env = format!("FAKE_CODE={code}");
        let t = ab(
            &[
                fake,
                fake,
                "--out",
                out.to_str().unwrap(),
                "--new-env",
                &env,
                "--new-env",
                "FAKE_MESSAGE=the device melted",
                "--",
                "--kernels",
                "collision-v1",
            ],
            expect,
        );
        for f in [
            "the new sweep of round 1",
            &format!("exited {code}"),
            "the device melted",
        ] {
            assert!(t.contains(f), "exit {code}: lacks {f:?}: {t}");
        }
    }
}

/// Sweep flags of a small, quick sweep.
const TINY: [&str; 9] = [
    "--",
    "--kernels",
    "collision-v1,v3",
    "--atoms",
    "1024",
    "--budget-s",
    "0.05",
    "--seed",
    "1",
];

fn measured_ab(tag: &str, extra: &[&str], code: i32) -> String {
    let out = dir(tag).join("rounds");
    let mut args = vec![BIN, BIN, "--rounds", "5", "--threshold", "0.5"];
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    args.extend_from_slice(&TINY);
    let t = ab(&args, code);
    assert_eq!(documents(&out), 10, "{t}");
    t
}

/// The binary against itself: five rounds, each logged, and no verdict of a change.
#[test]
fn ab_passes_a_binary_against_itself() {
    if crate::gpu().is_none() {
        return;
    }
    let _gpu = crate::gpu_lock();
    let t = measured_ab("self", &[], 0);
    for f in [
        "round 5 of 5 done",
        "5 paired rounds",
        "no clear regression",
    ] {
        assert!(t.contains(f), "lacks {f:?}: {t}");
    }
    for kernel in ["collision-v1/", "collision-v3/"] {
        let r = row(&t, kernel);
        assert!(!r.contains("Slower") && !r.contains("Worse"), "{r}");
    }
}

/// `ATOMS_BENCH_FAULT=slow-collision-v3` on the new side only runs collision-v3's detection
/// twice in each timed call: ab fails (exit 1) and names collision-v3 alone.
#[test]
fn ab_catches_an_injected_slowdown_of_one_kernel() {
    if crate::gpu().is_none() {
        return;
    }
    let _gpu = crate::gpu_lock();
    let t = measured_ab(
        "slow",
        &["--new-env", "ATOMS_BENCH_FAULT=slow-collision-v3"],
        1,
    );
    assert!(row(&t, "collision-v3/").contains("Slower"), "{t}");
    assert!(!row(&t, "collision-v1/").contains("Slower"), "{t}");
    assert!(t.contains("1 point(s) clearly slower"), "{t}");
}
