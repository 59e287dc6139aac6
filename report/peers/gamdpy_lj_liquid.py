"""A gamdpy peer of atoms-bench's lj-liquid: whole NVE leapfrog steps of the LAMMPS in.lj scene, shifted at the cutoff.

gamdpy's Lennard-Jones pair function (apply_shifted_potential_cutoff(LJ_12_6_sigma_epsilon)) is
truncated AND shifted at the cutoff, so by default (`--shift on`) this peer is set against
atoms-bench's `lj-liquid:shift=on` (LAMMPS pair_modify shift yes), not against in.lj's unshifted
potential. `--shift off` uses a truncated, unshifted LJ function of this script's own instead.
Reduced units (epsilon = sigma = mass = 1), an fcc lattice at number density 0.8442 in a periodic
cube (N = 4 k^3, LAMMPS's basis, moved by -L/2 into gamdpy's box [-L/2, L/2)), Gaussian velocities
with the mean removed and scaled so that T = m sum(v^2) / (3 (N - 1)) is 1.44 exactly, seeded;
cutoff 2.5; gamdpy's integrators.NVE (leapfrog, the same trajectory as velocity Verlet) at
dt = 0.005; its neighbour list rebuilt once an atom has moved more than skin / 2, with the compute
plan's skin set to 0.3 (gamdpy's default plan would take 0.5). float32 throughout (gamdpy's).

    python3 report/peers/gamdpy_lj_liquid.py OUT.json [--shift on|off] [--gridsync auto|on|off]
        [--no-retry] [--steps 100] [--drift-steps 0] N [N ...]         (N: 32000, 2^20, ...)

N is rounded to the nearest 4 k^3. The compute plan is gamdpy's get_default_compute_plan for N and
the card (threads per particle, particles per block, N-squared or linked-list neighbour search,
Newton's third law, gridsync: all K steps in one cooperative kernel synchronised by grid.sync(),
or else several kernel launches a step from Python) with skin 0.3 and, where --gridsync on/off
says so, gridsync forced. Each (N, plan) runs in a child process of its own, since a CUDA fault
(an illegal address) spoils the process's context: a plan that fails is recorded as a point with
its `error`, and a failed gridsync plan is tried again with gridsync off (unless --no-retry). The
plan that ran, after gamdpy's own adjustments in Simulation(), is in each point's compute_plan.

One call is sim.integrate_self(0, K) and then numba.cuda.synchronize(); gamdpy's call does K
integration steps and K + 1 force evaluations (the last for the final positions), and without
gridsync it reads the neighbour-list flag back to the host every step. The first call (the lattice
melting; the kernels were compiled and tried by Simulation()) is not timed. Writes, per N and plan,
the median wall time of one call over >= 3 calls (more until ~5 s), atom-steps per second, the
potential energy per atom at step 0 (e_pair_0: in.lj's -6.773369 unshifted, -6.332813 shifted),
the relative total-energy change over the timed calls (E from the host: sum of gamdpy's per-atom U
plus the kinetic energy at v(t) = v(t - dt/2) + f(t) dt / 2m), neighbour-list rebuilds, and with
--drift-steps M the relative change over M more steps and the largest |E - E0| / |E0| seen at the
end of every K steps of them.
"""
import argparse
import importlib.metadata
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from peer_common import (IN_LJ_DENSITY, IN_LJ_T0, atom_count, beside, fcc, finite, host_name,
                         parse_size, velocities)

DENSITY, T0, DT, R_CUT, SKIN, SEED = IN_LJ_DENSITY, IN_LJ_T0, 0.005, 2.5, 0.3, 87287
MIN_CALLS, BUDGET_S = 3, 5.0
E_PAIR_0 = {"off": -6.773369, "on": -6.332813}  # in.lj's step-0 E_pair; shifted: less 27 * 4 (2.5^-12 - 2.5^-6)


def versions():
    out = {}
    for name in ("gamdpy", "numba", "numba-cuda", "llvmlite", "numpy", "cuda-bindings"):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


# ---------------------------------------------------------------------------------------------
# The child: one (N, plan) in a process of its own.

def lj_truncated(dist, params):
    """4 eps ((sigma/r)^12 - (sigma/r)^6) below the cutoff (params: sigma, eps, cutoff), 0 past it,
    unshifted; gamdpy's pair-function form: (u, -u'(r)/r, u''(r)). Compiled by gamdpy (numba)."""
    import numba
    sigma, eps, cut = params[0], params[1], params[2]
    if dist > cut:
        return numba.float32(0.0), numba.float32(0.0), numba.float32(0.0)
    inv = numba.float32(1.0) / dist
    sr2 = (sigma * inv) * (sigma * inv)
    sr6 = sr2 * sr2 * sr2
    u = numba.float32(4.0) * eps * (sr6 * sr6 - sr6)
    s = numba.float32(24.0) * eps * (numba.float32(2.0) * sr6 * sr6 - sr6) * inv * inv
    umm = numba.float32(24.0) * eps * (numba.float32(26.0) * sr6 * sr6 - numba.float32(7.0) * sr6) * inv * inv
    return u, s, umm


def child(spec, out):
    """Fills `out` as it goes, so that a failure keeps what was learnt before it (the plans)."""
    os.environ.setdefault("NUMBA_CUDA_LOW_OCCUPANCY_WARNINGS", "0")
    import numpy as np
    from numba import cuda
    import gamdpy as gp

    k, n, steps, shift = spec["k"], spec["n"], spec["steps"], spec["shift"]
    out.update({"n_atoms": n, "lattice_k": k, "steps_per_call": steps, "versions": versions()})
    try:
        dev = cuda.get_current_device()
        name = dev.name.decode() if isinstance(dev.name, bytes) else str(dev.name)
        out["device"], out["compute_capability"] = name, list(getattr(dev, "compute_capability", ()))
    except Exception as e:  # the simulator, or no device
        out["device"] = f"unknown ({type(e).__name__})"
    pos, side = fcc(k)
    conf = gp.Configuration(D=3, N=n)
    conf["r"] = (pos - side / 2).astype(np.float32)
    conf["v"] = velocities(n, spec["seed"]).astype(np.float32)
    conf["m"] = 1.0
    conf.simbox = gp.Orthorhombic(3, [side, side, side])
    out["box_side"] = side

    plan = gp.get_default_compute_plan(conf)
    out["default_plan"] = {key: (v.item() if hasattr(v, "item") else v) for key, v in plan.items()}
    plan["skin"] = SKIN
    if spec["gridsync"] in ("on", "off"):
        plan["gridsync"] = spec["gridsync"] == "on"
    if spec.get("nblist"):
        plan["nblist"] = spec["nblist"]
    out["requested_plan"] = dict(plan)
    if shift == "on":
        pair_func = gp.apply_shifted_potential_cutoff(gp.LJ_12_6_sigma_epsilon)
        out["pair_function"] = "gamdpy apply_shifted_potential_cutoff(LJ_12_6_sigma_epsilon)"
    else:
        pair_func = lj_truncated
        out["pair_function"] = "this script's lj_truncated (unshifted)"
    pair_pot = gp.PairPotential(pair_func, params=[1.0, 1.0, R_CUT], max_num_nbs=spec["max_nbs"])
    t0 = time.perf_counter()
    sim = gp.Simulation(conf, [pair_pot], gp.integrators.NVE(dt=DT), [], num_timeblocks=1,
                        steps_per_timeblock=steps, storage="memory", compute_plan=plan, timing=False)
    out["setup_s"] = time.perf_counter() - t0  # compiling the kernels and one test step
    out["compute_plan"] = {key: (v.item() if hasattr(v, "item") else v) for key, v in sim.compute_plan.items()}
    v_id, f_id = conf.vectors.indices["v"], conf.vectors.indices["f"]
    u_id = conf.sid["U"]

    def energies():  # (potential, kinetic) at the positions the last call ended on
        vec = conf.d_vectors.copy_to_host().astype(np.float64)
        u = conf.d_scalars.copy_to_host()[:, u_id].astype(np.float64).sum()
        v_whole = vec[v_id] + 0.5 * DT * vec[f_id]  # m = 1
        return u, 0.5 * (v_whole * v_whole).sum()

    def rebuilds():
        return int(pair_pot.nblist.d_nbflag.copy_to_host()[2])

    def call(m):
        sim.integrate_self(0.0, m)
        cuda.synchronize()

    conf.copy_to_device()  # Simulation() tried one step on the device copy: start again from the lattice
    call(0)  # forces and energies at step 0, no step
    pe0, ke0 = energies()
    out["e_pair_0"], out["temperature_0"] = finite(pe0 / n), finite(2 * ke0 / (3 * (n - 1)))
    print(f"N={n} plan {out['compute_plan']}: e_pair_0 = {pe0 / n:.6f} (expected {E_PAIR_0[shift]})", flush=True)
    t0 = time.perf_counter()
    call(steps)  # the first K steps (the lattice melts)
    out["first_call_s"] = time.perf_counter() - t0
    e_start, rb_start = sum(energies()), rebuilds()
    times, t_begin = [], time.perf_counter()
    while len(times) < MIN_CALLS or time.perf_counter() - t_begin < spec["budget_s"]:
        t0 = time.perf_counter()
        call(steps)
        times.append(time.perf_counter() - t0)
    pe_end, ke_end = energies()
    e_end = pe_end + ke_end
    pair_pot.check_datastructure_validity()  # raises where the neighbour list overflowed
    median_s = statistics.median(times)
    out.update({
        "median_s": median_s, "calls": len(times), "atom_steps_per_s": n * steps / median_s,
        "min_s": min(times), "max_s": max(times),
        "neighbour_rebuilds": rebuilds() - rb_start, "timed_steps": steps * len(times),
        "energy_drift": finite((e_end - e_start) / abs(e_start)) if e_start else None,
        "energy_per_atom": finite(e_end / n), "e_pair_end": finite(pe_end / n),
        "temperature": finite(2 * ke_end / (3 * (n - 1))),
    })
    print(f"N={n}: {out['atom_steps_per_s']:.4g} atom-steps/s, drift {out['energy_drift']}", flush=True)
    if spec["drift_steps"] > 0:
        try:  # a failure here leaves the timed point standing
            e0 = sum(energies())
            done, worst, t0 = 0, 0.0, time.perf_counter()
            while done < spec["drift_steps"]:
                chunk = min(steps, spec["drift_steps"] - done)
                call(chunk)
                done += chunk
                e = sum(energies())
                worst = max(worst, abs(e - e0) / abs(e0))
            pair_pot.check_datastructure_validity()
            out.update({"drift_steps": done, "drift_check_every": steps,
                        "drift_relative": finite((e - e0) / abs(e0)), "drift_max_abs_relative": finite(worst),
                        "drift_wall_s": time.perf_counter() - t0})
        except Exception as e:
            out["drift_error"] = f"{type(e).__name__}: {e}"[:2000]


def child_main(spec_text):
    spec = json.loads(spec_text)
    result = {"n_atoms": spec["n"]}
    try:
        child(spec, result)
    except BaseException as e:  # gamdpy calls exit() on a CUDA error it cannot adjust the plan around
        import traceback
        traceback.print_exc()
        result["error"] = f"{type(e).__name__}: {e}"[:2000]
        for key in ("median_s", "calls", "atom_steps_per_s"):  # nothing timed stands beside an error
            result.pop(key, None)
    with open(spec["result_path"], "w") as f:
        json.dump(result, f, allow_nan=False)


# ---------------------------------------------------------------------------------------------
# The parent: one child per (N, plan), the retry without gridsync, the document.

def plan_label(plan, gridsync_hint):
    if plan:
        return f"gamdpy {plan.get('nblist', '?')}, gridsync {'on' if plan.get('gridsync') else 'off'}"
    return f"gamdpy, gridsync {gridsync_hint}"


def run_child(spec, timeout_s):
    with tempfile.TemporaryDirectory() as tmp:
        spec = dict(spec, result_path=os.path.join(tmp, "result.json"))
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", json.dumps(spec)],
                                  capture_output=True, text=True, timeout=timeout_s)
            tail, rc = (proc.stdout + proc.stderr)[-3000:], proc.returncode
        except subprocess.TimeoutExpired as e:
            tail, rc = f"timed out after {timeout_s} s", None
            tail += " | " + ((e.stdout or b"")[-1500:].decode(errors="replace") if isinstance(e.stdout, bytes)
                             else str(e.stdout or "")[-1500:])
        wall_s = time.perf_counter() - t0
        for line in tail.splitlines():
            if line.startswith("N="):
                print("  " + line, flush=True)
        result = None
        if os.path.exists(spec["result_path"]):
            with open(spec["result_path"]) as f:
                result = json.load(f)
    if result is None:
        result = {"n_atoms": spec["n"], "error": f"child exited {rc} without a result: {tail[-1500:]}"}
    elif "error" in result:
        result["error"] = (result["error"] + " | " + tail[-800:])[:2000]
        result["child_exit"] = rc
    result["child_wall_s"] = wall_s
    return result


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        return child_main(sys.argv[2])
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument("out")
    p.add_argument("sizes", nargs="*", default=["32000", "2^20"])
    p.add_argument("--shift", choices=("on", "off"), default="on")
    p.add_argument("--gridsync", choices=("auto", "on", "off"), default="auto",
                   help="auto: gamdpy's default plan; on/off: force compute_plan['gridsync']")
    p.add_argument("--no-retry", action="store_true", help="do not retry a failed gridsync plan with gridsync off")
    p.add_argument("--nblist", choices=("N squared", "linked lists"), default=None,
                   help="force compute_plan['nblist'] (default: gamdpy's choice by N)")
    p.add_argument("--steps", type=int, default=100, help="steps per timed call, K")
    p.add_argument("--drift-steps", type=int, default=0)
    p.add_argument("--max-nbs", type=int, default=200, help="gamdpy's max_num_nbs (neighbour-list row length)")
    p.add_argument("--budget-s", type=float, default=BUDGET_S)
    p.add_argument("--point-timeout", type=float, default=300.0, help="seconds for one child (one N and plan)")
    p.add_argument("--seed", type=int, default=SEED)
    args = p.parse_intermixed_args()
    sizes = [parse_size(a) for a in args.sizes]
    results = {
        "peer": "gamdpy-lj-liquid",
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "hostname": host_name(),
        "beside": beside(),
        "device": "unknown",
        "platform": "cuda-simulator" if os.environ.get("NUMBA_ENABLE_CUDASIM") == "1" else "cuda",
        "about": __doc__.strip().splitlines()[0],
        "versions": versions(),
        "sync": "numba.cuda.synchronize() after sim.integrate_self(0, K)",
        "scene": {"density": DENSITY, "temperature_0": T0, "temperature_dof": "3(N-1)", "dt": DT,
                  "r_cutoff": R_CUT, "shift": args.shift, "skin": SKIN, "dtype": "float32",
                  "cutoff_style": ("truncated and shifted at r_cutoff (gamdpy's LJ), against atoms-bench shift=on"
                                   if args.shift == "on" else "truncated at r_cutoff, unshifted, as in.lj"),
                  "integrator": "gamdpy integrators.NVE (leapfrog)", "max_num_nbs": args.max_nbs,
                  "seed": args.seed, "force_evaluations_per_call": "K + 1"},
        "points": [],
    }

    def record(point):
        results["points"].append(point)
        if results["device"] == "unknown" and point.get("device", "unknown").split(" (")[0] != "unknown":
            results["device"] = point["device"]
        with open(args.out, "w") as f:  # rewritten after every point, so a kill keeps the finished ones
            json.dump(results, f, indent=1, allow_nan=False)

    for k, n in sizes:
        spec = {"k": k, "n": n, "steps": args.steps, "shift": args.shift, "gridsync": args.gridsync,
                "nblist": args.nblist, "drift_steps": args.drift_steps, "max_nbs": args.max_nbs,
                "budget_s": args.budget_s, "seed": args.seed}
        attempts = [spec]
        while attempts:
            spec = attempts.pop(0)
            print(f"N={n}: gridsync {spec['gridsync']} ...", flush=True)
            point = run_child(spec, args.point_timeout)
            plan = point.get("compute_plan") or point.get("requested_plan")
            point["gridsync_option"] = spec["gridsync"]
            point["neighbour_format"] = plan_label(plan, spec["gridsync"])
            point.setdefault("steps_per_call", args.steps)
            failed = "error" in point
            print(("  failed: " + point["error"][:300]) if failed else
                  f"  {point['atom_steps_per_s']:.4g} atom-steps/s, e_pair_0 {point['e_pair_0']}", flush=True)
            record(point)
            # A failure whose plan used (or may have used) gridsync: once more with it off.
            if failed and not args.no_retry and spec["gridsync"] != "off" and (plan or {}).get("gridsync", True):
                attempts.append(dict(spec, gridsync="off"))
    if results["device"] == "unknown" and results["platform"] == "cuda":  # no child named it: the driver's name
        try:
            name = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                                  text=True, timeout=20).stdout.strip().splitlines()
            if name:
                results["device"] = name[0]
                with open(args.out, "w") as f:
                    json.dump(results, f, indent=1, allow_nan=False)
        except (OSError, subprocess.SubprocessError):
            pass
    print(f"wrote {args.out}: {len(results['points'])} points", flush=True)


if __name__ == "__main__":
    main()
