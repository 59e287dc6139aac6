//! Every flag's bounds: a value outside them exits 2 with a message that names the value and
//! what is allowed, before any GPU work (these cases need no adapter, except where noted).

use std::process::Command;

/// One bad input of `tests/data/bad-inputs.json` (the same table the report's reliability
/// table is measured from): `{dir}` in an argument is an existing directory.
#[derive(serde::Deserialize)]
struct Case {
    args: Vec<String>,
    expect: Vec<String>,
}

fn root() -> &'static str {
    env!("CARGO_MANIFEST_DIR")
}

#[test]
fn every_bad_input_exits_2_and_names_the_value() {
    let dir = std::env::temp_dir().join(format!("atoms-bench-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let table = std::fs::read_to_string(format!("{}/tests/data/bad-inputs.json", root())).unwrap();
    let cases: Vec<Case> = serde_json::from_str(&table).unwrap();
    assert!(cases.len() >= 30, "the table lost its cases");
    let mut failures = Vec::new();
    for c in &cases {
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{dir}", dir.to_str().unwrap()))
            .collect();
        let o = Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
            .args(&args)
            .current_dir(root())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let lacks: Vec<&String> = c
            .expect
            .iter()
            .filter(|f| !err.contains(f.as_str()))
            .collect();
        if o.status.code() != Some(2) || !lacks.is_empty() || err.contains("XDG_RUNTIME_DIR") {
            failures.push(format!(
                "{args:?}: exit {:?}, lacks {lacks:?}: {err}",
                o.status.code()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Output folders that do not exist yet are created, by every command that writes.
#[test]
fn missing_output_folders_are_created() {
    if crate::gpu().is_none() {
        return;
    }
    let d = std::env::temp_dir().join(format!("atoms-bench-outdirs-{}", std::process::id()));
    let png = d.join("missing/dir/f.png");
    let o = Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
        .args([
            "render", "bounce", "--width", "64", "--height", "48", "--out",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(png.exists());
}

/// The help of each flag says what it takes.
#[test]
fn every_flag_has_help() {
    for cmd in ["run", "sweep", "compare", "ab", "study", "render"] {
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
