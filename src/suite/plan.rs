//! What a suite measures on one adapter: the items of the report's families, most important
//! first, sized by the adapter's class (a CPU adapter gets the lavapipe sizes, a GPU the
//! H100's) and fitted to a time budget.
//!
//! Every item is one process of the binary (`sweep`, `run` or `study`), so that the repeats of
//! a measurement are repeats between processes, which is the noise a verdict must beat.

use serde::{Deserialize, Serialize};

/// The two size profiles: what a CPU adapter runs in minutes, and what a GPU needs for its
/// curves to leave the launch-bound end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Profile {
    Cpu,
    Gpu,
}

impl Profile {
    /// The profile of an adapter, from its recorded device type (`Cpu`, `DiscreteGpu`, ...).
    pub fn for_device_type(device_type: &str) -> Self {
        if device_type == "Cpu" {
            Profile::Cpu
        } else {
            Profile::Gpu
        }
    }
}

/// One process of a suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// Unique within the suite: the output's path without `.json`.
    pub name: String,
    /// The report family it serves (`runs`, `collision`, `lj`, ...).
    pub group: String,
    /// The subcommand and its arguments, without `--adapter` and the output flag.
    pub args: Vec<String>,
    /// Its document, relative to the suite's folder.
    pub out: String,
    /// The output flag (`--out` or `--json`).
    pub out_flag: String,
    /// Estimated seconds at the full per-point budget, start-up included.
    pub est_s: f64,
    /// Seconds of the estimate that do not scale with the per-point budget (start-up,
    /// compilation, warm-up, untimed checks); runs and studies are all fixed.
    pub fixed_s: f64,
    /// The per-point budget of a sweep at full size (`--budget-s`), None for runs and studies.
    pub budget_s: Option<f64>,
}

impl Item {
    /// The estimate at `scale` times the full per-point budget.
    pub fn est_at(&self, scale: f64) -> f64 {
        self.fixed_s + (self.est_s - self.fixed_s) * scale
    }

    /// The arguments of the process at `scale`, with the adapter and the output named.
    pub fn command(&self, scale: f64, adapter: usize, dir: &std::path::Path) -> Vec<String> {
        let mut a = self.args.clone();
        if let Some(b) = self.budget_s {
            a.push("--budget-s".into());
            a.push(format!("{:.3}", (b * scale).max(MIN_POINT_BUDGET_S.min(b))));
        }
        a.extend(["--adapter".into(), adapter.to_string()]);
        a.push(self.out_flag.clone());
        a.push(dir.join(&self.out).to_string_lossy().into_owned());
        a
    }
}

/// The least per-point budget a scaled sweep gets, in seconds: below it the sampling rules
/// (at least 10 samples, a noise target) cannot work, and items are dropped instead.
pub const MIN_POINT_BUDGET_S: f64 = 0.05;

/// Rounds of each family sweep, and processes of each whole-step run: a verdict needs at least
/// 5 samples a side *and* a difference beyond the noise between processes, which takes more
/// than one process to see.
pub const ROUNDS: u32 = 3;

fn strings(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

struct Builder {
    dev: String,
    items: Vec<Item>,
}

impl Builder {
    /// A family sweep in [`ROUNDS`] processes: round 1 is `DEV-NAME.json`, the others
    /// `repeats/DEV-NAME-rK.json`, the layout the report pools.
    fn sweep(&mut self, group: &str, name: &str, args: &[&str], budget_s: f64, est_s: f64) {
        for r in 1..=ROUNDS {
            let out = if r == 1 {
                format!("{}-{name}.json", self.dev)
            } else {
                format!("repeats/{}-{name}-r{r}.json", self.dev)
            };
            self.push(
                group,
                "sweep",
                args,
                out,
                "--out",
                Some(budget_s),
                est_s,
                3.0,
            );
        }
    }

    /// A whole-step run in [`ROUNDS`] processes: `runs/DEV-run-TAG-rK.json`.
    fn run(&mut self, group: &str, tag: &str, args: &[&str], est_s: f64) {
        for r in 1..=ROUNDS {
            let out = format!("runs/{}-run-{tag}-r{r}.json", self.dev);
            self.push(group, "run", args, out, "--json", None, est_s, est_s);
        }
    }

    fn study(&mut self, name: &str, est_s: f64) {
        let out = format!("study-{name}-{}.json", self.dev);
        self.push(
            "studies",
            "study",
            &[name],
            out,
            "--out",
            None,
            est_s,
            est_s,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        group: &str,
        command: &str,
        args: &[&str],
        out: String,
        out_flag: &str,
        budget_s: Option<f64>,
        est_s: f64,
        fixed_s: f64,
    ) {
        let mut a = vec![command.to_string()];
        a.extend(strings(args));
        self.items.push(Item {
            name: out.trim_end_matches(".json").to_string(),
            group: group.into(),
            args: a,
            out,
            out_flag: out_flag.into(),
            est_s,
            fixed_s: fixed_s.min(est_s),
            budget_s,
        });
    }
}

/// Every item of a suite on a device named `dev` (the prefix of its documents), most
/// important first: the whole-step runs of the LJ liquid and the assignment's detection sweep,
/// then the LJ kernels, the grid, per-atom kernels, the detection studies of tiles, checks and
/// responses, and the stability studies. The estimates come from the recipes' logs on lavapipe
/// (2 cores) and on the H100; a slower machine overruns them, and the suite then drops the
/// items at the end rather than exceed its budget.
pub fn items(profile: Profile, dev: &str) -> Vec<Item> {
    let mut b = Builder {
        dev: dev.to_string(),
        items: Vec::new(),
    };
    match profile {
        Profile::Gpu => gpu_items(&mut b),
        Profile::Cpu => cpu_items(&mut b),
    }
    b.items
}

/// The stability studies, as `atoms-bench study` names them.
const STUDIES: [&str; 6] = [
    "singularity",
    "tunnelling",
    "sticking",
    "clusters",
    "lj-stability",
    "lj-attraction",
];

fn gpu_items(b: &mut Builder) {
    // 1. The liquid's whole steps at the sizes, each kernel at its default build.
    for (n, tag, steps) in [
        ("4000", "liquid-4k", "2000"),
        ("32000", "liquid-32k", "2000"),
        ("262144", "liquid-256k", "1000"),
        ("1048576", "liquid-1m", "500"),
    ] {
        let scene = format!("lj-liquid:n={n}");
        for k in ["lj-cell", "lj-verlet"] {
            let args = [scene.as_str(), "--steps", steps, "--lj-kernel", k];
            b.run("runs", &format!("{tag}-{k}"), &args, 4.0);
        }
    }
    // 2. The assignment's detection sweep: v1 against v2 and v3 over N.
    b.sweep(
        "collision",
        "collision",
        &[
            "--kernels",
            "collision-v1,v2,v3",
            "--atoms",
            "2^10..2^20:2",
            "--workgroup",
            "64,256",
            "--max-call-s",
            "1.5",
        ],
        0.25,
        30.0,
    );
    // 3. Lennard-Jones all pairs, v1 against v2's atomics.
    b.sweep(
        "lj",
        "lj",
        &[
            "--kernels",
            "lj-v1,v1-x2,v2-native,v2-cas",
            "--scene",
            "gas",
            "--atoms",
            "2^16,2^18",
            "--workgroup",
            "128",
            "--max-call-s",
            "1.5",
        ],
        0.25,
        12.0,
    );
    // 4. Cell lists against all pairs, with auto's pick.
    b.sweep(
        "grid",
        "grid-liquid",
        &[
            "--kernels",
            "lj-v1-x2,lj-cell,auto",
            "--scene",
            "lj-liquid",
            "--atoms",
            "2^12,2^15,2^16,2^20",
            "--workgroup",
            "128",
            "--max-call-s",
            "1.5",
        ],
        0.25,
        15.0,
    );
    b.sweep(
        "grid",
        "grid-gas",
        &[
            "--kernels",
            "collision-v3,collision-grid,auto",
            "--atoms",
            "2^12,2^16,2^22",
            "--workgroup",
            "256",
            "--max-call-s",
            "1.5",
        ],
        0.25,
        15.0,
    );
    // 5. Per-atom kernels against the copy bandwidth.
    b.sweep(
        "per-atom",
        "per-atom",
        &[
            "--kernels",
            "update-position,update-position-atom,border,gravity,freeze,drift,lj-kick",
            "--atoms",
            "2^20,2^24",
            "--workgroup",
            "256",
            "--scene",
            "gas",
        ],
        0.2,
        12.0,
    );
    // 6. Detection: the responses' cost, the tiles, the ablation.
    b.sweep(
        "response",
        "response",
        &[
            "--kernels",
            "collision-v1,v2,v3",
            "--response",
            "none,freeze,elastic-rotation,elastic-projection",
            "--atoms",
            "2^16,2^18",
            "--workgroup",
            "256",
            "--max-call-s",
            "1.5",
        ],
        0.25,
        20.0,
    );
    b.sweep(
        "collision",
        "collision-ablation",
        &[
            "--kernels",
            "collision-v1,v1-reversed,v1-tiled,v3,v3-untiled",
            "--atoms",
            "2^14,2^18",
            "--workgroup",
            "256",
            "--max-call-s",
            "1.5",
        ],
        0.25,
        10.0,
    );
    // 7. The stability studies.
    for s in STUDIES {
        b.study(s, 10.0);
    }
}

fn cpu_items(b: &mut Builder) {
    // 1. The liquid's whole steps at a size lavapipe runs in seconds.
    for k in ["lj-cell", "lj-verlet"] {
        let args = ["lj-liquid:n=4000", "--steps", "100", "--lj-kernel", k];
        b.run("runs", &format!("liquid-4k-{k}"), &args, 6.0);
    }
    // 2. The assignment's detection sweep.
    b.sweep(
        "collision",
        "collision",
        &[
            "--kernels",
            "collision-v1,v2,v3",
            "--atoms",
            "2^8..2^12",
            "--workgroup",
            "64,256",
        ],
        0.5,
        40.0,
    );
    // 3. Lennard-Jones all pairs.
    b.sweep(
        "lj",
        "lj",
        &[
            "--kernels",
            "lj-v1,v1-x2,v2-native,v2-cas",
            "--scene",
            "gas",
            "--atoms",
            "2^8..2^12:2",
            "--workgroup",
            "64",
        ],
        0.5,
        25.0,
    );
    // 4. The grid against all pairs.
    b.sweep(
        "grid",
        "grid-liquid",
        &[
            "--kernels",
            "lj-v1-x2,lj-cell,auto",
            "--scene",
            "lj-liquid",
            "--atoms",
            "2^8..2^14:2",
            "--workgroup",
            "64",
            "--max-call-s",
            "3",
        ],
        0.4,
        45.0,
    );
    b.sweep(
        "grid",
        "grid-gas",
        &[
            "--kernels",
            "collision-v3,collision-grid,auto",
            "--atoms",
            "2^8..2^16:2",
            "--workgroup",
            "64",
            "--max-call-s",
            "3",
        ],
        0.5,
        50.0,
    );
    // 5. Per-atom kernels.
    b.sweep(
        "per-atom",
        "update-position",
        &[
            "--kernels",
            "update-position,update-position-atom",
            "--atoms",
            "64k,256k,1M",
            "--scene",
            "gas",
            "--workgroup",
            "64,256",
        ],
        1.0,
        20.0,
    );
    // 6. The responses.
    b.sweep(
        "response",
        "response",
        &[
            "--kernels",
            "collision-v1,v2,v3",
            "--response",
            "none,freeze,elastic-rotation,elastic-projection",
            "--atoms",
            "2^10,2^12",
            "--workgroup",
            "64",
        ],
        0.4,
        40.0,
    );
    // 7. The stability studies: 37 to 62 s each on lavapipe (2 cores, a 5-minute suite run
    // in this session, whose manifest was not kept), the last items and the first left out.
    for s in STUDIES {
        b.study(s, 60.0);
    }
}

/// How a budget is spent: the per-point budget scale of every sweep, and the items kept (a
/// prefix of the list, in its order of importance).
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub scale: f64,
    pub kept: usize,
    pub est_s: f64,
}

/// Fits `items` to `budget_s` seconds: every item at full size if they fit; else the sweeps'
/// per-point budgets scaled down together (to no less than [`MIN_POINT_BUDGET_S`]); and past
/// that, the least important items dropped from the end.
pub fn fit(items: &[Item], budget_s: f64) -> Fit {
    let total =
        |scale: f64, kept: usize| items[..kept].iter().map(|i| i.est_at(scale)).sum::<f64>();
    let full = total(1.0, items.len());
    if full <= budget_s {
        return Fit {
            scale: 1.0,
            kept: items.len(),
            est_s: full,
        };
    }
    // The smallest scale any sweep may take: its budget floor over its full budget.
    let floor = items
        .iter()
        .filter_map(|i| i.budget_s)
        .map(|b| (MIN_POINT_BUDGET_S / b).min(1.0))
        .fold(0.0, f64::max);
    let fixed = total(0.0, items.len());
    let scalable = full - fixed;
    let scale = if scalable > 0.0 {
        ((budget_s - fixed) / scalable).clamp(floor, 1.0)
    } else {
        1.0
    };
    let mut kept = items.len();
    while kept > 0 && total(scale, kept) > budget_s {
        kept -= 1;
    }
    Fit {
        scale,
        kept,
        est_s: total(scale, kept),
    }
}

/// The file prefix of a device's documents: `lavapipe`, `h100`, `h200`, or the adapter's name
/// in lower case with every other character a dash (`nvidia-geforce-rtx-4090`).
pub fn device_slug(adapter_name: &str) -> String {
    let lower = adapter_name.to_lowercase();
    if lower.contains("llvmpipe") || lower.contains("lavapipe") {
        return "lavapipe".into();
    }
    for known in ["h100", "h200"] {
        if lower.contains(known) {
            return known.into();
        }
    }
    let mut slug = String::new();
    for c in lower.chars() {
        if c.is_ascii_alphanumeric() {
            slug.push(c);
        } else if !slug.ends_with('-') && !slug.is_empty() {
            slug.push('-');
        }
    }
    let slug = slug.trim_end_matches('-').to_string();
    if slug.is_empty() {
        "device".into()
    } else {
        slug
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_outputs_follow_the_report_layout() {
        for p in [Profile::Cpu, Profile::Gpu] {
            let items = items(p, "dev");
            let mut names: Vec<&str> = items.iter().map(|i| i.name.as_str()).collect();
            names.sort();
            let before = names.len();
            names.dedup();
            assert_eq!(names.len(), before, "{p:?}: duplicate item names");
            for i in &items {
                let ok = i.out.starts_with("dev-")
                    || i.out.starts_with("repeats/dev-")
                    || i.out.starts_with("runs/dev-run-")
                    || (i.out.starts_with("study-") && i.out.ends_with("-dev.json"));
                assert!(ok, "{p:?}: {} is outside the report's layout", i.out);
            }
            let runs = items.iter().filter(|i| i.group == "runs").count();
            assert!(runs >= ROUNDS as usize && runs % ROUNDS as usize == 0);
        }
    }

    #[test]
    fn a_budget_scales_sweeps_then_drops_the_least_important_items() {
        let items = items(Profile::Cpu, "dev");
        let all = fit(&items, 1e9);
        assert_eq!((all.scale, all.kept), (1.0, items.len()));
        let full: f64 = items.iter().map(|i| i.est_s).sum();
        let half = fit(&items, 0.7 * full);
        assert!(half.scale < 1.0 && half.est_s <= 0.7 * full, "{half:?}");
        let tiny = fit(&items, 60.0);
        assert!(tiny.kept < items.len() && tiny.est_s <= 60.0, "{tiny:?}");
        // The most important items are the ones kept: the runs come first, the studies last.
        let runs = items.iter().take_while(|i| i.group == "runs").count();
        assert!(tiny.kept >= runs, "{tiny:?} drops runs");
        assert!(items[tiny.kept..].iter().any(|i| i.group == "studies"));
        // No sweep ever runs below the per-point floor.
        for i in items.iter().filter(|i| i.budget_s.is_some()) {
            let a = i.command(tiny.scale, 0, std::path::Path::new("d"));
            let b: f64 = a[a.iter().position(|x| x == "--budget-s").unwrap() + 1]
                .parse()
                .unwrap();
            assert!(b >= MIN_POINT_BUDGET_S - 1e-9, "{}: {b}", i.name);
        }
    }

    #[test]
    fn device_slugs() {
        assert_eq!(device_slug("llvmpipe (LLVM 15.0.6, 256 bits)"), "lavapipe");
        assert_eq!(device_slug("NVIDIA H100 80GB HBM3"), "h100");
        assert_eq!(
            device_slug("NVIDIA GeForce RTX 4090"),
            "nvidia-geforce-rtx-4090"
        );
        assert_eq!(device_slug("  "), "device");
    }
}
