#!/usr/bin/env python3
"""Renumbers the atoms of an atoms-bench .conf scene by cell: the same atoms, positions and
speeds, in the order of cubic cells of side WIDTH (z, then y, then x), as a grid's sort would
place them. The physics file beside it (.toml) is copied with the new name.

    python3 renumber_by_cell.py IN.conf OUT.conf WIDTH
"""
import shutil
import sys
from pathlib import Path


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    src, dst, width = Path(sys.argv[1]), Path(sys.argv[2]), float(sys.argv[3])
    if not width > 0:
        print(f"WIDTH must be > 0, not {sys.argv[3]}", file=sys.stderr)
        return 2
    lines = src.read_text().splitlines()
    n = int(lines[0])
    lows = [float(lines[1 + c].split()[0]) for c in range(3)]
    head, atoms = lines[:5], lines[5:5 + n]
    if len(atoms) != n:
        print(f"{src}: header says {n} atoms, the file has {len(atoms)}", file=sys.stderr)
        return 2

    def cell(line: str) -> tuple:
        x, y, z = (float(v) for v in line.split()[:3])
        return tuple(int((p - lo) // width) for p, lo in zip((z, y, x), lows[::-1]))

    atoms.sort(key=cell)
    dst.write_text("\n".join(head + atoms + lines[5 + n:]) + "\n")
    physics = src.with_suffix(".toml")
    if physics.exists():
        shutil.copyfile(physics, dst.with_suffix(".toml"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
