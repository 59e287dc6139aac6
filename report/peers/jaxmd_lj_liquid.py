"""A jax-md peer of atoms-bench's lj-liquid: whole velocity-Verlet NVE steps of the LAMMPS in.lj scene.

Reduced units (epsilon = sigma = mass = 1), an fcc lattice at number density 0.8442 in a periodic
cube (N = 4 k^3), initial temperature 1.44 (rescaled exactly, zero total momentum), dt = 0.005,
cutoff 2.5 and neighbour skin 0.3 (jax-md's dr_threshold: the list is rebuilt from a cell list once
an atom has moved more than skin / 2). Pair term: jax_md.energy.lennard_jones_neighbor_list with its
default r_onset = 2.0, i.e. the LJ energy times a smooth switch to zero between r_onset and r_cutoff
(LAMMPS truncates at 2.5, unshifted); forces by jax.grad; float32 throughout (jax's default).
Neighbour list format: Dense, jax_md.partition.neighbor_list's default (lennard_jones_neighbor_list's
own default is OrderedSparse); JAXMD_FORMATS=Dense,Sparse,OrderedSparse times several.

    python3 report/peers/jaxmd_lj_liquid.py OUT.json N [N ...]     (N: 32000, 2^20, ...)

N is rounded to the nearest 4 k^3 (2^20 = 4 * 64^3). One call is K = 100 steps in a
jax.lax.fori_loop inside one jit, with nbrs.update(position) every step as jax-md advises; a call
that overflowed the neighbour or cell list is redone, untimed, with a larger list. Writes, per N,
the median wall time of one call (block_until_ready) over >= 3 calls (more until ~5 s), atom-steps
per second, the relative total-energy change over the timed calls and the final temperature (3N dof).

Stubbed: e3nn_jax. `import jax_md` (0.2.29) reaches jax_md.nn (NequIP, GNoME, MACE potentials),
which imports e3nn_jax (and that, sympy); the LJ path uses none of it, so where e3nn_jax is not
installed a fake module whose every name is an inert placeholder class stands in for it. jraph and
ml_collections, also imported by jax_md, come as wheels (.whl/); pymatgen is never imported.
"""
import importlib.metadata
import importlib.util
import json
import os
import statistics
import sys
import time
import types
import warnings

if importlib.util.find_spec("e3nn_jax") is None:  # the stub of the docstring
    class _Inert:  # any e3nn_jax name: callable, subclassable, and every attribute another _Inert
        def __init__(self, *args, **kwargs): pass
        def __call__(self, *args, **kwargs): return _Inert()
        def __getattr__(self, name): return _Inert()

    def _any_name(attr):  # a module-level __getattr__ (PEP 562)
        if attr.startswith("__"):
            raise AttributeError(attr)
        return _Inert

    for _name in ("e3nn_jax", "e3nn_jax.legacy", "e3nn_jax.utils"):
        sys.modules[_name] = types.ModuleType(_name)
        sys.modules[_name].__getattr__ = _any_name

# jax-md's high_precision_sum asks for float64, which jax (x64 off) truncates to float32 with a warning.
warnings.filterwarnings("ignore", message="Explicitly requested dtype float64")
import jax
import jax.numpy as jnp
import numpy as np
from jax_md import energy, partition, quantity, simulate, space

from peer_common import atom_count, beside, finite, host_name

DENSITY, T0, DT, R_CUT, R_ONSET, SKIN, STEPS, MIN_CALLS, BUDGET_S = 0.8442, 1.44, 0.005, 2.5, 2.0, 0.3, 100, 3, 5.0



def parse_size(text):
    n = atom_count(text)
    k = max(1, round((n / 4) ** (1 / 3)))
    return k, 4 * k ** 3


def fcc(k):
    """LAMMPS `lattice fcc 0.8442` + `region box block 0 k 0 k 0 k`: 4 k^3 sites and the box side."""
    a = (4 / DENSITY) ** (1 / 3)
    cells = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    return jnp.asarray(((cells + basis) * a).reshape(-1, 3), jnp.float32), k * a


def run_point(k, n, fmt_name):
    pos, side = fcc(k)
    displacement, shift = space.periodic(side)
    fmt = getattr(partition.NeighborListFormat, fmt_name)
    neighbor_fn, energy_fn = energy.lennard_jones_neighbor_list(
        displacement, side, r_cutoff=R_CUT, r_onset=R_ONSET, dr_threshold=SKIN, format=fmt)
    init_fn, step_fn = simulate.nve(energy_fn, shift, dt=DT)
    nbrs = neighbor_fn.allocate(pos)
    state = init_fn(jax.random.PRNGKey(87287), pos, kT=T0, neighbor=nbrs)
    # Rescale the (already zero-mean) Maxwell-Boltzmann momenta to exactly T0, as LAMMPS does.
    scale = jnp.sqrt(T0 / quantity.temperature(momentum=state.momentum, mass=state.mass))
    state = state.set(momentum=state.momentum * scale)

    @jax.jit
    def call(state, nbrs):  # K whole steps: neighbour check / rebuild, then one velocity-Verlet step.
        def body(_, carry):
            state, nbrs = carry
            nbrs = nbrs.update(state.position)
            return step_fn(state, neighbor=nbrs), nbrs
        return jax.lax.fori_loop(0, STEPS, body, (state, nbrs))

    total_energy = jax.jit(lambda state, nbrs: energy_fn(state.position, neighbor=nbrs)
                           + quantity.kinetic_energy(momentum=state.momentum, mass=state.mass))

    reallocations = 0

    def advance(state, nbrs):  # one call; after an overflow, reallocate and redo it (from `state`)
        nonlocal reallocations
        extra = 0
        while True:
            new_state, new_nbrs = jax.block_until_ready(call(state, nbrs))
            if not bool(new_nbrs.did_buffer_overflow):
                return new_state, new_nbrs, extra == 0
            # Size the list on the (liquid) positions the overflowed call reached, with growing spare
            # room per atom; the redone call's first update rebuilds it at `state`'s positions.
            reallocations, extra = reallocations + 1, extra + 8
            nbrs = neighbor_fn.allocate(new_state.position, extra_capacity=extra)

    t0 = time.perf_counter()
    state, nbrs, _ = advance(state, nbrs)  # compile + the first K steps (the fcc lattice melts)
    first_call_s = time.perf_counter() - t0
    e_start = float(total_energy(state, nbrs))
    times, t_begin = [], time.perf_counter()
    while len(times) < MIN_CALLS or time.perf_counter() - t_begin < BUDGET_S:
        t0 = time.perf_counter()
        state, nbrs, clean = advance(state, nbrs)
        if clean:  # a call that needed a reallocation (and a recompile) is not timed
            times.append(time.perf_counter() - t0)
    e_end = float(total_energy(state, nbrs))
    median_s = statistics.median(times)
    return {
        "n_atoms": n, "lattice_k": k, "box_side": side, "steps_per_call": STEPS,
        "median_s": median_s, "calls": len(times), "atom_steps_per_s": n * STEPS / median_s,
        "neighbour_format": fmt_name, "max_occupancy": nbrs.max_occupancy,
        "reallocations": reallocations, "first_call_s": first_call_s,
        "energy_drift": finite((e_end - e_start) / abs(e_start)) if e_start else None,
        "energy_per_atom": finite(e_end / n),
        "temperature": finite(float(quantity.temperature(momentum=state.momentum, mass=state.mass))),
    }


def main():
    out_path = sys.argv[1]
    sizes = [parse_size(a) for a in sys.argv[2:]] or [parse_size("32000"), parse_size("2^20")]
    formats = os.environ.get("JAXMD_FORMATS", "Dense").split(",")
    results = {
        "peer": "jax-md-lj-liquid",
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "hostname": host_name(),
        "beside": beside(),
        "device": str(jax.devices()[0].device_kind), "platform": jax.devices()[0].platform,
        "about": __doc__.strip().splitlines()[0],
        "jax": jax.__version__, "jaxlib": importlib.metadata.version("jaxlib"),
        "jax_md": importlib.metadata.version("jax-md"),
        "scene": {"density": DENSITY, "temperature_0": T0, "dt": DT, "r_cutoff": R_CUT, "r_onset": R_ONSET,
                  "cutoff_style": "jax-md smooth switch of E from r_onset to r_cutoff (LAMMPS: truncated)",
                  "skin": SKIN, "dtype": str(jnp.zeros(()).dtype)},
        "points": [],
    }
    for k, n in sizes:
        for fmt_name in formats:
            try:
                point = run_point(k, n, fmt_name)
            except Exception as e:  # e.g. out of GPU memory at the largest N: keep the rest
                point = {"n_atoms": n, "neighbour_format": fmt_name, "error": f"{type(e).__name__}: {e}"[:2000]}
            jax.clear_caches()
            results["points"].append(point)
            print(json.dumps(point), flush=True)
            with open(out_path, "w") as f:  # rewritten after every point, so a kill keeps the finished ones
                json.dump(results, f, indent=1, allow_nan=False)


if __name__ == "__main__":
    main()
