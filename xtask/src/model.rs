//! The data regrouped for the report: devices (one per sweep file), families, variants and
//! rows (one per point, with the statistics the report uses), and the rankings built on them
//! (winner per atom count, ranges of N with the same winner, crossovers).

use std::cmp::Ordering;
use std::collections::BTreeMap;

use crate::data::{Ceiling, DataFile, KernelId, Point, SweepDoc};
use crate::repeats::Rounds;
use crate::stats::{self, natural_cmp, positive, slugify, MAD_TO_SIGMA};

/// One sweep file; the report treats each file as one device.
pub struct Device<'a> {
    pub file: &'a str,
    pub doc: &'a SweepDoc,
    /// The later rounds pooled into the file's points (none: one process).
    pub rounds: &'a Rounds,
    /// `adapter.name (adapter.backend)`.
    pub label: String,
    /// File-name-safe form of the label, unique among the devices.
    pub slug: String,
}

impl Device<'_> {
    /// The ceiling for a throughput unit (`pair-tests` → `pair_tests_per_s`), when the data has it.
    pub fn ceiling(&self, unit: &str) -> Option<&Ceiling> {
        self.doc
            .device_ceilings
            .get(&ceiling_key(unit))
            .filter(|c| c.value.is_finite() && c.value > 0.0)
    }
}

/// Whether a device label names a card the performance targets are held to: the H100 they
/// are set for, or the H200, the same chip (GH100: 132 SMs at the same clocks) with faster
/// memory (HBM3e), which the device machines lend in its place.
pub fn is_target_card(label: &str) -> bool {
    let l = label.to_ascii_lowercase();
    l.contains("h100") || l.contains("h200")
}

/// One adapter (name and backend), with every sweep file measured on it. Analyses that
/// compare kernels from different sweeps (the grid against all pairs) group files this way.
pub struct Machine {
    /// `adapter.name (adapter.backend)`, as `Device::label`.
    pub label: String,
    /// File-name-safe form of the label.
    pub slug: String,
    /// Indices into `Report::devices`, in file order.
    pub devices: Vec<usize>,
}

impl Machine {
    pub fn is_target_card(&self) -> bool {
        is_target_card(&self.label)
    }
}

/// The sweep files that `rows` come from, as text in file order: `` `a.json`, `b.json` ``.
pub fn files_of<'r, 'a: 'r>(
    devices: &[Device],
    rows: impl IntoIterator<Item = &'r Row<'a>>,
) -> String {
    let mut idx: Vec<usize> = rows.into_iter().map(|r| r.device).collect();
    idx.sort();
    idx.dedup();
    idx.iter()
        .map(|d| format!("`{}`", devices[*d].file))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A scene spec without its atom count: `gas:n=4096,layout=random` → `gas:layout=random`,
/// `lj-liquid:n=4000` → `lj-liquid`. Points of the same scene key differ only in N.
pub fn scene_key(scene: &str) -> String {
    let Some((kind, params)) = scene.split_once(':') else {
        return scene.to_string();
    };
    let rest: Vec<&str> = params
        .split(',')
        .filter(|p| !p.is_empty() && !p.starts_with("n="))
        .collect();
    if rest.is_empty() {
        kind.to_string()
    } else {
        format!("{kind}:{}", rest.join(","))
    }
}

pub fn ceiling_key(unit: &str) -> String {
    format!("{}_per_s", unit.replace('-', "_"))
}

/// Axis / prose name of a throughput unit: `pair-tests` → `pair tests / s`.
pub fn unit_per_s(unit: &str) -> String {
    format!("{} / s", unit.replace(['-', '_'], " "))
}

/// What a line in a figure stands for: one kernel with one set of launch settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variant {
    pub kernel: String,
    pub workgroup: u64,
    pub checks: String,
    /// The scene's kind (the part of the scene spec before `:`), e.g. `gas`.
    pub scene_kind: String,
}

impl Ord for Variant {
    fn cmp(&self, o: &Self) -> Ordering {
        natural_cmp(&self.kernel, &o.kernel)
            .then(self.workgroup.cmp(&o.workgroup))
            .then_with(|| self.checks.cmp(&o.checks))
            .then_with(|| self.scene_kind.cmp(&o.scene_kind))
    }
}
impl PartialOrd for Variant {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Variant {
    /// `collision-v3 wg=128 unchecked`, plus the scene kind when a family mixes scenes.
    pub fn label(&self, show_scene: bool) -> String {
        let mut s = format!("{} wg={}", self.kernel, self.workgroup);
        if !self.checks.is_empty() {
            s.push(' ');
            s.push_str(&self.checks);
        }
        if show_scene && !self.scene_kind.is_empty() {
            s.push_str(&format!(" [{}]", self.scene_kind));
        }
        s
    }
    /// The settings without the kernel: `wg=128 unchecked`.
    pub fn settings(&self) -> String {
        let mut s = format!("wg={}", self.workgroup);
        if !self.checks.is_empty() {
            s.push(' ');
            s.push_str(&self.checks);
        }
        s
    }
}

/// One measured point with the figures the report derives from it.
pub struct Row<'a> {
    pub point: &'a Point,
    /// Index of the device (sweep file) in `Report::devices`.
    pub device: usize,
    pub variant: Variant,
    pub n: u64,
    pub median_ns: Option<f64>,
    /// 1.4826·MAD of the samples, in ns.
    pub spread_ns: Option<f64>,
    pub min_ns: Option<f64>,
    /// Relative noise of the median, 1.4826·MAD / (median·√n).
    pub rel_noise: Option<f64>,
    pub n_samples: Option<u64>,
    pub per_s: Option<f64>,
    pub unit: Option<String>,
    /// Status `ok` with a positive median time.
    pub ok: bool,
    /// The median of each process, where rounds of the sweep were pooled (empty: one).
    pub process_medians: &'a [f64],
}

impl<'a> Row<'a> {
    /// Whether this row timed `kernel` alone (not with a response, not chosen by `auto`).
    pub fn is(&self, kernel: KernelId) -> bool {
        self.point.kernel == kernel.name()
    }

    /// The 95% confidence interval of the median, for a table cell (`stats::fmt_ci`); for
    /// pooled rounds, the range of the process medians instead, since samples of different
    /// processes are not draws of one distribution.
    pub fn ci_cell(&self) -> String {
        if let (Some(m), [_, _, ..]) = (self.median_ns, self.process_medians) {
            let lo = self
                .process_medians
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            let hi = self.process_medians.iter().copied().fold(0.0f64, f64::max);
            return format!(
                "{} processes: -{} / +{}",
                self.process_medians.len(),
                crate::stats::fmt_pct((m - lo).max(0.0) / m),
                crate::stats::fmt_pct((hi - m).max(0.0) / m)
            );
        }
        let samples = self.point.timing.as_ref().map(|t| t.samples_ns.as_slice());
        crate::stats::fmt_ci(samples.unwrap_or(&[]), self.median_ns)
    }

    fn new(point: &'a Point, device: usize, process_medians: Option<&'a Vec<f64>>) -> Self {
        let t = point.timing.as_ref();
        let samples: &[f64] = t.map(|t| t.samples_ns.as_slice()).unwrap_or(&[]);
        let median_ns = positive(t.map(|t| t.median_ns)).or_else(|| stats::median(samples));
        let mad = t
            .map(|t| t.mad_ns)
            .filter(|x| x.is_finite() && *x >= 0.0)
            .or_else(|| stats::mad(samples));
        let spread_ns = mad.map(|m| MAD_TO_SIGMA * m);
        let min_ns = positive(t.map(|t| t.min_ns)).or_else(|| {
            samples
                .iter()
                .copied()
                .filter(|x| *x > 0.0)
                .min_by(|a, b| a.total_cmp(b))
        });
        let n_samples = t.map(|t| t.n_samples as u64);
        let rel_noise = t
            .map(|t| t.rel_noise)
            .filter(|x| x.is_finite() && *x >= 0.0)
            .or_else(|| match (spread_ns, median_ns, n_samples) {
                (Some(s), Some(m), Some(n)) if n > 0 => Some(s / (m * (n as f64).sqrt())),
                _ => None,
            });
        let work = point.work.as_ref();
        let per_s = positive(work.map(|w| w.per_s)).or_else(|| {
            match (positive(work.map(|w| w.per_call)), median_ns) {
                (Some(c), Some(m)) => Some(c / (m * 1e-9)),
                _ => None,
            }
        });
        let unit = work.map(|w| w.unit.clone()).filter(|u| !u.is_empty());
        let scene_kind = point.scene.split(':').next().unwrap_or("").to_string();
        Row {
            point,
            device,
            variant: Variant {
                kernel: point.kernel.clone(),
                workgroup: u64::from(point.workgroup),
                checks: point.shader_checks.clone(),
                scene_kind,
            },
            n: point.n_atoms,
            ok: point.status.is_timed() && median_ns.is_some(),
            median_ns,
            spread_ns,
            min_ns,
            rel_noise,
            n_samples,
            per_s,
            unit,
            process_medians: process_medians.map_or(&[], |m| m.as_slice()),
        }
    }

    pub fn median(&self) -> f64 {
        self.median_ns.unwrap_or(f64::NAN)
    }
}

/// One family's rows on one device, sorted by variant, N, seed and id.
pub struct DeviceFamily<'a> {
    pub device: usize,
    pub rows: Vec<Row<'a>>,
}

impl DeviceFamily<'_> {
    pub fn ok_rows(&self) -> impl Iterator<Item = &Row<'_>> {
        self.rows.iter().filter(|r| r.ok)
    }
    /// Throughput units of the ok points, most frequent first (ties by name).
    pub fn units(&self) -> Vec<String> {
        let mut count: BTreeMap<String, usize> = BTreeMap::new();
        for r in self.ok_rows() {
            if let (Some(u), Some(_)) = (&r.unit, r.per_s) {
                *count.entry(u.clone()).or_default() += 1;
            }
        }
        let mut v: Vec<(String, usize)> = count.into_iter().collect();
        v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        v.into_iter().map(|(u, _)| u).collect()
    }
}

pub struct Family<'a> {
    pub name: String,
    /// Every variant of the family on any device, sorted (used for consistent colours).
    pub variants: Vec<Variant>,
    /// Whether the family mixes scene kinds (then labels name the scene).
    pub show_scene: bool,
    pub per_device: Vec<DeviceFamily<'a>>,
}

pub struct Report<'a> {
    pub files: &'a [DataFile],
    pub devices: Vec<Device<'a>>,
    /// Devices grouped by adapter, in order of first appearance.
    pub machines: Vec<Machine>,
    pub families: BTreeMap<String, Family<'a>>,
}

impl<'a> Report<'a> {
    /// The rows of one family on one machine (every file of that adapter), in file order.
    pub fn machine_rows<'r>(&'r self, family: &str, m: &Machine) -> Vec<&'r Row<'a>> {
        let Some(fam) = self.families.get(family) else {
            return Vec::new();
        };
        fam.per_device
            .iter()
            .filter(|df| m.devices.contains(&df.device))
            .flat_map(|df| df.rows.iter())
            .collect()
    }
}

/// The fastest ok row at each N (by median time; ties keep the first).
pub fn best_per_n<'r, 'a>(rows: impl IntoIterator<Item = &'r Row<'a>>) -> BTreeMap<u64, &'r Row<'a>>
where
    'a: 'r,
{
    let mut out: BTreeMap<u64, &Row> = BTreeMap::new();
    for r in rows.into_iter().filter(|r| r.ok) {
        match out.get(&r.n) {
            Some(old) if old.median() <= r.median() => {}
            _ => {
                out.insert(r.n, r);
            }
        }
    }
    out
}

/// The family of `--kernels auto` points, whatever kernel they ran: they are analysed with the
/// grid, not drawn with the explicit points of their kernel.
pub const AUTO_FAMILY: &str = "auto";

/// The family of a point: `auto` for `auto/...` points, else its `family` field.
fn family_of(p: &Point) -> String {
    if p.is_auto() {
        AUTO_FAMILY.into()
    } else {
        p.family.name().into()
    }
}

impl<'a> Report<'a> {
    pub fn build(files: &'a [DataFile]) -> Self {
        let mut devices: Vec<Device<'a>> = Vec::new();
        for f in files {
            let DataFile::Sweep { file, doc, rounds } = f else {
                continue;
            };
            let label = format!("{} ({})", doc.adapter.name, doc.adapter.backend);
            let mut slug = slugify(&label);
            if devices.iter().any(|d| d.slug == slug) {
                let stem = file.strip_suffix(".json").unwrap_or(file);
                slug = format!("{slug}-{}", slugify(stem));
            }
            let mut k = 2;
            let base = slug.clone();
            while devices.iter().any(|d| d.slug == slug) {
                slug = format!("{base}-{k}");
                k += 1;
            }
            devices.push(Device {
                file: file.as_str(),
                doc,
                rounds,
                label,
                slug,
            });
        }

        let mut families: BTreeMap<String, Family<'a>> = BTreeMap::new();
        for (di, d) in devices.iter().enumerate() {
            let mut by_family: BTreeMap<String, Vec<Row<'a>>> = BTreeMap::new();
            for p in &d.doc.points {
                by_family.entry(family_of(p)).or_default().push(Row::new(
                    p,
                    di,
                    d.rounds.medians.get(&p.id),
                ));
            }
            for (name, mut rows) in by_family {
                rows.sort_by(|a, b| {
                    a.variant
                        .cmp(&b.variant)
                        .then(a.n.cmp(&b.n))
                        .then(a.point.seed.cmp(&b.point.seed))
                        .then_with(|| a.point.id.cmp(&b.point.id))
                        .then_with(|| a.point.status.as_str().cmp(b.point.status.as_str()))
                });
                let fam = families.entry(name.clone()).or_insert_with(|| Family {
                    name,
                    variants: Vec::new(),
                    show_scene: false,
                    per_device: Vec::new(),
                });
                for r in &rows {
                    if !fam.variants.contains(&r.variant) {
                        fam.variants.push(r.variant.clone());
                    }
                }
                fam.per_device.push(DeviceFamily { device: di, rows });
            }
        }
        for fam in families.values_mut() {
            fam.variants.sort();
            let first = fam.variants.first().map(|v| v.scene_kind.clone());
            fam.show_scene = fam
                .variants
                .iter()
                .any(|v| Some(&v.scene_kind) != first.as_ref());
        }
        let mut machines: Vec<Machine> = Vec::new();
        for (i, d) in devices.iter().enumerate() {
            match machines.iter_mut().find(|m| m.label == d.label) {
                Some(m) => m.devices.push(i),
                None => {
                    let base = slugify(&d.label);
                    let mut slug = base.clone();
                    let mut k = 2;
                    while machines.iter().any(|m| m.slug == slug) {
                        slug = format!("{base}-{k}");
                        k += 1;
                    }
                    machines.push(Machine {
                        label: d.label.clone(),
                        slug,
                        devices: vec![i],
                    })
                }
            }
        }
        Report {
            files,
            devices,
            machines,
            families,
        }
    }
}

/// At one atom count: the best ok row of each key, fastest first.
pub struct Standing<'r, 'a, K> {
    pub n: u64,
    pub ranked: Vec<(K, &'r Row<'a>)>,
}

impl<'r, 'a, K: PartialEq> Standing<'r, 'a, K> {
    pub fn get(&self, key: &K) -> Option<&'r Row<'a>> {
        self.ranked.iter().find(|(k, _)| k == key).map(|(_, r)| *r)
    }
    /// Runner-up median over winner median, minus one.
    pub fn lead(&self) -> Option<f64> {
        match self.ranked.as_slice() {
            [(_, a), (_, b), ..] => Some(b.median() / a.median() - 1.0),
            _ => None,
        }
    }
}

/// For each atom count with ok rows, the fastest row of each key (by median time).
pub fn standings<'r, 'a, K: Ord + Clone>(
    rows: impl IntoIterator<Item = &'r Row<'a>>,
    key: impl Fn(&Row<'a>) -> K,
) -> Vec<Standing<'r, 'a, K>>
where
    'a: 'r,
{
    let mut best: BTreeMap<u64, BTreeMap<K, &'r Row<'a>>> = BTreeMap::new();
    for r in rows {
        if !r.ok {
            continue;
        }
        let slot = best.entry(r.n).or_default();
        let k = key(r);
        match slot.get(&k) {
            Some(old) if old.median() <= r.median() => {}
            _ => {
                slot.insert(k, r);
            }
        }
    }
    best.into_iter()
        .map(|(n, m)| {
            let mut ranked: Vec<(K, &Row)> = m.into_iter().collect();
            ranked.sort_by(|a, b| a.1.median().total_cmp(&b.1.median()).then(a.0.cmp(&b.0)));
            Standing { n, ranked }
        })
        .collect()
}

/// A contiguous run of atom counts with the same winner.
pub struct WinRange<K> {
    pub key: K,
    pub ns: Vec<u64>,
    /// Smallest and largest lead over the runner-up in the run, when there was one.
    pub lead: Option<(f64, f64)>,
}

pub fn win_ranges<K: Clone + PartialEq>(st: &[Standing<'_, '_, K>]) -> Vec<WinRange<K>> {
    let mut out: Vec<WinRange<K>> = Vec::new();
    for s in st {
        let Some((k, _)) = s.ranked.first() else {
            continue;
        };
        let lead = s.lead();
        match out.last_mut() {
            Some(last) if &last.key == k => {
                last.ns.push(s.n);
                if let Some(l) = lead {
                    last.lead = Some(match last.lead {
                        Some((a, b)) => (a.min(l), b.max(l)),
                        None => (l, l),
                    });
                }
            }
            _ => out.push(WinRange {
                key: k.clone(),
                ns: vec![s.n],
                lead: lead.map(|l| (l, l)),
            }),
        }
    }
    out
}

/// Where the winner changes between two measured atom counts.
pub struct Crossover<K> {
    pub from: K,
    pub to: K,
    pub n_before: u64,
    pub n_after: u64,
    /// Where the two curves cross, interpolating log time linearly in log N.
    pub estimate: Option<f64>,
}

pub fn crossovers<K: Clone + PartialEq>(st: &[Standing<'_, '_, K>]) -> Vec<Crossover<K>> {
    let mut out = Vec::new();
    for w in st.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (Some((ka, _)), Some((kb, _))) = (a.ranked.first(), b.ranked.first()) else {
            continue;
        };
        if ka == kb {
            continue;
        }
        let estimate = match (a.get(ka), a.get(kb), b.get(ka), b.get(kb)) {
            (Some(a_old), Some(a_new), Some(b_old), Some(b_new)) => {
                let da = a_old.median().ln() - a_new.median().ln();
                let db = b_old.median().ln() - b_new.median().ln();
                let (la, lb) = ((a.n as f64).ln(), (b.n as f64).ln());
                if da < 0.0 && db > 0.0 {
                    Some((la + (lb - la) * (-da) / (db - da)).exp())
                } else {
                    None
                }
            }
            _ => None,
        };
        out.push(Crossover {
            from: ka.clone(),
            to: kb.clone(),
            n_before: a.n,
            n_after: b.n,
            estimate,
        });
    }
    out
}
