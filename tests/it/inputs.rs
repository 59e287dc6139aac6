//! Every flag's bounds: a value outside them exits 2 with a message that names the value and
//! what is allowed, before any GPU work (these cases need no adapter, except where noted).

use std::process::Command;

fn bad(args: &[&str], fragments: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for f in fragments {
        assert!(err.contains(f), "{args:?}: stderr lacks {f:?}: {err}");
    }
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{args:?}: {err}");
}

#[test]
fn atom_counts_have_bounds() {
    bad(&["sweep", "--atoms", "2^40"], &["2^40", "2^30"]);
    bad(&["sweep", "--atoms", "0"], &["at least 1"]);
    bad(&["sweep", "--atoms", "2^12..2^10"], &["lo <= hi"]);
    bad(&["sweep", "--atoms", "12q"], &["12q"]);
    bad(&["study", "lj-stability", "--atoms", "1"], &["1", "2.."]);
}

#[test]
fn workgroups_have_bounds() {
    for cmd in ["run", "sweep"] {
        bad(&[cmd, "--workgroup", "0"], &["0", "1..=1024"]);
        bad(&[cmd, "--workgroup", "4096"], &["4096", "1..=1024"]);
    }
    bad(&["sweep", "--workgroup", "64,0"], &["0", "1..=1024"]);
}

#[test]
fn fractions_and_durations_have_bounds() {
    for t in ["nan", "-1", "0", "inf", "11"] {
        bad(
            &["compare", &format!("--threshold={t}"), "a.json", "b.json"],
            &[t, "--threshold"],
        );
    }
    bad(
        &["compare", "--alpha", "1", "a.json", "b.json"],
        &["(0, 1)"],
    );
    bad(&["sweep", "--budget-s", "0"], &["--budget-s", "> 0"]);
    bad(
        &["sweep", "--target-noise", "nan"],
        &["--target-noise", "nan"],
    );
    bad(&["sweep", "--max-call-s", "-2"], &["-2"]);
    bad(
        &["sweep", "--min-samples", "0"],
        &["--min-samples", "at least 1"],
    );
    bad(
        &["sweep", "--min-samples", "20", "--max-samples", "10"],
        &["--max-samples 10", "--min-samples 20"],
    );
    bad(&["run", "--verlet-skin", "-0.1"], &["-0.1", ">= 0"]);
    bad(&["run", "--gravity", "nan"], &["--gravity", "finite"]);
    bad(
        &["render", "--out", "x.png", "--width", "0"],
        &["--width", "0"],
    );
}

#[test]
fn names_are_checked_against_what_exists() {
    bad(&["run", "--kernels", "grid"], &["grid", "collision-grid"]);
    bad(
        &["run", "--kernels", "collision-v1,v2"],
        &["one detection kernel"],
    );
    bad(&["run", "--lj-kernel", "lj-v3"], &["lj-v3", "lj-verlet"]);
    bad(
        &["study", "lj-foo"],
        &["lj-foo", "lj-stability", "lj-attraction"],
    );
    bad(
        &["study", "nope"],
        &["nope", "singularity", "lj-attraction"],
    );
    bad(&["sweep", "--kernels", "collision-v9"], &["collision-v9"]);
}

#[test]
fn outputs_are_checked_before_work_starts() {
    let d = std::env::temp_dir().join(format!("atoms-bench-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let dir = d.to_str().unwrap();
    bad(&["sweep", "--out", dir], &["--out", "is a directory"]);
    bad(
        &["run", "--steps", "1", "--json", dir],
        &["--json", "is a directory"],
    );
    bad(&["render", "--out", dir], &["--out", "is a directory"]);
    bad(
        &["compare", "missing-a.json", "missing-b.json"],
        &["missing-a.json"],
    );
}

/// The help of each flag says what it takes.
#[test]
fn every_flag_has_help() {
    for cmd in ["run", "sweep", "compare", "study", "render"] {
        let o = Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
            .args([cmd, "--help"])
            .output()
            .unwrap();
        let help = String::from_utf8_lossy(&o.stdout);
        let mut lines = help.lines().peekable();
        while let Some(l) = lines.next() {
            // Clap prints each flag or argument indented by two spaces, its help by ten.
            let t = l.trim_start();
            let is_flag = l.starts_with("  ")
                && !l.starts_with("   ")
                && (t.starts_with('-') || t.starts_with('<') || t.starts_with('['));
            if is_flag && !t.starts_with("-h") && !t.starts_with("-V") {
                // Clap prints the help on the same line or on the next, indented.
                let same_line = t.split("  ").filter(|s| !s.trim().is_empty()).count() > 1;
                let next = lines
                    .peek()
                    .is_some_and(|n| n.starts_with("          ") && !n.trim().is_empty());
                assert!(same_line || next, "{cmd}: {t:?} has no help:\n{help}");
            }
        }
    }
    let run = Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
        .args(["run", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&run.stdout);
    assert!(
        help.contains("collision-grid") && !help.contains(" or grid"),
        "{help}"
    );
}
