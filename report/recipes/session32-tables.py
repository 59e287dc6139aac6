"""The tables of report/archive/probes/README.md's section on the session-32 H100 calls, from the
documents of report/archive/probes/h100-session32-*/ (medians over processes, ranges in brackets):
    python3 report/recipes/session32-tables.py"""
import collections
import glob
import json
import os
import statistics

ROOT = os.path.join(os.path.dirname(__file__), "..", "archive", "probes")


def load(pattern):
    return [(p, json.load(open(p))) for p in sorted(glob.glob(os.path.join(ROOT, pattern)))]


def rng(xs, fmt):
    return f"{fmt(statistics.median(xs))} [{fmt(min(xs))}–{fmt(max(xs))}]" if xs else "—"


us = lambda x: f"{x:.1f}"
sci = lambda x: f"{x:.3e}"

print("### Bind groups made once per state (a2687d0 against the next build, same call)\n")
print("| N | kernel | a2687d0 µs/step | bind groups once µs/step | host µs/step (new) | processes |")
print("|---|---|---|---|---|---|")
rows = collections.defaultdict(lambda: collections.defaultdict(list))
for p, d in load("h100-session32-bind-groups/run-*-r*.json"):
    name = os.path.basename(p)[4:-5]
    build, n, k = name.split("-")[0], d["scene"]["n_atoms"], name.split("-", 2)[2].rsplit("-r", 1)[0]
    rows[(n, k)][build].append((1e6 * d["wall_s"] / d["steps"], 1e6 * (d.get("host_s") or 0) / d["steps"]))
for (n, k), b in sorted(rows.items()):
    old, new = b["a2687d0"], b["new"]
    print(f"| {n} | {k} | {rng([x[0] for x in old], us)} | {rng([x[0] for x in new], us)} | "
          f"{rng([x[1] for x in new], us)} | {len(old)} + {len(new)} |")

print("\n### Whole steps at b478e86 (suite runs, 3 processes each) beside OpenMM 8.6.1 in the same call\n")
runs = collections.defaultdict(list)
for p, d in load("h100-session32-b478e86/suite/runs/*.json"):
    tag = os.path.basename(p).rsplit("-r", 1)[0].replace("h100-run-liquid-", "")
    runs[tag].append(d)
omm = {}
for _, d in load("h100-session32-b478e86/peers/h100-peers-openmm.json"):
    for pt in d["points"]:
        omm[(pt["n_atoms"], pt["precision"])] = pt["atom_steps_per_s"]
print("| N | lj-cell atom-steps/s | lj-verlet atom-steps/s | OpenMM single | OpenMM mixed | best / OpenMM single |")
print("|---|---|---|---|---|---|")
for n, tag in [(4000, "4k"), (32000, "32k"), (256000, "256k"), (1048576, "1m")]:
    cell = [d["atom_steps_per_s"] for d in runs[f"{tag}-lj-cell"] if d["atom_steps_per_s"]]
    ver = [d["atom_steps_per_s"] for d in runs[f"{tag}-lj-verlet"] if d["atom_steps_per_s"]]
    res = {d.get("resident", "") for d in runs[f"{tag}-lj-verlet"]} - {""}
    vtxt = rng(ver, sci) + (" (resident steps: void)" if any(r and r.startswith("on") for r in res) else "")
    if not ver:
        vtxt = "unstable (resident steps: void)"
    s, m = omm.get((n, "single")), omm.get((n, "mixed"))
    valid = cell + ([] if res and any(r.startswith("on") for r in res) else ver)
    best = max(valid) if valid else None
    print(f"| {n} | {rng(cell, sci)} | {vtxt} | {sci(s)} | {sci(m)} | {best / s:.2f} |")
print("\n### The shifted liquid, 10,000 steps at 32,000 atoms (OpenMM, same call)\n")
print("| engine | precision | relative drift | largest abs relative deviation |")
print("|---|---|---|---|")
for _, d in load("h100-session32-b478e86/peers/h100-peers-openmm-drift.json"):
    for pt in d["points"]:
        print(f"| OpenMM 8.6.1 | {pt['precision']} | {pt['drift_relative']:.2e} | {pt['drift_max_abs_relative']:.2e} |")
print("\n### gamdpy 0.8.3 (shifted LJ), same call\n")
print("| N | plan | atom-steps/s | error |")
print("|---|---|---|---|")
for _, d in load("h100-session32-b478e86/peers/h100-peers-gamdpy.json"):
    for pt in d["points"]:
        r = pt.get("atom_steps_per_s")
        print(f"| {pt['n_atoms']} | {pt.get('neighbour_format')} | {sci(r) if r else '—'} | {(pt.get('error') or '')[:60]} |")
