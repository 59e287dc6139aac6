"""What every peer script of report/peers/ writes alike: the host's name as atoms-bench records
it, the atoms-bench documents of the same device call (PEER_BESIDE), sizes given as atoms-bench
takes them (2^20 or 1048576), and JSON without NaN (the report refuses it)."""
import math
import os
import socket

# LAMMPS in.lj: `lattice fcc 0.8442` and `velocity all create 1.44`.
IN_LJ_DENSITY, IN_LJ_T0 = 0.8442, 1.44


def host_name():
    """/etc/hostname, as atoms-bench reads it, else the system's name."""
    try:
        with open("/etc/hostname") as f:
            name = f.read().strip()
        if name:
            return name
    except OSError:
        pass
    return socket.gethostname()


def beside():
    """The atoms-bench documents written in the same device call (the recipe sets PEER_BESIDE),
    which the report sets the peer against."""
    return [d for d in os.environ.get("PEER_BESIDE", "").split(",") if d]


def atom_count(text):
    """An atom count: `2^K` or a plain integer."""
    base, _, exp = text.partition("^")
    return int(base) ** int(exp) if exp else int(text)


def finite(x):
    """x, or None where it is not a finite number."""
    return x if isinstance(x, (int, float)) and math.isfinite(x) else None


def parse_size(text):
    """(k, 4 k^3): the fcc lattice of k^3 cells nearest to the atom count `text`."""
    n = atom_count(text)
    k = max(1, round((n / 4) ** (1 / 3)))
    return k, 4 * k ** 3


def fcc(k, density=IN_LJ_DENSITY):
    """LAMMPS `lattice fcc DENSITY` + `region box block 0 k 0 k 0 k`: 4 k^3 sites (float64) and the side."""
    import numpy as np
    a = (4 / density) ** (1 / 3)
    cells = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    return ((cells + basis) * a).reshape(-1, 3), k * a


def velocities(n, seed, t0=IN_LJ_T0):
    """Gaussian, zero total momentum, T = sum(v^2) / (3 (N - 1)) = t0 exactly (m = 1), float64."""
    import numpy as np
    v = np.random.default_rng(seed).standard_normal((n, 3))
    for _ in range(2):  # the second pass takes off what rounding left of the first mean
        v -= v.mean(axis=0)
    return v * np.sqrt(t0 / ((v * v).sum() / (3 * (n - 1))))
