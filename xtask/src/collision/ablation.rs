//! The v3/v1 ablation: collision-v3 changes two things at once against v1, its launch (one
//! workgroup per tile pair: balanced, and T(T+1)/2 workgroups instead of N / WG) and its tiles
//! in workgroup memory. Two kernels each keep one of them (`collision-v1-tiled`,
//! `collision-v3-untiled`), so the four make a 2 x 2 design, compared at the same N, workgroup
//! size and shader mode of one sweep.

use super::*;
use crate::data::KernelId;

/// The four corners: (launch, tiles).
const V1: KernelId = KernelId::CollisionV1;
const V1_TILED: KernelId = KernelId::CollisionV1Tiled;
const V3_UNTILED: KernelId = KernelId::CollisionV3Untiled;
const V3: KernelId = KernelId::CollisionV3;

/// One setting (N, wg, checks) of one device where all four kernels have ok points.
struct Corner<'r, 'a> {
    n: u64,
    settings: String,
    wg: u64,
    v1: &'r Row<'a>,
    v1_tiled: &'r Row<'a>,
    v3_untiled: &'r Row<'a>,
    v3: &'r Row<'a>,
}

impl Corner<'_, '_> {
    /// The four effects, each as (what it measures, ratio of the slower corner to the faster).
    fn effects(&self) -> [(&'static str, Ratio<'_, '_>); 4] {
        [
            (
                "tiles at v1's launch",
                compare(self.n, self.v1, self.v1_tiled),
            ),
            (
                "tiles at v3's launch",
                compare(self.n, self.v3_untiled, self.v3),
            ),
            (
                "v3's launch without tiles",
                compare(self.n, self.v1, self.v3_untiled),
            ),
            (
                "v3's launch with tiles",
                compare(self.n, self.v1_tiled, self.v3),
            ),
        ]
    }
}

fn corners<'r, 'a>(rows: &'r [Row<'a>]) -> Vec<Corner<'r, 'a>> {
    let find = |k: KernelId, like: &Row| {
        rows.iter().find(|r| {
            r.ok && r.is(k)
                && r.n == like.n
                && r.variant.workgroup == like.variant.workgroup
                && r.variant.checks == like.variant.checks
        })
    };
    let mut out = Vec::new();
    for r in rows.iter().filter(|r| r.ok && r.is(V1)) {
        if let (Some(a), Some(b), Some(c)) = (find(V1_TILED, r), find(V3_UNTILED, r), find(V3, r)) {
            out.push(Corner {
                n: r.n,
                settings: r.variant.settings(),
                wg: r.variant.workgroup.max(1),
                v1: r,
                v1_tiled: a,
                v3_untiled: b,
                v3: c,
            });
        }
    }
    out
}

fn cell(r: &Ratio) -> String {
    let word = match r.verdict {
        Verdict::Faster => "",
        Verdict::Slower => " (slower)",
        Verdict::Same => " (noise)",
    };
    format!("{}{word}", fmt_ratio(r.ratio))
}

/// Whether any device of the family has the four kernels at one setting.
pub(super) fn has_data(fam: &Family) -> bool {
    fam.per_device
        .iter()
        .any(|df| !corners(&df.rows).is_empty())
}

/// The ablation's tables and the sentence each device's largest N supports.
pub(super) fn write(s: &mut String, report: &Report, fam: &Family) {
    s.push_str("### What makes v3 faster than v1: the ablation\n\n");
    s.push_str(
        "v3 changes two things against v1. Its *launch* gives one workgroup to each tile pair of \
         the triangle: every workgroup does the same WG × WG tests (balance), and there are \
         T(T + 1)/2 workgroups instead of N / WG (parallelism). Its *tiles* stage the partner \
         atoms in workgroup memory, read from global memory once per workgroup. \
         `collision-v1-tiled` keeps v1's launch and adds the tiles; `collision-v3-untiled` keeps \
         v3's launch and reads every partner from global memory. Each ratio below is the time \
         without the change over the time with it, at the same N, workgroup size and shader \
         mode in one sweep, with the noise test above; the two paths from v1 to v3 multiply to \
         the same v1 / v3. Balance and parallelism come together in the launch and are not \
         separated here (v2 gives balance without more parallelism: the section above).\n\n",
    );
    let mut any = false;
    for df in &fam.per_device {
        let cs = corners(&df.rows);
        if cs.is_empty() {
            continue;
        }
        any = true;
        let dev = &report.devices[df.device];
        let _ = writeln!(s, "**{}** (`{}`):\n", dev.label, dev.file);
        s.push_str(
            "| N | settings | workgroups v1 / v3 | v1 / v3 | tiles at v1's launch | tiles at v3's \
             launch | v3's launch, no tiles | v3's launch, tiles |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        );
        for c in &cs {
            let t = c.n.div_ceil(c.wg);
            let e = c.effects();
            let _ = writeln!(
                s,
                "| {} | {} | {} / {} | {} | {} | {} | {} | {} |",
                fmt_n(c.n),
                c.settings,
                t,
                t * (t + 1) / 2,
                cell(&compare(c.n, c.v1, c.v3)),
                cell(&e[0].1),
                cell(&e[1].1),
                cell(&e[2].1),
                cell(&e[3].1),
            );
        }
        s.push('\n');
        if let Some(c) = cs.iter().max_by_key(|c| c.n) {
            sentence(s, c, &dev.label);
        }
    }
    if !any {
        s.push_str("No device has the four kernels at one setting yet.\n\n");
    }
}

/// What the largest N says: which change carries the gain, and whether the other adds to it.
fn sentence(s: &mut String, c: &Corner, device: &str) {
    let e = c.effects();
    let total = compare(c.n, c.v1, c.v3);
    let effect = |i: usize| -> String {
        let (what, r) = &e[i];
        match r.verdict {
            Verdict::Faster => format!("{what}: {}× faster", fmt_ratio(r.ratio)),
            Verdict::Slower => format!("{what}: {}× slower", fmt_ratio(1.0 / r.ratio)),
            Verdict::Same => format!("{what}: within the noise ({})", fmt_ratio(r.ratio)),
        }
    };
    let _ = writeln!(
        s,
        "**What the ablation shows.** On {device} at N = {} ({}), v1 / v3 = {}: {}; {}; {}; {}.\n",
        fmt_n(c.n),
        c.settings,
        fmt_ratio(total.ratio),
        effect(2),
        effect(1),
        effect(0),
        effect(3),
    );
}
