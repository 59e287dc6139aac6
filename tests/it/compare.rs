//! The regression gate's verdicts (`atoms-bench compare`), on documents made from a committed
//! sweep with known changes: no timing is measured here, so the verdicts cannot depend on the
//! speed of the machine that runs the test. Paired rounds give verdicts of speed; one
//! document a side gives indicative ratios only, and fails on a worse status or check alone.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("atoms-bench-compare-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn template() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/report/data/lavapipe-collision.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Multiplies every duration of the points of `kernel` ("" for all) by `factor`.
fn scale(doc: &mut Value, kernel: &str, factor: f64) {
    for p in doc["points"].as_array_mut().unwrap() {
        if !(kernel.is_empty() || p["kernel"] == kernel) || p["timing"].is_null() {
            continue;
        }
        let t = &mut p["timing"];
        for key in ["median_ns", "min_ns", "mean_ns", "mad_ns", "stdev_ns"] {
            t[key] = Value::from(t[key].as_f64().unwrap() * factor);
        }
        let s: Vec<f64> = t["samples_ns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() * factor)
            .collect();
        t["samples_ns"] = Value::from(s);
    }
}

/// Writes `rounds` base and new documents; `base_f(i)` and `new_f(i)` give round i's factors
/// on all points, `slow(i)` an extra factor of the new side's collision-v3.
fn rounds(
    tag: &str,
    n: usize,
    base_f: impl Fn(usize) -> f64,
    new_f: impl Fn(usize) -> f64,
    edit_new: impl Fn(usize, &mut Value),
) -> (String, String) {
    let d = dir();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 0..n {
        let mut base = template();
        scale(&mut base, "", base_f(i));
        let mut new = template();
        scale(&mut new, "", new_f(i));
        edit_new(i, &mut new);
        for (doc, side, list) in [(&base, "a", &mut a), (&new, "b", &mut b)] {
            let p = d.join(format!("{tag}-{side}{i}.json"));
            std::fs::write(&p, doc.to_string()).unwrap();
            list.push(p.to_str().unwrap().to_string());
        }
    }
    (a.join(","), b.join(","))
}

fn compare(base: &str, new: &str) -> Output {
    bin()
        .args(["compare", "--threshold", "0.25", base, new])
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A machine that is two times slower in some rounds than in others, on both sides alike (the
/// bimodal lavapipe seen in CI), raises no alarm: pairs are compared within their round.
#[test]
fn paired_rounds_pass_an_unchanged_tree_on_a_bimodal_machine() {
    let mode = |i: usize| if i.is_multiple_of(3) { 2.0 } else { 1.0 };
    let jitter = |i: usize| 1.0 + 0.04 * ((i * 7 % 5) as f64 - 2.0);
    let (a, b) = rounds("same", 6, mode, |i| mode(i) * jitter(i), |_, _| {});
    let o = compare(&a, &b);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("Same") && !text(&o).contains("Slower"));
}

/// The gate's catch: collision-v3 twice as slow in every round fails, by name.
#[test]
fn paired_rounds_fail_on_a_consistent_slowdown() {
    let (a, b) = rounds(
        "slow",
        6,
        |_| 1.0,
        |i| 1.0 + 0.03 * (i % 2) as f64,
        |_, d| scale(d, "collision-v3", 2.0),
    );
    let o = compare(&a, &b);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    for line in t.lines().filter(|l| l.starts_with("| collision-")) {
        assert_eq!(
            line.contains("Slower"),
            line.starts_with("| collision-v3/"),
            "{line}"
        );
    }
}

/// A slowdown in only some rounds (one slow process on the new side) is not significant.
#[test]
fn paired_rounds_do_not_fail_on_one_slow_round() {
    let (a, b) = rounds(
        "one",
        6,
        |_| 1.0,
        |i| if i == 2 { 3.0 } else { 1.0 },
        |_, _| {},
    );
    let o = compare(&a, &b);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

/// A point whose correctness fails in any round of the new side fails the gate, however fast.
#[test]
fn paired_rounds_fail_on_a_change_of_correctness() {
    let (a, b) = rounds(
        "wrong",
        6,
        |_| 1.0,
        |_| 0.5,
        |i, d| {
            if i == 4 {
                for p in d["points"].as_array_mut().unwrap() {
                    if p["kernel"] == "collision-v2" {
                        p["correctness"]["ok"] = Value::from(false);
                    }
                }
            }
        },
    );
    let o = compare(&a, &b);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("Worse") && text(&o).contains("round 5"));
}

/// Too few rounds for the sign test, unequal sides and rounds from two machines are bad
/// input (exit 2), not a verdict.
#[test]
fn paired_rounds_refuse_what_cannot_give_a_verdict() {
    let (a, b) = rounds("few", 3, |_| 1.0, |_| 1.0, |_, _| {});
    let o = compare(&a, &b);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("at least 5"), "{}", text(&o));

    let (a, b) = rounds("uneven", 6, |_| 1.0, |_| 1.0, |_, _| {});
    let short: Vec<&str> = b.split(',').take(5).collect();
    let o = compare(&a, &short.join(","));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));

    let (a, b) = rounds(
        "hosts",
        6,
        |_| 1.0,
        |_| 1.0,
        |i, d| {
            if i == 1 {
                d["host"]["hostname"] = Value::from("other-machine");
            }
        },
    );
    let o = compare(&a, &b);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("different machines"), "{}", text(&o));
}

/// Writes `doc` as `name` in the test's folder and returns its path.
fn save(name: &str, doc: &Value) -> String {
    let p = dir().join(name);
    std::fs::write(&p, doc.to_string()).unwrap();
    p.to_str().unwrap().to_string()
}

/// The table row of point `id` in compare's output.
fn row<'t>(out: &'t str, id: &str) -> &'t str {
    let start = format!("| {id} |");
    out.lines()
        .find(|l| l.starts_with(&start))
        .unwrap_or_else(|| panic!("no row for {id}: {out}"))
}

/// Every point's status set to failed where `kernel` matches, as a sweep that lost it writes.
fn fail(doc: &mut Value, kernel: &str) {
    for p in doc["points"].as_array_mut().unwrap() {
        if p["kernel"] == kernel {
            p["status"] = Value::from("failed");
            p["reason"] = Value::from("injected by the test");
        }
    }
}

/// Regression test for "Slower +70.4% (noise ±7.0%)" and exit 1 between two sweeps of one
/// binary: one document a side measures no noise between processes, so collision-v3 twice as
/// slow is shown as an indicative ratio, not a verdict, and the command that gives one is named.
#[test]
fn one_document_a_side_shows_ratios_without_a_verdict() {
    let base = save("one-base.json", &template());
    let mut new = template();
    scale(&mut new, "collision-v3", 2.0);
    scale(&mut new, "collision-v1", 0.5);
    let new = save("one-new.json", &new);
    let o = compare(&base, &new);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(!t.contains("Slower") && !t.contains("Faster"), "{t}");
    for f in [
        "indicative",
        "atoms-bench ab BASE_BIN NEW_BIN",
        "noise between processes",
    ] {
        assert!(t.contains(f), "lacks {f:?}: {t}");
    }
    let v3 = row(&t, "collision-v3/gas:n=256,layout=random/wg=64/checked");
    assert!(v3.contains("| 2.000 | indicative |"), "{v3}");
}

/// A status or check that got worse fails with one document a side; one that got better is
/// listed as a change and does not fail.
#[test]
fn one_document_a_side_fails_on_a_worse_status_only() {
    let good = save("status-good.json", &template());
    let mut bad = template();
    fail(&mut bad, "collision-v2");
    let bad = save("status-bad.json", &bad);
    let o = compare(&good, &bad);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    let v2 = row(&t, "collision-v2/gas:n=256,layout=random/wg=64/checked");
    assert!(v2.contains("Worse") && v2.contains("ok -> failed"), "{v2}");
    assert!(!row(&t, "collision-v1/gas:n=256,layout=random/wg=64/checked").contains("Worse"));

    let mut wrong = template();
    wrong["points"][2]["correctness"]["ok"] = Value::from(false);
    let id = wrong["points"][2]["id"].as_str().unwrap().to_string();
    let wrong = save("check-bad.json", &wrong);
    let o = compare(&good, &wrong);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        row(&text(&o), &id).contains("check ok -> failed"),
        "{}",
        text(&o)
    );

    let o = compare(&bad, &good);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(
        row(&t, "collision-v2/gas:n=256,layout=random/wg=64/checked").contains("status changed")
    );
}

/// A point on one side only is listed as such, in either mode; one only in base (a kernel
/// dropped from the sweep) does not fail.
#[test]
fn points_on_one_side_only_are_listed_and_do_not_fail() {
    let drop = |doc: &mut Value, kernel: &str| {
        doc["points"]
            .as_array_mut()
            .unwrap()
            .retain(|p| p["kernel"] != kernel)
    };
    let (v1, v3) = (
        "collision-v1/gas:n=512,layout=random/wg=64/checked",
        "collision-v3/gas:n=512,layout=random/wg=64/checked",
    );
    let mut base = template();
    drop(&mut base, "collision-v3");
    let mut new = template();
    drop(&mut new, "collision-v1");
    let o = compare(&save("side-base.json", &base), &save("side-new.json", &new));
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(row(&t, v1).contains("only in base"), "{t}");
    assert!(row(&t, v3).contains("only in new"), "{t}");

    let (a, b) = rounds(
        "sides",
        5,
        |_| 1.0,
        |_| 1.0,
        |_, d| {
            drop(d, "collision-v1");
            scale(d, "collision-v3", 0.5);
        },
    );
    let o = compare(&a, &b);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(row(&t, v1).contains("only in base"), "{t}");
    assert!(row(&t, v3).contains("Faster"), "{t}");
    assert!(t.contains("point(s) only in base (not counted)"), "{t}");
}

/// A negative or non-finite duration in a document is refused with the point and the field.
#[test]
fn compare_refuses_a_document_with_a_negative_duration() {
    let mut doc = template();
    let id = doc["points"][1]["id"].as_str().unwrap().to_string();
    doc["points"][1]["timing"]["median_ns"] = Value::from(-5.0);
    let p = dir().join("negative.json");
    std::fs::write(&p, doc.to_string()).unwrap();
    let good = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/report/data/lavapipe-collision.json"
    );
    let o = compare(good, p.to_str().unwrap());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    for f in ["negative.json", &id, "median_ns = -5"] {
        assert!(text(&o).contains(f), "lacks {f:?}: {}", text(&o));
    }
}

/// Every committed sweep is read by the binary that wrote it, including a one-sample point,
/// whose `rel_noise` is NaN and therefore written as `null` (the H100 file has such points; the
/// binary could not read them back, so neither compare nor a resumed sweep could use the file).
#[test]
fn the_binary_reads_every_committed_sweep() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/report/data");
    let mut read = 0;
    for e in std::fs::read_dir(data).unwrap() {
        let p = e.unwrap().path();
        let v: Value = match p.extension().is_some_and(|x| x == "json") {
            true => serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap(),
            false => continue,
        };
        if !matches!(v.get("kind"), None | Some(Value::Null)) && v["kind"] != "sweep" {
            continue;
        }
        let doc = atoms_bench::bench::results::Document::load(&p).unwrap_or_else(|e| panic!("{e}"));
        assert!(!doc.points.is_empty(), "{}", p.display());
        read += 1;
    }
    assert!(read >= 7, "only {read} sweeps in {data}");
    let o = compare(
        &format!("{data}/h100-collision.json"),
        &format!("{data}/h100-collision.json"),
    );
    assert!(!text(&o).contains("not a results document"), "{}", text(&o));
}

/// The run documents of `report/data/runs/` are the `RunDocument` that `run --json` writes.
#[test]
fn every_committed_run_is_a_run_document() {
    let runs = concat!(env!("CARGO_MANIFEST_DIR"), "/report/data/runs");
    let mut read = 0;
    for e in std::fs::read_dir(runs).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let doc: atoms_bench::bench::results::RunDocument =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(doc.steps > 0 && doc.scene.n_atoms > 0, "{}", p.display());
        read += 1;
    }
    assert!(read >= 9, "only {read} runs in {runs}");
}
