#!/usr/bin/python3
"""Convert a granlift particle CSV into a LAMMPS data file for atom_style sphere.

Input columns (header line, SI units):  id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density
Output: an `Atoms # sphere` section (atom-ID atom-type diameter density x y z) and a
`Velocities` section (atom-ID vx vy vz wx wy wz), all grains of type 1, numbers written with
Python's shortest round-trip repr so no precision is lost.

Box: periodic in x and y, so those bounds are the bench box, not the extent of the grains:
0 <= x < 0.06 m, 0 <= y < 0.015 m. The bench bed (`granlift bench-bed`, seed 1: 15,960
grains) fits it: its centres lie about one radius (0.75 mm) and more above the bottom wall at
z = 0 and below 0.0536 m (the free surface is near 0.054 m), so the default top of the box is
0.08 m. Every grain is checked against the box before writing.

Usage (stdlib only):
  /usr/bin/python3 csv_to_data.py [CSV] [DATA] [--xhi 0.06] [--yhi 0.015] [--zhi 0.08]
Defaults: CSV = bench-bed.csv, DATA = bench-bed.data, both beside this script (write the CSV with
`build/granlift bench-bed --out bench/lammps/bench-bed.csv`).
"""

import argparse
import csv
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_CSV = HERE / "bench-bed.csv"
DEFAULT_DATA = HERE / "bench-bed.data"
COLUMNS = ["id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "diameter", "density"]


def read_grains(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader)]
        if header != COLUMNS:
            sys.exit(f"{path}: header {header} is not {COLUMNS}")
        grains = []
        for lineno, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(COLUMNS):
                sys.exit(f"{path}:{lineno}: {len(row)} fields, expected {len(COLUMNS)}")
            vals = [float(v) for v in row]
            ident = int(vals[0])
            if ident != vals[0] or ident < 1:
                sys.exit(f"{path}:{lineno}: id {row[0]} is not a positive integer")
            grains.append((ident, vals[1:]))
    return grains


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", nargs="?", default=str(DEFAULT_CSV))
    ap.add_argument("data", nargs="?", default=str(DEFAULT_DATA))
    ap.add_argument("--xlo", type=float, default=0.0)
    ap.add_argument("--xhi", type=float, default=0.06)
    ap.add_argument("--ylo", type=float, default=0.0)
    ap.add_argument("--yhi", type=float, default=0.015)
    ap.add_argument("--zlo", type=float, default=0.0)
    ap.add_argument("--zhi", type=float, default=0.08)
    args = ap.parse_args()

    grains = read_grains(args.csv)
    if not grains:
        sys.exit(f"{args.csv}: no grains")
    ids = [g[0] for g in grains]
    if len(set(ids)) != len(ids):
        sys.exit(f"{args.csv}: duplicate ids")

    lo = (args.xlo, args.ylo, args.zlo)
    hi = (args.xhi, args.yhi, args.zhi)
    for ident, v in grains:
        x, diameter, density = v[0:3], v[9], v[10]
        for k in range(3):
            if not lo[k] <= x[k] < hi[k]:
                sys.exit(f"grain {ident}: {'xyz'[k]} = {x[k]} outside [{lo[k]}, {hi[k]})")
        if diameter <= 0.0 or density <= 0.0:
            sys.exit(f"grain {ident}: diameter {diameter}, density {density} must be > 0")
        # z is not periodic: a grain must not poke through the bottom wall or the top
        if x[2] - diameter / 2 < lo[2] - 0.1 * diameter or x[2] + diameter / 2 > hi[2]:
            sys.exit(f"grain {ident}: does not fit between zlo and zhi")

    grains.sort()
    with open(args.data, "w") as out:
        out.write(f"LAMMPS data file (atom_style sphere, units si) from {Path(args.csv).name}\n\n")
        out.write(f"{len(grains)} atoms\n1 atom types\n\n")
        out.write(f"{args.xlo!r} {args.xhi!r} xlo xhi\n")
        out.write(f"{args.ylo!r} {args.yhi!r} ylo yhi\n")
        out.write(f"{args.zlo!r} {args.zhi!r} zlo zhi\n\n")
        out.write("Atoms # sphere\n\n")
        for ident, v in grains:
            out.write(f"{ident} 1 {v[9]!r} {v[10]!r} {v[0]!r} {v[1]!r} {v[2]!r}\n")
        out.write("\nVelocities\n\n")
        for ident, v in grains:
            out.write(f"{ident} {v[3]!r} {v[4]!r} {v[5]!r} {v[6]!r} {v[7]!r} {v[8]!r}\n")

    def span(k):
        vals = [g[1][k] for g in grains]
        return f"[{min(vals):.6g}, {max(vals):.6g}]"

    print(f"wrote {args.data}: {len(grains)} atoms, box x [{args.xlo}, {args.xhi}) "
          f"y [{args.ylo}, {args.yhi}) z [{args.zlo}, {args.zhi}]; "
          f"grain centres x {span(0)} y {span(1)} z {span(2)}; "
          f"diameter {span(9)}, density {span(10)}")


if __name__ == "__main__":
    main()
