//! Embeds the commit and the dirty state of the tree the binary is built from, so that every
//! results document names its code even when the binary runs outside the repository (on a
//! device machine, from /tmp). A value given in the environment at build time wins.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    for path in ["src", "shaders", "Cargo.toml"] {
        println!("cargo:rerun-if-changed={path}");
    }
    // The files a commit, a checkout or a staged change touches: HEAD, the branch it names,
    // packed refs and the index (paths from git itself, so a worktree works too).
    let mut git_paths = vec!["HEAD".to_string(), "index".into(), "packed-refs".into()];
    git_paths.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for p in git_paths {
        if let Some(path) = git(&["rev-parse", "--git-path", &p]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    println!("cargo:rerun-if-env-changed=ATOMS_BENCH_GIT_COMMIT");
    println!("cargo:rerun-if-env-changed=ATOMS_BENCH_GIT_DIRTY");
    if std::env::var_os("ATOMS_BENCH_GIT_COMMIT").is_some() {
        return;
    }
    // Only this repository's own history: a copy of the sources inside another checkout
    // (the gate's baseline) must not take that checkout's commit.
    let top = git(&["rev-parse", "--show-toplevel"]);
    let here = std::env::var("CARGO_MANIFEST_DIR").ok();
    let same = match (&top, &here) {
        (Some(t), Some(h)) => std::fs::canonicalize(t).ok() == std::fs::canonicalize(h).ok(),
        _ => false,
    };
    if !same {
        return;
    }
    if let Some(commit) = git(&["rev-parse", "HEAD"]) {
        println!("cargo:rustc-env=ATOMS_BENCH_GIT_COMMIT={commit}");
        if let Some(status) = git(&[
            "--no-optional-locks",
            "status",
            "--porcelain",
            "--untracked-files=no",
        ]) {
            let dirty = if status.is_empty() { 0 } else { 1 };
            println!("cargo:rustc-env=ATOMS_BENCH_GIT_DIRTY={dirty}");
        }
    }
}
