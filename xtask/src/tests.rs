//! End-to-end tests of the report: synthetic data in temporary directories, and the staleness
//! check of the real `report/` directory.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::report;

mod ablation;
mod analyses;
mod fixtures;
mod peers;
mod repeats;
mod responses;
mod roofline;
mod scenes;
mod studies;

/// Writes a fixture, completed as `atoms-bench` would write it.
fn write_doc(path: &Path, doc: Value) {
    let doc = fixtures::complete(path, doc);
    std::fs::write(path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("xtask-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(p.join("data")).unwrap();
        TempDir(p)
    }
    fn data(&self) -> PathBuf {
        self.0.join("data")
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A deterministic sweep point with 15 samples spread ±1% around `median_s`.
fn point(kernel: &str, n: u64, wg: u64, checks: &str, median_s: f64) -> Value {
    let median_ns = median_s * 1e9;
    let samples: Vec<f64> = (0..15)
        .map(|i| median_ns * (1.0 + 0.0015 * ((i * 7 % 15) as f64 - 7.0)))
        .collect();
    let mad = median_ns * 0.0015 * 4.0;
    let per_call = (n * (n - 1) / 2) as f64;
    json!({
        "id": format!("{kernel}/gas:n={n}/wg={wg}/{checks}"),
        "kernel": kernel, "family": "collision", "scene": format!("gas:n={n}"),
        "n_atoms": n, "workgroup": wg, "shader_checks": checks, "seed": 1, "status": "ok",
        "timing": {
            "method": "gpu-timestamp", "warmup": 3, "samples_ns": samples, "n_invalid": 0,
            "median_ns": median_ns, "min_ns": samples.iter().cloned().fold(f64::MAX, f64::min),
            "mean_ns": median_ns, "mad_ns": mad, "stdev_ns": mad * 1.5,
            "rel_noise": 1.4826 * mad / (median_ns * (15f64).sqrt()), "n_samples": 15,
            "wall_s": 0.5, "some_future_field": true
        },
        "work": {"unit": "pair-tests", "per_call": per_call, "per_s": per_call / median_s},
        "correctness": {"metric": "pair-set", "ok": true, "checked_atoms": n.min(4096),
                        "cap": 4096, "missing": 0, "extra": 0, "ambiguous": (n % 3)}
    })
}

/// Pair-test time model: launch overhead + pairs / rate.
fn model(n: u64, overhead_s: f64, rate: f64) -> f64 {
    overhead_s + (n * (n - 1) / 2) as f64 / rate
}

fn sweep(gpu: bool) -> Value {
    let mut points = Vec::new();
    for &n in &[1024u64, 4096, 16384, 65536, 262144] {
        for &wg in &[64u64, 256] {
            let wgf = if wg == 64 { 1.0 } else { 1.03 };
            let (t1, t2, t3) = if gpu {
                let t1 = model(n, 5e-6, 0.8e12) * wgf;
                // v2: half the threads hurts at small N, same at large N.
                let t2 = t1 * if n <= 4096 { 1.4 } else { 1.01 };
                let t3 = model(n, 8e-6, 2.4e12) * wgf;
                (t1, t2, t3)
            } else {
                let t1 = model(n, 2e-5, 2.0e9) * wgf;
                (t1, t1 / 1.15, model(n, 4e-5, 2.6e9) * wgf)
            };
            points.push(point("collision-v1", n, wg, "unchecked", t1));
            points.push(point("collision-v2", n, wg, "unchecked", t2));
            points.push(point("collision-v3", n, wg, "unchecked", t3));
            points.push(point("collision-v3", n, wg, "checked", t3 * 1.4));
        }
    }
    points.push(json!({
        "id": "collision-v1/gas:n=1048576/wg=64/unchecked", "kernel": "collision-v1",
        "family": "collision", "scene": "gas:n=1048576", "n_atoms": 1048576, "workgroup": 64,
        "shader_checks": "unchecked", "seed": 1, "status": "skipped",
        "reason": "over the time limit of 2 s per call"
    }));
    points.push(json!({
        "id": "collision-v2/gas:n=1048576/wg=64/unchecked", "kernel": "collision-v2",
        "family": "collision", "scene": "gas:n=1048576", "n_atoms": 1048576, "workgroup": 64,
        "shader_checks": "unchecked", "seed": 1, "status": "failed",
        "reason": "device lost | out of memory", "timing": null, "work": null
    }));
    let (name, device_type, ceilings) = if gpu {
        (
            "NVIDIA H100 80GB HBM3",
            "DiscreteGpu",
            json!({"pair_tests_per_s": {"value": 3.7e12, "source": "instruction issue"}}),
        )
    } else {
        ("llvmpipe (LLVM 15.0.7, 256 bits)", "Cpu", Value::Null)
    };
    let mut doc = json!({
        "schema_version": 1,
        "tool": {"name": "atoms-bench", "version": "0.1.0", "git_commit": "0123456789abcdef",
                 "git_dirty": false},
        "created_utc": "2025-01-01T00:00:00Z", "updated_utc": "2025-01-01T01:00:00Z",
        "host": {"hostname": "box", "os": "linux", "arch": "x86_64", "cpu_threads": 16},
        "command_line": ["atoms-bench", "sweep", "--kernels", "collision-v1,v2,v3"],
        "adapter": {"name": name, "vendor": 4318, "device": 8896, "device_type": device_type,
                    "driver": "drv", "driver_info": "1.2.3", "backend": "Vulkan"},
        "wgpu_version": "30.0.2",
        "settings": {"warmup": 3, "min_samples": 10, "max_samples": 200,
                     "target_rel_noise": 0.01, "budget_s": 2.0, "check_cap": 4096},
        "points": points,
        "an_unknown_top_level_field": [1, 2, 3]
    });
    if !ceilings.is_null() {
        doc["device_ceilings"] = ceilings;
    }
    doc
}

fn write_sample(dir: &Path) {
    write_doc(&dir.join("h100.json"), sweep(true));
    write_doc(&dir.join("lavapipe.json"), sweep(false));
    // A study without series, from an unknown commit.
    write_doc(
        &dir.join("study-rotation.json"),
        json!({"kind": "study", "study": "lj-attraction"}),
    );
    std::fs::write(
        dir.join("trace.json"),
        br#"{"kind": "lj-trace", "steps": [1, 2]}"#,
    )
    .unwrap();
    for (name, doc) in studies::studies() {
        write_doc(&dir.join(format!("study-{name}-lavapipe.json")), doc);
    }
    std::fs::write(dir.join("notes.txt"), b"ignored").unwrap();
}

/// The report's text: `README.md` followed by every detail page it links, in its order.
fn readme_of(files: &[(PathBuf, Vec<u8>)]) -> String {
    let page = |name: &str| {
        files
            .iter()
            .find(|(p, _)| p.ends_with(name))
            .map(|(_, b)| String::from_utf8(b.clone()).unwrap())
    };
    let summary = page("README.md").expect("README.md generated");
    let mut all = summary.clone();
    for link in summary.split("](").skip(1) {
        let target = &link[..link.find(')').unwrap()];
        if target.ends_with(".md") && !target.contains('/') {
            all.push_str(
                &page(target).unwrap_or_else(|| panic!("README links {target}, not produced")),
            );
        }
    }
    all
}

/// The paths of the generated files, relative to the report directory `root`.
fn names_of(files: &[(PathBuf, Vec<u8>)], root: &Path) -> Vec<String> {
    files
        .iter()
        .map(|(p, _)| p.strip_prefix(root).unwrap().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn the_summary_is_short_and_links_every_page() {
    let tmp = TempDir::new("pages");
    write_sample(&tmp.data());
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let summary = String::from_utf8(
        files
            .iter()
            .find(|(p, _)| p.ends_with("README.md"))
            .unwrap()
            .1
            .clone(),
    )
    .unwrap();
    let lines = summary.lines().count();
    assert!(lines <= 250, "README.md has {lines} lines");
    assert!(
        summary.contains("**Mixed code versions:** 6 of 7 documents come from commit `0123456789ab`; these come from another commit or a modified tree, so compare their numbers with care: `study-rotation.json` (unknown)."),
        "{summary}"
    );
    let pages: Vec<String> = files
        .iter()
        .filter(|(p, _)| p.extension().is_some_and(|e| e == "md") && !p.ends_with("README.md"))
        .map(|(p, _)| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(pages.len() >= 3, "{pages:?}");
    for p in &pages {
        assert!(
            summary.contains(&format!("]({p})")),
            "README.md does not link {p}"
        );
    }
}

#[test]
fn synthetic_report() {
    let tmp = TempDir::new("synthetic");
    write_sample(&tmp.data());
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let readme = readme_of(&files);

    // Data sets, crossovers, ceilings, the v2 question.
    assert!(
        readme.contains("NVIDIA H100 80GB HBM3 (Vulkan)"),
        "{readme}"
    );
    assert!(readme.contains("llvmpipe (LLVM 15.0.7, 256 bits) (Vulkan)"));
    assert!(
        readme.contains("`trace.json` (kind `lj-trace`)"),
        "{readme}"
    );
    assert!(
        !readme.contains("(kind `study`)"),
        "studies are drawn, not listed as not drawn"
    );
    assert!(readme.contains("Crossovers between variants (N where the fastest changes)"));
    // On the GPU model, v1 wins at 2^10 and v3 from 2^12 on.
    assert!(
        readme.contains(
            "- between N = 2^10 and 2^12: collision-v1 wg=64 unchecked → collision-v3 wg=64 \
             unchecked"
        ),
        "{readme}"
    );
    assert!(readme.contains("Best fraction of the device ceiling"));
    assert!(readme.contains("no `device_ceilings.pair_tests_per_s` for this device"));
    assert!(readme.contains("### Is v2 really faster than v1?"));
    assert!(readme.contains("**Answer: only in part.**"), "{readme}");
    assert!(readme.contains("v2 slower"));
    assert!(readme.contains("v2 faster"));
    assert!(readme.contains("How to avoid the problem"));
    assert!(readme.contains("v3 is faster than v1 at every N ≥ 4096 measured"));
    assert!(readme.contains("**skipped**: over the time limit"));
    assert!(readme.contains("**failed**: device lost \\| out of memory"));
    assert!(readme.contains("(figures/collision-devices.svg)"));

    // Figures: per device time and throughput, and across devices; SVG and PNG of each.
    let names = names_of(&files, &tmp.0);
    for stem in [
        "collision-time-nvidia-h100-80gb-hbm3-vulkan",
        "collision-throughput-nvidia-h100-80gb-hbm3-vulkan",
        "collision-time-llvmpipe-llvm-15-0-7-256-bits-vulkan",
        "collision-throughput-llvmpipe-llvm-15-0-7-256-bits-vulkan",
        "collision-devices",
    ] {
        for ext in ["svg", "png"] {
            let name = format!("figures/{stem}.{ext}");
            assert!(names.contains(&name), "{name} not in {names:?}");
            assert!(readme.contains(&name), "README does not link {name}");
        }
    }
    for (p, bytes) in &files {
        match p.extension().and_then(|e| e.to_str()) {
            Some("svg") => {
                let t = std::str::from_utf8(bytes).unwrap();
                assert!(t.starts_with("<svg"), "{}", p.display());
                // Figures whose x axis is not the atom count.
                let other_x = p.file_name().is_some_and(|n| {
                    let n = n.to_string_lossy();
                    ["study-", "precision-", "roofline-"]
                        .iter()
                        .any(|prefix| n.starts_with(prefix))
                });
                assert!(other_x || t.contains("atoms N"), "{}", p.display());
            }
            Some("png") => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n"),
            _ => {}
        }
    }
    let thr = files
        .iter()
        .find(|(p, _)| p.ends_with("collision-throughput-nvidia-h100-80gb-hbm3-vulkan.svg"))
        .unwrap();
    let t = std::str::from_utf8(&thr.1).unwrap();
    assert!(t.contains("pair tests / s"));
    assert!(t.contains("ceiling 3.70e12"));

    // Every figure is linked from the README, and every linked figure exists.
    for n in names.iter().filter(|n| n.starts_with("figures/")) {
        assert!(readme.contains(n.as_str()), "README does not link {n}");
    }
    for link in readme.split("(figures/").skip(1) {
        let target = format!("figures/{}", &link[..link.find(')').unwrap()]);
        assert!(
            names.contains(&target),
            "README links {target}, which is not produced"
        );
    }

    // Deterministic.
    let again = report::generate(&tmp.data(), &tmp.0).unwrap();
    assert!(files == again, "two runs on the same data differ");
}

#[test]
fn sample_out() {
    let Some(out) = std::env::var_os("XTASK_SAMPLE_OUT") else {
        return;
    };
    let out = PathBuf::from(out);
    std::fs::create_dir_all(out.join("data")).unwrap();
    write_sample(&out.join("data"));
    report::write(&out.join("data"), &[], &out).unwrap();
}

#[test]
fn write_then_check() {
    let tmp = TempDir::new("check");
    write_sample(&tmp.data());
    assert!(!report::check(&tmp.data(), &[], &tmp.0).unwrap().is_empty());
    report::write(&tmp.data(), &[], &tmp.0).unwrap();
    assert_eq!(
        report::check(&tmp.data(), &[], &tmp.0).unwrap(),
        Vec::<String>::new()
    );

    std::fs::write(tmp.0.join("README.md"), b"edited").unwrap();
    std::fs::write(tmp.0.join("figures/old-figure.svg"), b"<svg/>").unwrap();
    std::fs::remove_file(tmp.0.join("figures/collision-devices.png")).unwrap();
    let problems = report::check(&tmp.data(), &[], &tmp.0).unwrap();
    assert_eq!(problems.len(), 3, "{problems:?}");
    let has = |prefix: &str, suffix: &str| {
        problems
            .iter()
            .any(|p| p.starts_with(prefix) && p.ends_with(suffix))
    };
    assert!(has("missing:", "collision-devices.png"), "{problems:?}");
    assert!(has("differs:", "README.md"), "{problems:?}");
    assert!(
        has("not produced by the data", "old-figure.svg"),
        "{problems:?}"
    );

    let (_, removed) = report::write(&tmp.data(), &[], &tmp.0).unwrap();
    assert_eq!(removed, 1);
    assert!(report::check(&tmp.data(), &[], &tmp.0).unwrap().is_empty());
}

#[test]
fn empty_data_dir() {
    let tmp = TempDir::new("empty");
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let names: Vec<_> = files.iter().map(|(p, _)| p.file_name().unwrap()).collect();
    assert_eq!(names, ["README.md", "frames.md"]);
    assert!(readme_of(&files).contains("There is no data yet"));
    report::write(&tmp.data(), &[], &tmp.0).unwrap();
    assert!(report::check(&tmp.data(), &[], &tmp.0).unwrap().is_empty());
}

#[test]
fn malformed_file_is_named() {
    let tmp = TempDir::new("malformed");
    write_sample(&tmp.data());
    std::fs::write(
        tmp.data().join("broken.json"),
        br#"{"points": [{"n_atoms": "many"}]}"#,
    )
    .unwrap();
    let err = report::generate(&tmp.data(), &tmp.0).unwrap_err();
    assert!(format!("{err:#}").contains("broken.json"), "{err:#}");
}

/// `report/` must be what `report/data/` produces: run `cargo xtask report` after changing
/// the data or the generator.
#[test]
fn report_dir_is_up_to_date() {
    let dir = crate::default_report_dir();
    let problems = report::check(&dir.join("data"), &[], &dir).unwrap();
    assert!(
        problems.is_empty(),
        "report/ is out of date with report/data/ — run `cargo xtask report`:\n  {}",
        problems.join("\n  ")
    );
}
