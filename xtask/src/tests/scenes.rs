//! The page of what each scene needs, from synthetic per-scene sweeps: each scene's step comes
//! from the library's plan of its physics, its cost from the points of its own sweep.

use serde_json::{json, Value};

use super::{write_doc, TempDir};
use crate::report;

/// A point of a per-scene sweep: `kernel` on the builtin scene `scene`, `ms` per call.
fn point(kernel: &str, family: &str, scene: &str, n: u64, ms: f64) -> Value {
    json!({
        "id": format!("{kernel}/{scene}/wg=64/checked"), "kernel": kernel, "family": family,
        "scene": scene, "n_atoms": n, "workgroup": 64, "shader_checks": "checked",
        "timing": {"median_ns": ms * 1e6}
    })
}

fn scene_sweep(scene: &str, n: u64, freeze_ms: f64) -> Value {
    json!({"points": [
        point("update-position-atom", "per-atom", scene, n, 1.0),
        point("border", "per-atom", scene, n, 1.0),
        point("gravity", "per-atom", scene, n, 1.0),
        point("move-vertices", "per-atom", scene, n, 8.0),
        point("collision-v3", "collision", scene, n, 9.0),
        point("collision-v3+freeze", "collision-response", scene, n, freeze_ms),
        point("collision-v3+elastic-rotation", "collision-response", scene, n, 30.0),
    ]})
}

fn page(files: &[(std::path::PathBuf, Vec<u8>)]) -> String {
    let (_, bytes) = files
        .iter()
        .find(|(p, _)| p.ends_with("scenes.md"))
        .expect("a scenes page");
    String::from_utf8(bytes.clone()).unwrap()
}

/// `huge` asks for the freeze response and no gravity: its step is detection + freeze, the
/// walls, the update and the mesh (10 + 1 + 1 + 8 = 20 ms); the full step adds gravity and
/// takes the elastic response instead (30 + 1 + 1 + 1 + 8 = 41 ms). `default` runs the elastic
/// response, so it leaves out gravity only.
#[test]
fn each_scene_costs_what_its_plan_runs() {
    let tmp = TempDir::new("scenes");
    let dir = tmp.data().join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    write_doc(&dir.join("huge.json"), scene_sweep("huge", 16384, 10.0));
    write_doc(&dir.join("default.json"), scene_sweep("default", 108, 10.0));
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let page = page(&files);
    for needle in [
        "| `huge` | 2^14 | collision-v3+freeze + border + update-position-atom + move-vertices | 20.0 ms | 41.0 ms | 2.05 |",
        "Its step leaves out `collision-v3+elastic-rotation` (30.0 ms), `gravity` (1.00 ms). Its largest part is `collision-v3+freeze`, 50.0% of its step.",
        "| `default` | 108 | collision-v3+elastic-rotation + border + update-position-atom + move-vertices | 40.0 ms | 41.0 ms | 1.02 |",
        "Its step leaves out `gravity` (1.00 ms). Its largest part is `collision-v3+elastic-rotation`, 75.0% of its step.",
    ] {
        assert!(page.contains(needle), "scenes.md lacks {needle:?}:\n{page}");
    }
    let summary = super::readme_of(&files);
    assert!(summary.contains("[What each scene needs](scenes.md)"));
    // The family pages draw the sweeps of the data directory and leave the per-scene ones out.
    write_doc(
        &tmp.data().join("top.json"),
        scene_sweep("default", 108, 10.0),
    );
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let families: Vec<String> = files
        .iter()
        .filter(|(p, _)| p.to_string_lossy().contains("family-"))
        .map(|(_, b)| String::from_utf8(b.clone()).unwrap())
        .collect();
    assert!(!families.is_empty() && families.iter().any(|f| f.contains("`top.json`")));
    assert!(families.iter().all(|f| !f.contains("scenes/")));

    // A file of scenes/ that is not a sweep is refused, naming it.
    std::fs::write(
        dir.join("notes.json"),
        br#"{"kind": "study", "study": "clusters"}"#,
    )
    .unwrap();
    let err = report::generate(&tmp.data(), &tmp.0).unwrap_err();
    assert!(format!("{err:#}").contains("scenes/notes.json"), "{err:#}");
}
