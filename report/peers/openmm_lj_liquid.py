"""An OpenMM peer of atoms-bench's lj-liquid: whole NVE steps of the LAMMPS in.lj scene on an OpenMM platform.

Reduced units map onto OpenMM's (nm, kJ/mol, amu, so the time unit is 1 ps): sigma = 1 nm,
epsilon = 1 kJ/mol, mass = 1 amu, dt = 0.005 ps. An fcc lattice at number density 0.8442 in a
periodic cube (N = 4 k^3, LAMMPS's basis, unshifted), Gaussian velocities with the mean removed and
scaled so that T = m sum(v^2) / (3 (N - 1)) is 1.44 exactly (atoms-bench's and LAMMPS's count),
seeded. Pair term, `--shift off` (in.lj, the default): NonbondedForce, CutoffPeriodic, cutoff 2.5,
no dispersion correction, no switching function, zero charges (the reaction field then adds
nothing), sigma = epsilon = 1: LJ truncated at 2.5. `--shift on` (atoms-bench's
`lj-liquid:shift=on`, LAMMPS pair_modify shift yes): a CustomNonbondedForce, CutoffPeriodic at 2.5,
no switching, no long-range correction, energy 4 (r^-12 - r^-6) - 4 (2.5^-12 - 2.5^-6). Integrator:
VerletIntegrator(0.005), OpenMM's leapfrog form of velocity Verlet (the same trajectory); OpenMM's
kinetic energy for it is at whole steps (velocities shifted by half a step). No CMMotionRemover.
Neighbour list: OpenMM's own, whose padding past the cutoff OpenMM chooses (a fraction of the
cutoff, which differs between its versions); the API does not set it, so skin 0.3 is not applied.

    python3 report/peers/openmm_lj_liquid.py OUT.json [--platform CUDA] [--precision single,mixed]
        [--shift off|on] [--steps 100] [--drift-steps 0] N [N ...]        (N: 32000, 2^20, ...)

N is rounded to the nearest 4 k^3 (2^20 = 4 * 64^3). Each precision (the CUDA, OpenCL and HIP
platforms' `Precision` property; the CPU and Reference platforms have none and run once) is its own
point. One call is integrator.step(K) and then context.getState(positions=True), whose download of
the positions waits for the device to finish the steps: that is what syncs, and its own time on an
idle device is recorded as sync_s. The first call (kernel compilation, the lattice melting) is not
timed. Writes, per N and precision, the median wall time of one call over >= 3 calls (more until
~5 s), atom-steps per second, the potential energy per atom at step 0 (e_pair_0; in.lj's E_pair is
-6.773369 unshifted), the relative total-energy change over the timed calls, and with
--drift-steps M the relative change over M more steps and the largest |E - E0| / |E0| seen at the
end of every K steps of them. Energies come from getState(energy=True), outside the timed calls.
"""
import argparse
import ctypes
import glob
import json
import os
import statistics
import subprocess
import sys
import time

from peer_common import (IN_LJ_DENSITY, IN_LJ_T0, atom_count, beside, fcc, finite, host_name,
                         parse_size, velocities)

DENSITY, T0, DT, R_CUT, SKIN, SEED = IN_LJ_DENSITY, IN_LJ_T0, 0.005, 2.5, 0.3, 87287
MIN_CALLS, BUDGET_S = 3, 5.0
GPU_PLATFORMS = ("CUDA", "OpenCL", "HIP")


def preload_cuda_libraries():
    """The CUDA plugin (openmm-cuda-13) needs libcufft.so.12 and libnvrtc.so.13, which its RUNPATH
    looks for in site-packages/nvidia/cu13/lib beside OpenMM.libs. Installed with --target
    elsewhere, it would not find them there; loading them by full path first (RTLD_GLOBAL) lets the
    plugin's own load succeed. Returns the paths loaded (the CUDA toolkit's as a fallback)."""
    dirs = []
    for entry in sys.path:
        dirs += glob.glob(os.path.join(entry or ".", "nvidia", "cu13", "lib"))
        dirs += glob.glob(os.path.join(entry or ".", "nvidia", "*", "lib"))
    dirs += ["/usr/local/cuda/lib64", "/usr/local/cuda/targets/x86_64-linux/lib"]
    loaded = []
    for pattern in ("libnvrtc-builtins.so.13*", "libnvrtc.so.13*", "libcufft.so.12*"):
        for d in dirs:
            hits = sorted(glob.glob(os.path.join(d, pattern)))
            if hits:
                try:
                    ctypes.CDLL(hits[0], mode=ctypes.RTLD_GLOBAL)
                    loaded.append(hits[0])
                    break
                except OSError:
                    continue
    return loaded


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "cpu"


def build_system(mm, n, side, shift):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(side, 0, 0), mm.Vec3(0, side, 0), mm.Vec3(0, 0, side))
    for _ in range(n):
        system.addParticle(1.0)
    if shift:
        e_cut = 4.0 * (R_CUT ** -12 - R_CUT ** -6)
        force = mm.CustomNonbondedForce(f"4*(ir6*ir6 - ir6) - ({e_cut!r}); ir6 = 1/r^6")
        force.setNonbondedMethod(mm.CustomNonbondedForce.CutoffPeriodic)
        force.setUseLongRangeCorrection(False)
        for _ in range(n):
            force.addParticle([])
        name = "CustomNonbondedForce (CutoffPeriodic, truncated and shifted at the cutoff)"
    else:
        force = mm.NonbondedForce()
        force.setNonbondedMethod(mm.NonbondedForce.CutoffPeriodic)
        force.setUseDispersionCorrection(False)
        for _ in range(n):
            force.addParticle(0.0, 1.0, 1.0)
        name = "NonbondedForce (CutoffPeriodic, zero charges, truncated at the cutoff)"
    force.setCutoffDistance(R_CUT)
    force.setUseSwitchingFunction(False)
    system.addForce(force)
    return system, name


def run_point(mm, args, k, n, precision):
    pos, side = fcc(k)
    system, force_name = build_system(mm, n, side, args.shift == "on")
    integrator = mm.VerletIntegrator(DT)
    platform = mm.Platform.getPlatformByName(args.platform)
    props = {"Precision": precision} if precision is not None else {}
    t0 = time.perf_counter()
    context = mm.Context(system, integrator, platform, props)
    context.setPositions(pos)
    context.setVelocities(velocities(n, args.seed))
    setup_s = time.perf_counter() - t0
    properties = {name: platform.getPropertyValue(context, name) for name in platform.getPropertyNames()}

    def energies():  # (potential, kinetic), reduced units = kJ/mol here
        state = context.getState(energy=True)
        return (state.getPotentialEnergy().value_in_unit(mm.unit.kilojoule_per_mole),
                state.getKineticEnergy().value_in_unit(mm.unit.kilojoule_per_mole))

    def sync():
        context.getState(positions=True)

    pe0, ke0 = energies()
    steps = args.steps
    t0 = time.perf_counter()
    integrator.step(steps)  # compile + the first K steps (the fcc lattice melts)
    sync()
    first_call_s = time.perf_counter() - t0
    e_start = sum(energies())
    times, t_begin = [], time.perf_counter()
    while len(times) < MIN_CALLS or time.perf_counter() - t_begin < BUDGET_S:
        t0 = time.perf_counter()
        integrator.step(steps)
        sync()
        times.append(time.perf_counter() - t0)
    pe_end, ke_end = energies()
    e_end = pe_end + ke_end
    sync_times = []
    for _ in range(3):
        t0 = time.perf_counter()
        sync()
        sync_times.append(time.perf_counter() - t0)
    median_s = statistics.median(times)
    point = {
        "n_atoms": n, "lattice_k": k, "box_side": side, "steps_per_call": steps,
        "median_s": median_s, "calls": len(times), "atom_steps_per_s": n * steps / median_s,
        "min_s": min(times), "max_s": max(times),
        "precision": properties.get("Precision", precision or f"{args.platform} platform's own"),
        "platform": platform.getName(),
        "neighbour_format": f"OpenMM {platform.getName()}" + (f" {properties['Precision']}" if "Precision" in properties else ""),
        "force": force_name, "properties": properties,
        "setup_s": setup_s, "first_call_s": first_call_s, "sync_s": statistics.median(sync_times),
        "e_pair_0": finite(pe0 / n), "temperature_0": finite(2 * ke0 / (3 * (n - 1))),
        "energy_drift": finite((e_end - e_start) / abs(e_start)) if e_start else None,
        "energy_per_atom": finite(e_end / n), "e_pair_end": finite(pe_end / n),
        "temperature": finite(2 * ke_end / (3 * (n - 1))),
    }
    print(f"N={n} {point['neighbour_format']}: e_pair_0 = {pe0 / n:.6f} (in.lj unshifted: -6.773369), "
          f"T0 = {point['temperature_0']:.6f}, {point['atom_steps_per_s']:.4g} atom-steps/s", flush=True)
    if args.drift_steps > 0:
        e0 = sum(energies())
        done, worst, t0 = 0, 0.0, time.perf_counter()
        while done < args.drift_steps:
            chunk = min(steps, args.drift_steps - done)
            integrator.step(chunk)
            done += chunk
            e = sum(energies())
            worst = max(worst, abs(e - e0) / abs(e0))
        point.update({"drift_steps": done, "drift_check_every": steps,
                      "drift_relative": finite((e - e0) / abs(e0)), "drift_max_abs_relative": finite(worst),
                      "drift_wall_s": time.perf_counter() - t0})
    del context, integrator
    return point


def main():
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument("out")
    p.add_argument("sizes", nargs="*", default=["32000", "2^20"])
    p.add_argument("--platform", default="CUDA", help="CUDA (default), OpenCL, HIP, CPU or Reference")
    p.add_argument("--precision", default="single,mixed", help="comma-separated: single, mixed, double")
    p.add_argument("--shift", choices=("off", "on"), default="off")
    p.add_argument("--steps", type=int, default=100, help="steps per timed call, K")
    p.add_argument("--drift-steps", type=int, default=0)
    p.add_argument("--seed", type=int, default=SEED)
    args = p.parse_intermixed_args()
    sizes = [parse_size(a) for a in args.sizes]
    preloaded = preload_cuda_libraries() if args.platform in GPU_PLATFORMS else []
    import openmm as mm
    import openmm.unit  # noqa: F401  (mm.unit below)
    import openmm.version

    names = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
    failures = list(mm.Platform.getPluginLoadFailures())
    has_precision = args.platform in GPU_PLATFORMS
    precisions = args.precision.split(",") if has_precision else [None]
    results = {
        "peer": "openmm-lj-liquid",
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "hostname": host_name(),
        "beside": beside(),
        "device": cpu_name() if args.platform in ("CPU", "Reference") else "unknown",
        "platform": args.platform,
        "about": __doc__.strip().splitlines()[0],
        "openmm": mm.Platform.getOpenMMVersion(), "openmm_full_version": openmm.version.full_version,
        "openmm_git_revision": openmm.version.git_revision,
        "platforms_available": names, "plugin_load_failures": failures, "preloaded_libraries": preloaded,
        "sync": "context.getState(positions=True) after integrator.step(K)",
        "scene": {"density": DENSITY, "temperature_0": T0, "temperature_dof": "3(N-1)", "dt": DT,
                  "r_cutoff": R_CUT, "shift": args.shift,
                  "cutoff_style": ("truncated and shifted at r_cutoff (CustomNonbondedForce)" if args.shift == "on"
                                   else "truncated at r_cutoff, unshifted (NonbondedForce), as in.lj"),
                  "skin": "OpenMM's own neighbour-list padding (in.lj's 0.3 cannot be set)",
                  "integrator": "VerletIntegrator (leapfrog)", "seed": args.seed,
                  "units": "nm, kJ/mol, amu: sigma = epsilon = mass = 1, time unit 1 ps"},
        "points": [],
    }
    for k, n in sizes:
        for precision in precisions:
            try:
                point = run_point(mm, args, k, n, precision)
                if args.platform in GPU_PLATFORMS and results["device"] == "unknown":
                    results["device"] = point["properties"].get("DeviceName", "unknown")
            except Exception as e:  # e.g. no CUDA platform, or out of memory at the largest N: keep the rest
                msg = f"{type(e).__name__}: {e}"
                if args.platform not in names:
                    mine = [f for f in failures if f"libOpenMM{args.platform}." in f]
                    msg += (" | its plugin failed to load: " + " | ".join(mine) if mine else
                            f" | no libOpenMM{args.platform}.so among the plugins (for CUDA: is openmm-cuda-13 installed?)")
                point = {"n_atoms": n, "precision": precision, "platform": args.platform,
                         "neighbour_format": f"OpenMM {args.platform}" + (f" {precision}" if precision else ""),
                         "steps_per_call": args.steps, "error": msg[:2000]}
                print(json.dumps(point), flush=True)
            results["points"].append(point)
            with open(args.out, "w") as f:  # rewritten after every point, so a kill keeps the finished ones
                json.dump(results, f, indent=1, allow_nan=False)
    if results["device"] == "unknown":  # no context came up: the card's name as the driver gives it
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
