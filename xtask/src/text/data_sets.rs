//! The summary's data sets: every document with its device, commit and settings, and which come from another code version.

use super::*;
use crate::data::{commit_cell, host_words, short_commit};

pub(super) fn data_sets(s: &mut String, report: &Report) {
    s.push_str("## Data sets\n\n");
    if report.files.is_empty() {
        s.push_str(
            "There is no data yet: `report/data/` holds no `*.json` file. Run a sweep, for \
             example `atoms-bench sweep --kernels collision-v1,v2,v3 --out \
             report/data/<device>.json`, then `cargo xtask report`.\n\n",
        );
        return;
    }
    if !report.devices.is_empty() {
        sweep_table(s, &report.devices);
        sweep_settings(s, &report.devices);
    }
    other_files(s, report.files);
    if report.devices.is_empty() {
        s.push_str("No sweep data to draw yet.\n\n");
    }
    code_versions(s, report.files);
}

/// The table of sweep files: device, driver, versions, when, how many points ran and how
/// they were timed.
fn sweep_table(s: &mut String, devices: &[Device]) {
    s.push_str(
        "Each sweep file, with the later rounds of the same sweep pooled into it (`repeats/`), \
         is one device in the family sections; the analyses after them \
         (targets, elastic against freeze, Lennard-Jones, grid) group the files of one adapter \
         (name and backend).\n\n\
         | file | device | type | driver | wgpu | git commit | started (UTC) | points ok / all | timing |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for d in devices {
        let doc = d.doc;
        let driver = [
            doc.adapter.driver.as_str(),
            doc.adapter.driver_info.as_str(),
        ]
        .into_iter()
        .filter(|x| !x.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
        let commit = commit_cell(&doc.tool);
        let ok = doc.points.iter().filter(|p| p.status.is_timed()).count();
        let mut methods: Vec<&str> = doc
            .points
            .iter()
            .filter_map(|p| Some(p.timing.as_ref()?.method.as_str()))
            .collect();
        methods.sort();
        methods.dedup();
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} / {} | {} |",
            cell(d.file),
            cell(&d.label),
            cell(&doc.adapter.device_type),
            cell(if driver.is_empty() { "—" } else { &driver }),
            cell(&doc.wgpu_version),
            commit,
            cell(&doc.created_utc),
            ok,
            doc.points.len(),
            cell(&if methods.is_empty() {
                "—".to_string()
            } else {
                methods.join(", ")
            }),
        );
    }
    s.push('\n');
}

/// One line per sweep file: its command line, timing settings, host and last update.
fn sweep_settings(s: &mut String, devices: &[Device]) {
    for d in devices {
        let doc = d.doc;
        let _ = write!(s, "- `{}`", d.file);
        if !doc.command_line.is_empty() {
            let _ = write!(s, ": `{}`", doc.command_line.join(" ").replace('`', "'"));
        }
        let st = &doc.settings.timing;
        let parts = [
            format!("warm-up {} calls", st.warmup),
            format!("{}–{} samples", st.min_samples, st.max_samples),
            format!(
                "target noise of the median {}",
                fmt_pct(st.target_rel_noise)
            ),
            format!("budget {} s per point", fmt_sig(st.budget_s, 3)),
            format!("correctness check cap {} atoms", doc.settings.check_cap),
        ];
        let _ = write!(s, "; settings: {}", parts.join(", "));
        let h = &doc.host;
        let host = host_words(h);
        if !host.is_empty() {
            let _ = write!(
                s,
                "; host {} ({} CPU threads)",
                host.join(" "),
                h.cpu_threads
            );
        }
        let _ = write!(s, "; last updated {}", doc.updated_utc);
        if !d.rounds.files.is_empty() {
            let names: Vec<String> = d
                .rounds
                .files
                .iter()
                .map(|(f, _)| format!("`{f}`"))
                .collect();
            let _ = write!(s, "; pooled with its later rounds {}", names.join(", "));
            if let Some(drift) = crate::repeats::drift_sentence(d.rounds) {
                let _ = write!(s, ": {drift}");
            }
        }
        s.push_str(".\n");
    }
    s.push('\n');
}

/// The run documents, and the files of a kind this report does not draw yet.
fn other_files(s: &mut String, files: &[DataFile]) {
    let others: Vec<(&str, &str)> = files
        .iter()
        .filter_map(|f| match f {
            DataFile::Other { kind, .. } if kind == "reliability" => None,
            DataFile::Other { file, kind } => Some((file.as_str(), kind.as_str())),
            DataFile::Sweep { .. }
            | DataFile::Study { .. }
            | DataFile::Run { .. }
            | DataFile::Scene { .. }
            | DataFile::Peer { .. } => None,
        })
        .collect();
    let runs: Vec<&str> = files
        .iter()
        .filter_map(|f| match f {
            DataFile::Run { file, .. } => Some(file.as_str()),
            _ => None,
        })
        .collect();
    if !runs.is_empty() {
        let _ = writeln!(
            s,
            "Run documents (`atoms-bench run --json`, whole simulation steps; listed with the \
             grid): {}.\n",
            runs.iter()
                .map(|f| format!("`{f}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let peers: Vec<String> = files
        .iter()
        .filter_map(|f| match f {
            DataFile::Peer { file, doc } => Some(format!("`{file}` ({})", cell(&doc.device))),
            _ => None,
        })
        .collect();
    if !peers.is_empty() {
        let _ = writeln!(
            s,
            "Peer documents (programs outside atoms-bench, from the scripts of `report/peers/`; \
             set against the atoms-bench documents of their device call on the Lennard-Jones page): {}.\n",
            peers.join(", ")
        );
    }
    if !others.is_empty() {
        s.push_str("Not yet drawn (data of a kind this report does not draw yet):\n\n");
        for (f, k) in others {
            let _ = writeln!(s, "- `{}` (kind `{}`)", f, k);
        }
        s.push('\n');
    }
}

/// The commit (12 hex digits, "(dirty)" for a modified tree) that each sweep, study and run
/// document was measured at.
pub(super) fn versions(files: &[DataFile]) -> Vec<(&str, String)> {
    let rounds = files.iter().flat_map(|f| match f {
        DataFile::Sweep { rounds, .. } => rounds.files.iter().map(|(f, t)| (f, t)).collect(),
        _ => Vec::new(),
    });
    files
        .iter()
        .filter_map(|f| match f {
            DataFile::Sweep { file, doc, .. } | DataFile::Scene { file, doc } => {
                Some((file, &doc.tool))
            }
            DataFile::Study { file, doc } => Some((file, &doc.tool)),
            DataFile::Run { file, doc } => Some((file, &doc.tool)),
            DataFile::Peer { .. } | DataFile::Other { .. } => None,
        })
        .chain(rounds)
        .map(|(file, tool)| {
            let commit = match &tool.git_commit {
                Some(c) => short_commit(c),
                None => "unknown".into(),
            };
            let dirty = if tool.git_dirty == Some(true) {
                " (dirty)"
            } else {
                ""
            };
            (file.as_str(), format!("{commit}{dirty}"))
        })
        .collect()
}

/// Flags documents measured at another code version than most of the data, or from a
/// modified tree: their numbers may not be comparable with the rest.
pub(super) fn code_versions(s: &mut String, files: &[DataFile]) {
    let v = versions(files);
    let mut count: std::collections::BTreeMap<&str, usize> = Default::default();
    for (_, c) in &v {
        *count.entry(c.as_str()).or_default() += 1;
    }
    let Some((main, n)) = count
        .iter()
        .filter(|(c, _)| !c.ends_with("(dirty)") && **c != "unknown")
        .max_by_key(|(c, n)| (**n, std::cmp::Reverse(**c)))
        .map(|(c, n)| (c.to_string(), *n))
    else {
        if !v.is_empty() {
            s.push_str("**Code versions:** no document records a clean commit.\n\n");
        }
        return;
    };
    let others: Vec<String> = v
        .iter()
        .filter(|(_, c)| *c != main)
        .map(|(f, c)| format!("`{f}` ({c})"))
        .collect();
    if others.is_empty() {
        let _ = writeln!(
            s,
            "**Code versions:** all {} documents come from commit `{main}`.\n",
            v.len()
        );
    } else {
        let _ = writeln!(
            s,
            "**Mixed code versions:** {n} of {} documents come from commit `{main}`; these come \
             from another commit or a modified tree, so compare their numbers with care: {}.\n",
            v.len(),
            others.join(", ")
        );
    }
}
