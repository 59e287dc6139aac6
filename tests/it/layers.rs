//! The import graph, read from the source: every top-level module of the library (`src/`) and
//! of the report generator (`xtask/src/`) has a layer, and a module names (`crate::m`) only
//! modules of lower layers. That rules out circles and upward imports at the granularity the
//! code map of ARCHITECTURE.md describes. A new module must be given a layer here.

use std::collections::BTreeMap;
use std::path::Path;

/// The library's modules, lowest first.
const LIBRARY: &[&str] = &[
    "vec3", "mesh", "fault", "io", "scene", "cpu", "gpu", "grid", "kernels", "render", "sim",
    "bench", "suite", "cli",
];

/// The report generator's modules, lowest first; `main` and the tests sit above all.
const REPORT: &[&str] = &[
    "stats",
    "profiles",
    "spirv",
    "repeats",
    "peers",
    "data",
    "model",
    "figures",
    "calibration",
    "roofline",
    "collision",
    "elastic",
    "frames",
    "grid",
    "scenes",
    "lj",
    "study",
    "reliability",
    "precision",
    "targets",
    "text",
    "report",
    "tests",
];

/// The top-level module of every `.rs` file under `root` (a file `a.rs` or a folder `a/`),
/// with the text of its files.
fn sources(root: &Path) -> BTreeMap<String, String> {
    fn walk(dir: &Path, top: Option<&str>, out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let module = top.map(str::to_string).unwrap_or(name);
            if p.is_dir() {
                walk(&p, Some(&module), out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.entry(module)
                    .or_default()
                    .push_str(&std::fs::read_to_string(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, None, &mut out);
    out
}

/// Every `crate::m` a module's text names, for the modules of `layers`.
fn imports<'a>(text: &str, layers: &[&'a str]) -> Vec<&'a str> {
    let mut found = Vec::new();
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + "crate::".len()..];
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if let Some(m) = layers.iter().find(|m| **m == &rest[..end]) {
            found.push(*m);
        }
    }
    found
}

/// The violations of `layers` under `root`: imports of a module at the same or a higher
/// layer, and modules without a layer (the crate roots `lib` and `main` excepted).
fn violations(root: &Path, layers: &[&str]) -> Vec<String> {
    let rank = |m: &str| layers.iter().position(|l| *l == m);
    let mut bad = Vec::new();
    for (module, text) in sources(root) {
        if module == "lib" || module == "main" {
            continue;
        }
        let Some(r) = rank(&module) else {
            bad.push(format!("{}: module {module} has no layer", root.display()));
            continue;
        };
        for m in imports(&text, layers) {
            if m != module && rank(m).unwrap() > r {
                bad.push(format!(
                    "{}: {module} imports the higher module {m}",
                    root.display()
                ));
            }
        }
    }
    bad.sort();
    bad.dedup();
    bad
}

#[test]
fn modules_import_only_lower_layers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut bad = violations(&root.join("src"), LIBRARY);
    bad.extend(violations(&root.join("xtask/src"), REPORT));
    assert!(bad.is_empty(), "import graph:\n{}", bad.join("\n"));
}

/// The check itself catches an upward import, and a module it was not told about.
#[test]
fn an_upward_import_is_caught() {
    let dir = std::env::temp_dir().join(format!("atoms-bench-layers-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("low")).unwrap();
    std::fs::write(dir.join("low/mod.rs"), "use crate::high::X;\n").unwrap();
    std::fs::write(dir.join("high.rs"), "use crate::low;\n").unwrap();
    std::fs::write(dir.join("stray.rs"), "\n").unwrap();
    let bad = violations(&dir, &["low", "high"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(bad.len(), 2, "{bad:?}");
    assert!(
        bad[0].ends_with("low imports the higher module high"),
        "{bad:?}"
    );
    assert!(bad[1].ends_with("module stray has no layer"), "{bad:?}");
}
