#!/usr/bin/python3
"""The stress state the cylinder meets: the friction its flow mobilises, the far bed's K.

Reads a case's coarse-grained fields (fields.h5: the steady window's stress and velocity,
averaged over y) and its summary.json (the cylinder's axis and D), and gives two numbers.

mu flow: where a granular material yields, its stress ratio mu = |tau| / P is its friction
(mu(I) in the quasi-static limit), the quantity that sets a body's drag and lift in a
frictional medium:

    mu_flow = sum(gamma * mu) / sum(gamma)   over the cells with 0.6 D < r < 3 D and phi > 0.3

with, per cell, mu = sqrt(J2) / P (J2 = s:s / 2 of the deviatoric stress s, P = tr(sigma) / 3,
compression positive) and gamma the in-plane shear rate of the mean velocity (u, w),
sqrt((du/dx - dw/dz)^2 + (du/dz + dw/dx)^2), central differences. Weighting by the shear rate
counts the cells that flow and not those carried past rigidly; r > 0.6 D and phi > 0.3 leave
out the cells the cylinder's surface cuts, r < 3 D the far bed, where the bed barely shears.
Measured on the gap study's 12 D lid cases it changes by under 0.01 between 2 D and 4 D.

K far: the bed's lateral stress coefficient away from the cylinder at its depth,

    K_far = sum(sigma_xx) / sum(sigma_zz)   over the cells with |x - cx| > 6 D, |z - cz| < 2 D
                                            and phi > 0.3

the horizontal stress the bed carries against the vertical one that P0 measures (a bed at rest
after pouring holds K of about 1 - sin(phi); one pushed horizontally up to its passive value).

    bed_stress.py CASE_DIR...    # mu flow and K far per case folder (fields.h5, summary.json)

Exit status: 0, or 2 when a folder's fields cannot give them (named on stderr).
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import plot_run  # noqa: E402  (the fields reader: layout, shape and coordinate checks)

INNER, OUTER = 0.6, 3.0   # mu flow: the annulus about the axis, in D
FAR_X, FAR_Z = 6.0, 2.0   # K far: beyond FAR_X D of the axis along x, within FAR_Z D of its height
MIN_PHI = 0.3             # cells at least this full of grains


class NoBedStress(Exception):
    """A case whose fields cannot give mu flow or K far (says why)."""


def stress_ratio(stress):
    """mu = sqrt(J2) / P per cell from the components xx, yy, zz, xy, xz, yz (last axis)."""
    np = plot_run.np
    normal = stress[..., :3]
    p = normal.sum(axis=-1) / 3.0
    dev = normal - p[..., None]
    j2 = 0.5 * (dev ** 2).sum(axis=-1) + (stress[..., 3:] ** 2).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(p > 0, np.sqrt(j2) / p, np.nan)


def shear_rate(x, z, u, w):
    """The in-plane shear rate of the velocity (u, w) on the grid [iz, ix]."""
    np = plot_run.np
    du_dz, du_dx = np.gradient(u, z, x)
    dw_dz, dw_dx = np.gradient(w, z, x)
    return np.hypot(du_dx - dw_dz, du_dz + dw_dx)


def read_case(case_dir):
    """The case's y-averaged fields and its grid's X, Z about the axis in units of D."""
    np = plot_run.np
    try:
        with open(os.path.join(case_dir, "summary.json"), encoding="utf-8") as fh:
            summary = json.load(fh)
        f = plot_run.read_fields(os.path.join(case_dir, "fields.h5"))
    except (OSError, ValueError, plot_run.InputError) as exc:
        raise NoBedStress(str(exc))
    try:
        D = float(summary["cylinder_diameter_m"])
        cx, cz = float(summary["cylinder_center_x_m"]), float(summary["cylinder_center_z_m"])
    except (KeyError, TypeError, ValueError):
        raise NoBedStress("summary.json lacks the cylinder's position or diameter")
    if f["stress"] is None or f["velocity"] is None or f["solid_fraction"] is None:
        raise NoBedStress("fields.h5 lacks stress, velocity or solid_fraction")
    X, Z = np.meshgrid((f["x"] - cx) / D, (f["z"] - cz) / D)
    return f, D, X, Z


def flow_friction(case):
    """mu flow of a case read by read_case; raises NoBedStress saying why it cannot."""
    np = plot_run.np
    f, D, X, Z = case
    r = np.hypot(X, Z)
    mu = stress_ratio(f["stress"])
    gamma = shear_rate(f["x"], f["z"], f["velocity"][..., 0], f["velocity"][..., 2])
    cells = ((r > INNER) & (r < OUTER) & (f["solid_fraction"] > MIN_PHI) & np.isfinite(mu)
             & np.isfinite(gamma))
    weight = gamma[cells].sum()
    speed = np.nanmax(np.abs(f["velocity"]))   # a rigid motion's differences are round-off
    if not weight > 1e-9 * speed / D * max(cells.sum(), 1):
        raise NoBedStress("no cell within %g-%g D of the axis shears" % (INNER, OUTER))
    return float((gamma[cells] * mu[cells]).sum() / weight)


def lateral_stress_ratio(case):
    """K far of a case read by read_case; raises NoBedStress saying why it cannot."""
    np = plot_run.np
    f, _, X, Z = case
    sxx, szz = f["stress"][..., 0], f["stress"][..., 2]
    cells = ((np.abs(X) > FAR_X) & (np.abs(Z) < FAR_Z) & (f["solid_fraction"] > MIN_PHI)
             & np.isfinite(sxx) & np.isfinite(szz))
    vertical = szz[cells].sum()
    if not vertical > 0:
        raise NoBedStress("no loaded cell %g D or more from the axis along x" % FAR_X)
    return float(sxx[cells].sum() / vertical)


def bed_stress(case_dir):
    """(mu flow, K far) of a case folder, its fields read once; raises NoBedStress."""
    case = read_case(case_dir)
    return flow_friction(case), lateral_stress_ratio(case)


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    status = 0
    for case_dir in argv:
        try:
            print("%s\tmu_flow %.4f\tK_far %.4f" % ((case_dir,) + bed_stress(case_dir)))
        except NoBedStress as exc:
            print("bed_stress: %s: %s" % (case_dir, exc), file=sys.stderr)
            status = 2
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
