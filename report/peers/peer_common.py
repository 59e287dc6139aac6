"""What every peer script of report/peers/ writes alike: the host's name as atoms-bench records
it, the atoms-bench documents of the same device call (PEER_BESIDE), sizes given as atoms-bench
takes them (2^20 or 1048576), and JSON without NaN (the report refuses it)."""
import math
import os
import socket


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
