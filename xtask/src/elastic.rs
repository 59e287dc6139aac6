//! The cost of the collision responses (issue 4): detection timed together with freeze,
//! elastic-rotation or elastic-projection (`collision-vK+RESPONSE`, family
//! `collision-response`), against the same detection kernel alone at the same N and settings,
//! per machine. Detection alone comes from the same sweep file where it has one, else from
//! another file of the same adapter.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::collision::{compare, Verdict};
use crate::data::{FamilyId, KernelId};
use crate::model::{scene_key, Family, Report, Row};
use crate::stats::{cell, fmt_n, fmt_ratio, fmt_time_ns, natural_cmp};

mod split;

pub const FAMILY: &str = FamilyId::CollisionResponse.name();
const DETECTION_FAMILY: &str = FamilyId::Collision.name();
const FREEZE: &str = KernelId::Freeze.name();

/// `collision-v3+elastic-rotation` → (`collision-v3`, `elastic-rotation`).
pub fn split_kernel(kernel: &str) -> Option<(&str, &str)> {
    kernel
        .split_once('+')
        .filter(|(d, r)| !d.is_empty() && !r.is_empty())
}

fn response_order(r: &str) -> (usize, String) {
    let known = [
        FREEZE,
        KernelId::ElasticRotation.name(),
        KernelId::ElasticProjection.name(),
    ];
    (
        known.iter().position(|k| *k == r).unwrap_or(known.len()),
        r.to_string(),
    )
}

/// Rows of a family on one machine, with the index of the device (file) each comes from.
fn rows_with_device<'r, 'a>(
    report: &'r Report<'a>,
    family: &str,
    devices: &[usize],
) -> Vec<(usize, &'r Row<'a>)> {
    let Some(fam) = report.families.get(family) else {
        return Vec::new();
    };
    fam.per_device
        .iter()
        .filter(|df| devices.contains(&df.device))
        .flat_map(|df| df.rows.iter().map(move |r| (df.device, r)))
        .filter(|(_, r)| r.ok)
        .collect()
}

/// A (detection kernel, settings, scene key, N) cell of the table.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Key {
    detection: String,
    workgroup: u64,
    checks: String,
    scene: String,
    n: u64,
}

/// (order, response name) → the fastest (device, row) of that response.
type Responses<'r, 'a> = BTreeMap<(usize, String), (usize, &'r Row<'a>)>;

fn fastest<'r, 'a>(rows: impl Iterator<Item = (usize, &'r Row<'a>)>) -> Option<(usize, &'r Row<'a>)>
where
    'a: 'r,
{
    rows.fold(None, |b: Option<(usize, &Row)>, x| match b {
        Some(b) if b.1.median() <= x.1.median() => Some(b),
        _ => Some(x),
    })
}

/// `148 ms (1.15×)`, with `≈` when the ratio to detection alone is within the noise.
fn ratio_cell(r: &Row, alone: Option<&Row>) -> String {
    match alone {
        Some(a) => {
            let c = compare(r.n, r, a);
            let approx = if c.verdict == Verdict::Same {
                "≈"
            } else {
                ""
            };
            format!(
                "{} ({approx}{}×)",
                fmt_time_ns(r.median()),
                fmt_ratio(c.ratio)
            )
        }
        None => fmt_time_ns(r.median()),
    }
}

fn range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if fmt_ratio(lo) == fmt_ratio(hi) {
        format!("{}×", fmt_ratio(lo))
    } else {
        format!("{}–{}×", fmt_ratio(lo), fmt_ratio(hi))
    }
}

/// The response columns of one machine's table: every response, in order, and the elastic
/// ones (compared with freeze when freeze was measured).
struct Columns {
    responses: Vec<(usize, String)>,
    elastic: Vec<(usize, String)>,
    has_freeze: bool,
}

/// What one machine's rows add up to, for the summary under its table.
#[derive(Default)]
struct Tallies {
    /// Response → each combined median over detection alone.
    to_alone: BTreeMap<String, Vec<f64>>,
    /// Response → (points within the noise of detection alone, points compared).
    same_alone: BTreeMap<String, (usize, usize)>,
    /// Elastic response → each median over freeze's.
    to_freeze: BTreeMap<String, Vec<f64>>,
    /// Rows without a detection-alone point.
    missing_alone: usize,
}

pub fn write_section(s: &mut String, report: &Report, _fam: &Family) {
    s.push_str("### Elastic against freeze\n\n");
    s.push_str(
        "Each detection kernel timed together with a response, against the same detection \
         kernel alone (same device, N, workgroup and shader mode; from the same sweep file \
         where it has one). A ratio is the combined median over detection alone; `≈` marks a \
         ratio within the noise of 1 (the test of the v2 question). The last columns compare \
         each elastic response with freeze directly.\n\n",
    );
    let mut any = false;
    for m in &report.machines {
        let resp = rows_with_device(report, FAMILY, &m.devices);
        if resp.is_empty() {
            continue;
        }
        any = true;
        let det = rows_with_device(report, DETECTION_FAMILY, &m.devices);
        let _ = writeln!(
            s,
            "#### {} ({})\n",
            m.label,
            crate::model::files_of(&report.devices, resp.iter().map(|(_, r)| *r))
        );
        write_machine(s, &resp, &det);
    }
    if !any {
        s.push_str("No `collision-response` point has status `ok` yet.\n\n");
    }
    split::write(s, report);
}

/// The fastest (device, row) of each response in each (detection, settings, scene, N) cell.
fn response_cells<'r, 'a>(resp: &[(usize, &'r Row<'a>)]) -> BTreeMap<Key, Responses<'r, 'a>> {
    let mut cells: BTreeMap<Key, Responses> = BTreeMap::new();
    for (d, r) in resp {
        let Some((dk, rk)) = split_kernel(&r.point.kernel) else {
            continue;
        };
        let key = Key {
            detection: dk.to_string(),
            workgroup: r.variant.workgroup,
            checks: r.variant.checks.clone(),
            scene: scene_key(&r.point.scene),
            n: r.n,
        };
        let slot = cells.entry(key).or_default();
        let rkey = response_order(rk);
        match slot.get(&rkey) {
            Some(old) if old.1.median() <= r.median() => {}
            _ => {
                slot.insert(rkey, (*d, *r));
            }
        }
    }
    cells
}

/// The responses that occur in any cell, and which of them are elastic.
fn columns(cells: &BTreeMap<Key, Responses>) -> Columns {
    let mut responses: Vec<(usize, String)> =
        cells.values().flat_map(|v| v.keys().cloned()).collect();
    responses.sort();
    responses.dedup();
    let elastic = responses
        .iter()
        .filter(|r| r.1 != FREEZE)
        .cloned()
        .collect();
    let has_freeze = responses.iter().any(|r| r.1 == FREEZE);
    Columns {
        responses,
        elastic,
        has_freeze,
    }
}

/// One machine's table of responses against detection alone, and its summary.
fn write_machine(s: &mut String, resp: &[(usize, &Row)], det: &[(usize, &Row)]) {
    let cells = response_cells(resp);
    let cols = columns(&cells);
    let mut keys: Vec<&Key> = cells.keys().collect();
    keys.sort_by(|a, b| {
        natural_cmp(&a.detection, &b.detection)
            .then_with(|| a.scene.cmp(&b.scene))
            .then(a.workgroup.cmp(&b.workgroup))
            .then_with(|| a.checks.cmp(&b.checks))
            .then(a.n.cmp(&b.n))
    });
    write_header(s, &cols);
    let mut tallies = Tallies::default();
    for key in keys {
        let slot = &cells[key];
        let alone = detection_alone(det, key, slot);
        if alone.is_none() {
            tallies.missing_alone += 1;
        }
        write_row(s, key, slot, alone, &cols, &mut tallies);
    }
    s.push('\n');
    if tallies.missing_alone > 0 {
        let _ = writeln!(
            s,
            "{} row(s) have no detection-alone point at the same N and \
             settings on this device (sweep `--response none,…` to add them).\n",
            tallies.missing_alone
        );
    }
    write_summary(s, &cols, &tallies);
}

/// The table's header: detection, settings, N, alone, one column per response, then each
/// elastic response over freeze.
fn write_header(s: &mut String, cols: &Columns) {
    s.push_str("| detection | settings | N | alone |");
    for r in &cols.responses {
        let _ = write!(s, " +{} |", cell(&r.1));
    }
    if cols.has_freeze {
        for r in &cols.elastic {
            let _ = write!(s, " {} / freeze |", cell(&r.1));
        }
    }
    let n = 4
        + cols.responses.len()
        + if cols.has_freeze {
            cols.elastic.len()
        } else {
            0
        };
    let _ = writeln!(s, "\n|{}", " --- |".repeat(n));
}

/// Detection alone at a cell: same file as the responses first, else any file of the machine.
fn detection_alone<'r, 'a>(
    det: &[(usize, &'r Row<'a>)],
    key: &Key,
    slot: &Responses,
) -> Option<&'r Row<'a>> {
    let files: Vec<usize> = slot.values().map(|(d, _)| *d).collect();
    let matching = || {
        det.iter().filter(|(_, r)| {
            r.point.kernel == key.detection
                && r.n == key.n
                && r.variant.workgroup == key.workgroup
                && r.variant.checks == key.checks
                && scene_key(&r.point.scene) == key.scene
        })
    };
    fastest(matching().filter(|(d, _)| files.contains(d)).copied())
        .or_else(|| fastest(matching().copied()))
        .map(|(_, r)| r)
}

/// One row of the table, adding its ratios to the tallies.
fn write_row(
    s: &mut String,
    key: &Key,
    slot: &Responses,
    alone: Option<&Row>,
    cols: &Columns,
    tallies: &mut Tallies,
) {
    let mut settings = format!("wg={}", key.workgroup);
    if !key.checks.is_empty() {
        settings.push(' ');
        settings.push_str(&key.checks);
    }
    let _ = write!(
        s,
        "| {} | {} | {} | {} |",
        cell(&key.detection),
        cell(&settings),
        fmt_n(key.n),
        alone
            .map(|a| fmt_time_ns(a.median()))
            .unwrap_or_else(|| "—".into())
    );
    for r in &cols.responses {
        match slot.get(r) {
            Some((_, row)) => {
                let _ = write!(s, " {} |", ratio_cell(row, alone));
                if let Some(a) = alone {
                    tallies
                        .to_alone
                        .entry(r.1.clone())
                        .or_default()
                        .push(row.median() / a.median());
                    let e = tallies.same_alone.entry(r.1.clone()).or_default();
                    e.1 += 1;
                    if compare(row.n, row, a).verdict == Verdict::Same {
                        e.0 += 1;
                    }
                }
            }
            None => s.push_str(" — |"),
        }
    }
    if cols.has_freeze {
        let fr = slot.iter().find(|(k, _)| k.1 == FREEZE).map(|(_, v)| v.1);
        for r in &cols.elastic {
            match (slot.get(r), fr) {
                (Some((_, e)), Some(f)) => {
                    let q = e.median() / f.median();
                    tallies.to_freeze.entry(r.1.clone()).or_default().push(q);
                    let _ = write!(s, " {} |", fmt_ratio(q));
                }
                _ => s.push_str(" — |"),
            }
        }
    }
    s.push('\n');
}

/// The summary under a machine's table: each response's range over detection alone, then each
/// elastic response's range over freeze.
fn write_summary(s: &mut String, cols: &Columns, tallies: &Tallies) {
    let mut parts = Vec::new();
    for r in &cols.responses {
        if let Some(v) = tallies.to_alone.get(&r.1) {
            let (same, all) = tallies.same_alone.get(&r.1).copied().unwrap_or((0, 0));
            parts.push(format!(
                "detection + {} takes {} the time of detection alone (within the noise of \
                 detection alone at {same} of {all} points)",
                r.1,
                range(v)
            ));
        }
    }
    if parts.is_empty() {
        return;
    }
    let _ = write!(s, "**Summary.** On this device, {}.", parts.join("; "));
    let fparts: Vec<String> = cols
        .elastic
        .iter()
        .filter_map(|r| {
            tallies
                .to_freeze
                .get(&r.1)
                .map(|v| format!("{} {}", r.1, range(v)))
        })
        .collect();
    if !fparts.is_empty() {
        let _ = write!(
            s,
            " Against detection + freeze: {} (time of the elastic step over the frozen \
             one, at the same detection kernel, N and settings).",
            fparts.join(", ")
        );
    }
    s.push_str("\n\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_names_split() {
        assert_eq!(
            split_kernel("collision-v3+elastic-rotation"),
            Some(("collision-v3", "elastic-rotation"))
        );
        assert_eq!(split_kernel("collision-v3"), None);
        assert!(response_order("freeze") < response_order("elastic-projection"));
    }
}
