//! The report as a whole: which figures to draw, generating every output file in memory, and
//! writing or checking them against `report/`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::data;
use crate::figures::{self, FigureIndex, Plot};
use crate::model::Report;
use crate::stats::slugify;
use crate::study;
use crate::text;

/// `root`, or `root-2`, `root-3`, ... — the first stem not used yet (then marked used).
fn unique(used: &mut BTreeSet<String>, root: &str) -> String {
    let mut stem = root.to_string();
    let mut k = 2;
    while used.contains(&stem) {
        stem = format!("{root}-{k}");
        k += 1;
    }
    used.insert(stem.clone());
    stem
}

/// Decides every figure and builds its plot description.
fn plan(report: &Report) -> (FigureIndex, Vec<(String, Plot)>) {
    let mut index = FigureIndex::default();
    let mut plots = Vec::new();
    for fam in report
        .families
        .values()
        .filter(|f| f.name != crate::calibration::FAMILY && f.name != crate::model::AUTO_FAMILY)
    {
        let fslug = slugify(&fam.name);
        let mut family_units: BTreeSet<String> = BTreeSet::new();
        for df in &fam.per_device {
            let dev = &report.devices[df.device];
            if let Some(p) = figures::time_plot(fam, dev, df) {
                let stem = format!("{fslug}-time-{}", dev.slug);
                index
                    .time
                    .insert((fam.name.clone(), df.device), stem.clone());
                plots.push((stem, p));
            }
            let units = df.units();
            for unit in &units {
                family_units.insert(unit.clone());
                if let Some(p) = figures::throughput_plot(fam, dev, df, unit) {
                    let stem = if units.len() == 1 {
                        format!("{fslug}-throughput-{}", dev.slug)
                    } else {
                        format!("{fslug}-throughput-{}-{}", slugify(unit), dev.slug)
                    };
                    index
                        .throughput
                        .insert((fam.name.clone(), df.device, unit.clone()), stem.clone());
                    plots.push((stem, p));
                }
            }
        }
        for unit in &family_units {
            if let Some(p) = figures::devices_plot(fam, &report.devices, unit) {
                let stem = if family_units.len() == 1 {
                    format!("{fslug}-devices")
                } else {
                    format!("{fslug}-devices-{}", slugify(unit))
                };
                index
                    .devices
                    .insert((fam.name.clone(), unit.clone()), stem.clone());
                plots.push((stem, p));
            }
        }
    }
    let mut used: BTreeSet<String> = plots.iter().map(|(stem, _)| stem.clone()).collect();
    // The analyses' own figures.
    for (key, root, p) in crate::lj::plots(report) {
        let stem = unique(&mut used, &root);
        index.lj_accuracy.insert(key, stem.clone());
        plots.push((stem, p));
    }
    for d in crate::precision::diagrams(report) {
        let stem = unique(&mut used, &d.key);
        index.precision.insert(d.key.clone(), stem.clone());
        plots.push((stem, crate::precision::plot(&d)));
    }
    for (machine, root, p) in crate::roofline::plots(report) {
        let stem = unique(&mut used, &root);
        index.roofline.insert(machine, stem.clone());
        plots.push((stem, p));
    }
    let gp = crate::grid::plots(report);
    for (key, root, p) in gp.steps {
        let stem = unique(&mut used, &root);
        index.grid_steps.insert(key, stem.clone());
        plots.push((stem, p));
    }
    for (key, root, p) in gp.phases {
        let stem = unique(&mut used, &root);
        index.grid_phases.insert(key, stem.clone());
        plots.push((stem, p));
    }
    // Studies: one figure per y label of each study file, named after the file.
    for sf in study::study_files(report.files) {
        let base = slugify(sf.file.strip_suffix(".json").unwrap_or(sf.file));
        let base = if base.starts_with("study") {
            base
        } else {
            format!("study-{base}")
        };
        let groups = study::groups(sf.doc);
        let mut entries = Vec::new();
        for (y_label, group) in &groups {
            let Some(p) = study::plot(&sf, y_label, group) else {
                continue;
            };
            let root = if groups.len() == 1 {
                base.clone()
            } else {
                slugify(&format!("{base}-{y_label}"))
            };
            let stem = unique(&mut used, &root);
            entries.push((stem.clone(), y_label.clone()));
            plots.push((stem, p));
        }
        index.studies.insert(sf.file.to_string(), entries);
    }
    (index, plots)
}

/// Generates the whole report from the `*.json` files of `data_dir` (and its `runs/`) and the
/// frames in `out_dir/frames/`: `README.md` and `figures/*.svg` + `figures/*.png`, as (path
/// under `out_dir`, contents), sorted by path.
pub fn generate(data_dir: &Path, out_dir: &Path) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    generate_with(data_dir, &[], out_dir)
}

/// [`generate`] with the documents of further device folders (`atoms-bench suite --out DIR`)
/// read beside the data directory's, each as it lays out its own (a document named as one
/// already read is an error: two devices must not share a file prefix).
pub fn generate_with(
    data_dir: &Path,
    series: &[PathBuf],
    out_dir: &Path,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let mut files = data::load_dir(data_dir)?;
    for dir in series {
        for f in data::load_dir(dir)? {
            if files.iter().any(|g| g.name() == f.name()) {
                anyhow::bail!(
                    "{}: {} is also in {} (each device's documents need their own prefix)",
                    dir.display(),
                    f.name(),
                    data_dir.display()
                );
            }
            files.push(f);
        }
    }
    let frames = crate::frames::scan(&out_dir.join(crate::frames::DIR))?;
    let report = Report::build(&files);
    let (index, plots) = plan(&report);
    let mut out = Vec::new();
    for (stem, plot) in &plots {
        let fig = figures::render(stem, plot).with_context(|| format!("figure {stem}"))?;
        out.push((out_dir.join(format!("figures/{stem}.svg")), fig.svg));
        out.push((out_dir.join(format!("figures/{stem}.png")), fig.png));
    }
    let profiles = crate::profiles::page(data_dir)?;
    let extra: Vec<(&str, &str)> = profiles
        .iter()
        .map(|_| (crate::profiles::PAGE, "Counters behind the misses"))
        .collect();
    for page in text::pages(&report, &index, &frames, &extra) {
        out.push((out_dir.join(&page.file), page.text.into_bytes()));
    }
    if let Some(page) = profiles {
        out.push((out_dir.join(crate::profiles::PAGE), page.into_bytes()));
    }
    if let Some(page) = crate::reliability::page(data_dir)? {
        out.push((out_dir.join(crate::reliability::PAGE), page.into_bytes()));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Files the report owns but would not produce now: figures under `out_dir/figures` and
/// Markdown pages directly in `out_dir` (a page of a family that is gone, say).
fn stale_files(out_dir: &Path, produced: &BTreeSet<PathBuf>) -> Result<Vec<PathBuf>> {
    let mut stale = Vec::new();
    for (dir, exts) in [
        (out_dir.join("figures"), &["svg", "png"][..]),
        (out_dir.to_path_buf(), &["md"][..]),
    ] {
        if !dir.is_dir() {
            continue;
        }
        for entry in
            std::fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))?
        {
            let path = entry
                .with_context(|| format!("reading {}", dir.display()))?
                .path();
            let owned = path
                .extension()
                .is_some_and(|e| exts.iter().any(|x| e == *x));
            if path.is_file() && owned && !produced.contains(&path) {
                stale.push(path);
            }
        }
    }
    stale.sort();
    Ok(stale)
}

/// `path` as it reads from the directory above `out_dir` (`report/README.md`).
fn show(path: &Path, out_dir: &Path) -> String {
    out_dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .and_then(|p| path.strip_prefix(p).ok())
        .unwrap_or(path)
        .display()
        .to_string()
}

/// Compares what the data would produce with `out_dir`; returns one line per problem.
pub fn check(data_dir: &Path, series: &[PathBuf], out_dir: &Path) -> Result<Vec<String>> {
    let files = generate_with(data_dir, series, out_dir)?;
    let mut problems = Vec::new();
    let produced: BTreeSet<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    for (path, bytes) in &files {
        match std::fs::read(path) {
            Ok(old) if &old == bytes => {}
            Ok(_) => problems.push(format!("differs: {}", show(path, out_dir))),
            Err(_) => problems.push(format!("missing: {}", show(path, out_dir))),
        }
    }
    for path in stale_files(out_dir, &produced)? {
        problems.push(format!(
            "not produced by the data (stale): {}",
            show(&path, out_dir)
        ));
    }
    Ok(problems)
}

/// Writes the report into `out_dir`, leaving unchanged files untouched and removing figures and
/// pages that the data no longer produces. Returns the number of files written and removed.
pub fn write(data_dir: &Path, series: &[PathBuf], out_dir: &Path) -> Result<(usize, usize)> {
    let files = generate_with(data_dir, series, out_dir)?;
    let produced: BTreeSet<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    let mut written = 0;
    for (path, bytes) in &files {
        if std::fs::read(path).ok().as_deref() == Some(bytes.as_slice()) {
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))?;
        written += 1;
    }
    let stale = stale_files(out_dir, &produced)?;
    for path in &stale {
        std::fs::remove_file(path).with_context(|| format!("removing {}", path.display()))?;
    }
    Ok((written, stale.len()))
}
