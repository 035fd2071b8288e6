#!/usr/bin/python3
"""Draw the figures of one granlift run folder.

Usage:  /usr/bin/python3 analysis/plot_run.py RUN_DIR [--figures-dir DIR] [--dpi N]

Reads, from RUN_DIR (see analysis/README.md for the exact contract):
  forces.csv          step,time_s,displacement_D,drag_N,lift_N,force_y_N,contacts
  summary.json        steady_window_D, drag_N, lift_N, drag_std_N, lift_std_N, Cd,
                      lift_over_buoyancy, mode, D_over_d, h_tilde_over_D, P0_Pa,
                      inertial_number, [cylinder_center_x_m, cylinder_center_z_m,
                      cylinder_diameter_m]
  stress_angular.csv  theta_rad,sigma_n_Pa,sigma_t_Pa,sigma_n_over_P0
  fields.h5           x, y, z (1-D cell centres, m); pressure, solid_fraction (nz,ny,nx);
                      velocity, velocity_grain_frame (nz,ny,nx,3); stress (nz,ny,nx,6)

Writes RUN_DIR/figures/{forces,stress_angular,fields}.png, each atomically (temporary file in
the same folder, then os.replace).  A figure whose input file is absent is skipped with a note.

Exit status: 0 when every figure whose input exists was written (possibly none);
2 when RUN_DIR does not exist or an input file is malformed (nothing is written then);
1 when a figure cannot be written; 3 when numpy or matplotlib cannot be imported.

Angle convention (physics.md section 1): theta = 0 faces upstream (-x side), theta = pi/2 points
down (-z); the outward normal is n = (-cos theta, 0, -sin theta).
"""

import argparse
import csv
import json
import math
import os
import sys

# The atomic writer shared with compare_runs.py (same folder, standard library only).
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_runs import atomic_write  # noqa: E402

try:
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle
except ImportError as exc:  # pragma: no cover - depends on the machine
    sys.stderr.write("plot_run: cannot import numpy/matplotlib (%s); install Debian's "
                     "python3-numpy and python3-matplotlib\n" % exc)
    sys.exit(3)

PROG = "plot_run"

FORCES_COLUMNS = ["step", "time_s", "displacement_D", "drag_N", "lift_N", "force_y_N",
                  "contacts"]
STRESS_COLUMNS = ["theta_rad", "sigma_n_Pa", "sigma_t_Pa", "sigma_n_over_P0"]
SUMMARY_FORCE_KEYS = ["steady_window_D", "drag_N", "lift_N", "drag_std_N", "lift_std_N"]
SUMMARY_TITLE_KEYS = ["mode", "D_over_d", "h_tilde_over_D", "inertial_number"]
CYLINDER_KEYS = ["cylinder_center_x_m", "cylinder_center_z_m", "cylinder_diameter_m"]

# Cells whose time-averaged solid fraction is below this are left blank in the field maps
# (above a free surface, inside the cylinder).
PHI_EMPTY = 0.05
MM = 1e3  # field maps are drawn in millimetres


class InputError(Exception):
    """An input file exists but does not follow the contract."""


def note(msg):
    print("%s: %s" % (PROG, msg))


# --------------------------------------------------------------------------------------------
# Readers
# --------------------------------------------------------------------------------------------

def read_csv_columns(path, required):
    """Return {column: float array} for the required columns of a CSV file with a header."""
    name = os.path.basename(path)
    try:
        with open(path, newline="") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("%s: cannot read (%s)" % (name, exc))
    if not lines:
        raise InputError("%s: empty file (expected a header line %s)" % (name, ",".join(required)))
    reader = csv.reader(lines)
    header = [h.strip() for h in next(reader)]
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError("%s: missing column%s %s (header is: %s)"
                         % (name, "s" if len(missing) > 1 else "", ", ".join(missing),
                            ",".join(header)))
    index = {c: header.index(c) for c in required}
    if len(lines) > 1:
        # Fast path (numpy's C parser); on any irregularity fall through to the row-by-row
        # reader below, which names the offending row.
        try:
            table = np.loadtxt(lines[1:], delimiter=",", ndmin=2,
                               usecols=[index[c] for c in required])
            if table.shape[0] == len(lines) - 1 and all(
                    ln.count(",") >= len(header) - 1 for ln in lines[1:]):
                return {c: table[:, i].copy() for i, c in enumerate(required)}
        except ValueError:
            pass
    data = {c: [] for c in required}
    for rowno, row in enumerate(reader, start=2):
        if len(row) < len(header):
            raise InputError("%s: data row %d has %d fields, the header has %d"
                             % (name, rowno, len(row), len(header)))
        for c in required:
            text = row[index[c]].strip()
            try:
                data[c].append(float(text))
            except ValueError:
                raise InputError("%s: data row %d, column %s: %r is not a number"
                                 % (name, rowno, c, text))
    if not data[required[0]]:
        raise InputError("%s: header only, no data rows" % name)
    return {c: np.asarray(v, dtype=float) for c, v in data.items()}


def read_summary(path):
    try:
        with open(path) as fh:
            summary = json.load(fh)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("summary.json: cannot read (%s)" % exc)
    except ValueError as exc:
        raise InputError("summary.json: not valid JSON (%s)" % exc)
    if not isinstance(summary, dict):
        raise InputError("summary.json: top level must be a JSON object")
    return summary


def summary_number(summary, key, required=True):
    """A finite-or-NaN float from summary.json; None when absent and not required."""
    if key not in summary or summary[key] is None:
        if required:
            raise InputError("summary.json: missing key %s" % key)
        return None
    value = summary[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError("summary.json: key %s must be a number, got %r" % (key, value))
    return float(value)


def _orient(name, arr, nx, ny, nz, ncomp, layout):
    """Return arr as (nz, ny, nx[, ncomp]) whatever its stored order."""
    tail = () if ncomp is None else (ncomp,)
    zyx = (nz, ny, nx) + tail
    xyz = (nx, ny, nz) + tail
    if layout == "xyz":
        if arr.shape != xyz:
            raise InputError("fields.h5: %s has shape %s, layout 'xyz' with the coordinate "
                             "lengths expects %s" % (name, arr.shape, xyz))
        return np.swapaxes(arr, 0, 2)
    if arr.shape == zyx:
        return arr
    if arr.shape == xyz and layout is None:
        return np.swapaxes(arr, 0, 2)
    raise InputError("fields.h5: %s has shape %s, expected %s (nz, ny, nx%s) or %s from the "
                     "lengths of z, y, x" % (name, arr.shape, zyx,
                                             "" if ncomp is None else ", %d" % ncomp, xyz))


def read_fields(path):
    """Read fields.h5 and return y-averaged 2-D maps indexed [iz, ix].

    Arrays may be stored (nz, ny, nx[, k]) (XDMF order, the default) or (nx, ny, nz[, k]);
    the order is found by comparing with the lengths of x, y, z.  When nx == nz the shapes
    cannot tell, and the file (or the dataset) may carry an attribute layout = "zyx" | "xyz";
    without it (nz, ny, nx) is assumed.
    """
    import h5py  # imported here so that a machine without h5py still draws the other figures

    try:
        fh = h5py.File(path, "r")
    except OSError as exc:
        raise InputError("fields.h5: cannot open as HDF5 (%s)" % exc)
    with fh:
        def layout_of(obj):
            value = obj.attrs.get("layout")
            if value is None:
                return None
            if isinstance(value, bytes):
                value = value.decode()
            value = str(value).strip().lower()
            if value not in ("zyx", "xyz"):
                raise InputError("fields.h5: attribute layout must be 'zyx' or 'xyz', got %r"
                                 % value)
            return value

        file_layout = layout_of(fh)
        coords = {}
        for axis in ("x", "y", "z"):
            if axis not in fh:
                raise InputError("fields.h5: missing dataset %s" % axis)
            c = np.asarray(fh[axis][()], dtype=float).ravel()
            if c.size == 0:
                raise InputError("fields.h5: dataset %s is empty" % axis)
            if axis != "y" and c.size > 1:
                steps = np.diff(c)
                if not (np.all(steps > 0) or np.all(steps < 0)):
                    raise InputError("fields.h5: coordinate %s is not strictly monotonic" % axis)
            coords[axis] = c
        nx, ny, nz = coords["x"].size, coords["y"].size, coords["z"].size
        if nx < 2 or nz < 2:
            raise InputError("fields.h5: need at least 2 cells along x and z (got nx=%d, nz=%d)"
                             % (nx, nz))

        def load(name, ncomp, required=True):
            if name not in fh:
                if required:
                    raise InputError("fields.h5: missing dataset %s" % name)
                return None
            ds = fh[name]
            layout = layout_of(ds) or file_layout
            arr = np.asarray(ds[()], dtype=float)
            arr = _orient(name, arr, nx, ny, nz, ncomp, layout)
            # y-average (axis 1); cells that are NaN everywhere along y stay NaN
            with np.errstate(invalid="ignore"):
                if np.isnan(arr).any():
                    import warnings
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        return np.nanmean(arr, axis=1)
                return arr.mean(axis=1)

        fields = {
            "x": coords["x"], "z": coords["z"],
            "pressure": load("pressure", None),
            "velocity_grain_frame": load("velocity_grain_frame", 3),
            "solid_fraction": load("solid_fraction", None, required=False),
            "velocity": load("velocity", 3, required=False),   # the cylinder's frame
            "stress": load("stress", 6, required=False),       # xx, yy, zz, xy, xz, yz
            "far_field_vx": fh.attrs.get("far_field_vx"),      # U0: grain frame = v - U0 x
        }
    return fields


# --------------------------------------------------------------------------------------------
# Drawing helpers
# --------------------------------------------------------------------------------------------

def save_atomic(fig, path, dpi):
    try:
        atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi))
    finally:
        plt.close(fig)


def fmt_num(value, fmt):
    if value is None:
        return "?"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    return fmt % value


def run_title(summary):
    if summary is None:
        return "granlift run"
    mode = summary.get("mode")
    D_over_d = summary.get("D_over_d")
    h = summary.get("h_tilde_over_D")
    inertial = summary.get("inertial_number")

    def num(v, fmt):
        return fmt_num(float(v), fmt) if isinstance(v, (int, float)) and not isinstance(v, bool) \
            else "?"

    return ("mode = %s,  D/d = %s,  h\u0303/D = %s,  I = %s"
            % (mode if isinstance(mode, str) else "?", num(D_over_d, "%.3g"),
               num(h, "%.3g"), num(inertial, "%.2g")))


# --------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------

def envelope(x, y, max_points=20000):
    """Decimate a long series for drawing, keeping each bucket's minimum and maximum so that
    the drawn band of fluctuations is the true one."""
    n = x.size
    if n <= max_points:
        return x, y
    k = int(math.ceil(2.0 * n / max_points))
    m = n // k
    xb = x[:m * k].reshape(m, k)
    yb = y[:m * k].reshape(m, k)
    imin = np.nanargmin(np.where(np.isnan(yb), np.inf, yb), axis=1)
    imax = np.nanargmax(np.where(np.isnan(yb), -np.inf, yb), axis=1)
    first = np.minimum(imin, imax)
    second = np.maximum(imin, imax)
    rows = np.arange(m)
    px = np.column_stack([xb[rows, first], xb[rows, second]]).ravel()
    py = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return np.append(px, x[m * k:]), np.append(py, y[m * k:])


def plot_forces(forces, summary, path, dpi):
    disp = forces["displacement_D"]
    order = np.argsort(disp, kind="stable")
    disp = disp[order]
    series = [("drag_N", "drag", "C0"), ("lift_N", "lift", "C3")]
    window = None
    if summary is not None:
        window = summary_number(summary, "steady_window_D")
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 6.5), constrained_layout=True)
    xmin = float(np.nanmin(disp))
    xmax = float(np.nanmax(disp))
    for ax, (key, label, colour) in zip(axes, series):
        values = forces[key][order]
        px, py = envelope(disp, values)
        ax.plot(px, py, color=colour, lw=0.8, label=label, zorder=2)
        ax.axhline(0.0, color="0.45", lw=0.6, zorder=1)
        if summary is not None:
            mean = summary_number(summary, key)
            std = summary_number(summary, key.replace("_N", "_std_N"))
            if window is not None and math.isfinite(window):
                lo = window
                ax.axvspan(lo, max(xmax, lo), color="0.85", zorder=0,
                           label="steady window (x \u2265 %.3g D)" % lo)
            else:
                lo = xmin
                if key == "drag_N":
                    note("forces: steady_window_D is not finite; window not shaded")
            extra = ""
            if key == "drag_N" and isinstance(summary.get("Cd"), (int, float)):
                extra = ",  Cd = %.3g" % summary["Cd"]
            if key == "lift_N" and isinstance(summary.get("lift_over_buoyancy"), (int, float)):
                extra = ",  %.3g \u00d7 buoyancy" % summary["lift_over_buoyancy"]
            ax.hlines(mean, lo, max(xmax, lo), colors="k", lw=1.6, zorder=3,
                      label="mean = %s N%s" % (fmt_num(mean, "%.4g"), extra))
            ax.hlines([mean - std, mean + std], lo, max(xmax, lo), colors="k", lw=1.0, zorder=3,
                      linestyles="--", label="mean \u00b1 std (std = %s N)" % fmt_num(std, "%.3g"))
        ax.set_ylabel("%s force (N)" % label)
        ax.legend(loc="best", fontsize=8, framealpha=0.85)
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("bed displacement / D")
    axes[-1].set_xlim(xmin, xmax if xmax > xmin else xmin + 1.0)
    fig.suptitle("Forces on the cylinder \u2014 " + run_title(summary), fontsize=11)
    save_atomic(fig, path, dpi)


def plot_stress(stress, summary, path, dpi):
    theta = np.mod(stress["theta_rad"], 2.0 * np.pi)
    order = np.argsort(theta, kind="stable")
    theta = theta[order]
    sn_pa = stress["sigma_n_Pa"][order]
    st_pa = stress["sigma_t_Pa"][order]
    sn_p0 = stress["sigma_n_over_P0"][order]

    p0 = summary_number(summary, "P0_Pa", required=False) if summary is not None else None
    if p0 is None or not p0 > 0:
        ok = np.isfinite(sn_pa) & np.isfinite(sn_p0) & (np.abs(sn_p0) > 1e-12)
        p0 = float(np.median(sn_pa[ok] / sn_p0[ok])) if ok.any() else None
        if p0 is not None and p0 > 0:
            note("stress_angular: P0 not in summary.json, using sigma_n_Pa/sigma_n_over_P0 "
                 "= %.4g Pa" % p0)
        else:
            p0 = None
    else:
        ok = np.isfinite(sn_pa) & np.isfinite(sn_p0)
        if ok.any():
            dev = np.max(np.abs(sn_pa[ok] / p0 - sn_p0[ok]))
            scale = max(1.0, float(np.max(np.abs(sn_p0[ok]))))
            if dev > 0.01 * scale:
                note("warning: stress_angular.csv sigma_n_over_P0 differs from sigma_n_Pa/P0_Pa "
                     "(summary.json) by up to %.3g" % dev)

    def closed(values):
        # periodic closure so that the curve spans 0..2pi
        if theta.size < 2:
            return theta, values
        return (np.concatenate(([theta[-1] - 2 * np.pi], theta, [theta[0] + 2 * np.pi])),
                np.concatenate(([values[-1]], values, [values[0]])))

    fig, (ax, ins) = plt.subplots(1, 2, figsize=(11, 5.5), constrained_layout=True,
                                  gridspec_kw=dict(width_ratios=[5, 1.25]))
    ax.axvspan(0, np.pi / 2, color="C0", alpha=0.07, lw=0,
               label="bottom front quarter (0 < \u03b8 < \u03c0/2)")
    ax.axvspan(3 * np.pi / 2, 2 * np.pi, color="C1", alpha=0.07, lw=0,
               label="top front quarter (3\u03c0/2 < \u03b8 < 2\u03c0)")
    tn, vn = closed(sn_p0)
    ax.plot(tn, vn, color="k", lw=2.2, label=r"$\sigma_n/P_0$ (normal)")
    if p0 is not None:
        tt, vt = closed(st_pa / p0)
        ax.plot(tt, vt, color="0.55", lw=1.0, label=r"$\sigma_t/P_0$ (tangential)")
    else:
        note("stress_angular: no P0 available (summary.json P0_Pa absent, sigma_n all zero); "
             "sigma_t/P0 not drawn")
    ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
    ax.set_xlim(0.0, 2.0 * np.pi)
    ax.set_xticks([0, np.pi / 2, np.pi, 3 * np.pi / 2, 2 * np.pi])
    ax.set_xticklabels(["0\nfront (upstream, \u2212x)", "\u03c0/2\nbottom (\u2212z)",
                        "\u03c0\nrear (+x)", "3\u03c0/2\ntop (+z)", "2\u03c0\nfront"])
    ax.set_xlabel(r"$\theta$ (rad)")
    ax.set_ylabel(r"stress on the cylinder / $P_0$  ($P_0 = \rho g \tilde h$"
                  + (" = %.4g Pa)" % p0 if p0 is not None else ")"))
    ax.grid(True, lw=0.3, alpha=0.6)

    text = []
    mode = summary.get("mode") if summary is not None else None
    if mode == "lid_no_gravity" and theta.size >= 2:
        # Eq. (4): predicted lift over buoyancy = (1/pi) * integral of sigma~n sin^2(theta)
        # (periodic trapezoid over exactly one turn: theta_0 .. theta_0 + 2 pi)
        tp = np.append(theta, theta[0] + 2 * np.pi)
        vp = np.append(sn_p0, sn_p0[0])
        pred = np.trapz(vp * np.sin(tp) ** 2, tp) / np.pi
        note("stress_angular: Eq. (4) lift/buoyancy predicted from this g = 0 profile = %.4g"
             % pred)
        text.append("Eq. (4) prediction from this g = 0 profile:\nlift/buoyancy = %.3g" % pred)
    if text:
        ins.text(0.5, 0.02, "\n".join(text), transform=ins.transAxes, va="bottom",
                 ha="center", fontsize=8, bbox=dict(boxstyle="round", fc="white", ec="0.7"))
    ax.legend(loc="upper center", fontsize=9, framealpha=0.85)

    # Schematic of the angle convention (physics.md section 1): n(theta) = (-cos, -sin) in (x, z).
    ins.axis("off")
    ins.set_title("angle convention", fontsize=9)
    ins.add_patch(Circle((0, 0), 1.0, fc="0.9", ec="k", lw=1.2))
    for th, lab, dx, dy, ha, va in ((0.0, "0", -1.12, 0.0, "right", "center"),
                                    (np.pi / 2, "\u03c0/2", 0.0, -1.12, "center", "top"),
                                    (np.pi, "\u03c0", 1.12, 0.0, "left", "center"),
                                    (3 * np.pi / 2, "3\u03c0/2", 0.0, 1.12, "center", "bottom")):
        ins.plot([-np.cos(th)], [-np.sin(th)], "ko", ms=4)
        ins.text(dx, dy, lab, ha=ha, va=va, fontsize=9)
    arc = np.linspace(0.2, np.pi / 2 - 0.2, 20)
    ins.plot(-0.62 * np.cos(arc), -0.62 * np.sin(arc), color="C0", lw=1.2)
    ins.annotate("", xy=(-0.62 * np.cos(arc[-1]), -0.62 * np.sin(arc[-1])),
                 xytext=(-0.62 * np.cos(arc[-4]), -0.62 * np.sin(arc[-4])),
                 arrowprops=dict(arrowstyle="-|>", color="C0", lw=1.2))
    ins.text(-0.15, 0.15, "\u03b8", color="C0", fontsize=10, ha="center", va="center")
    for zz in (-0.6, 0.0, 0.6):
        ins.annotate("", xy=(-1.55, zz + 1.9), xytext=(-2.25, zz + 1.9),
                     arrowprops=dict(arrowstyle="->", color="0.35", lw=1.0))
    ins.text(-1.9, 2.75, "grains (+x)", ha="center", va="bottom", fontsize=8, color="0.35")
    ins.annotate("", xy=(1.5, 1.6), xytext=(0.9, 1.6), arrowprops=dict(arrowstyle="->", lw=0.8))
    ins.annotate("", xy=(0.9, 2.2), xytext=(0.9, 1.6), arrowprops=dict(arrowstyle="->", lw=0.8))
    ins.text(1.55, 1.6, "x", va="center", fontsize=8)
    ins.text(0.9, 2.25, "z", ha="center", va="bottom", fontsize=8)
    ins.set_xlim(-2.4, 1.9)
    ins.set_ylim(-4.2, 3.2)
    ins.set_aspect("equal", adjustable="box")

    fig.suptitle("Angular stress on the cylinder \u2014 " + run_title(summary), fontsize=11)
    save_atomic(fig, path, dpi)


def _uniform(coord, maps):
    """Make coord increasing and uniformly spaced (streamplot needs it), resampling maps."""
    if coord[0] > coord[-1]:
        coord = coord[::-1]
        maps = [m[..., ::-1] if m is not None else None for m in maps]
    steps = np.diff(coord)   # strictly positive: read_fields checked monotonicity
    if np.allclose(steps, steps.mean(), rtol=1e-4, atol=0):
        return coord, maps
    regular = np.linspace(coord[0], coord[-1], coord.size)
    out = []
    for m in maps:
        if m is None:
            out.append(None)
            continue
        flat = m.reshape(-1, m.shape[-1])
        res = np.array([np.interp(regular, coord, row) for row in flat])
        out.append(res.reshape(m.shape[:-1] + (regular.size,)))
    return regular, out


def plot_fields(fields, summary, path, dpi):
    x, z = fields["x"], fields["z"]
    pressure = fields["pressure"]                     # (nz, nx)
    vel = fields["velocity_grain_frame"]              # (nz, nx, 3)
    phi = fields["solid_fraction"]                    # (nz, nx) or None
    vx, vy, vz = vel[..., 0], vel[..., 1], vel[..., 2]

    # Make both axes increasing and uniform; work on [iz, ix] maps.
    x, (pressure, vx, vy, vz, phi) = _uniform(x, [pressure, vx, vy, vz, phi])
    zt, maps_t = _uniform(z, [m.T if m is not None else None for m in (pressure, vx, vy, vz, phi)])
    z = zt
    pressure, vx, vy, vz, phi = [m.T if m is not None else None for m in maps_t]

    mask = ~np.isfinite(pressure) | ~np.isfinite(vx) | ~np.isfinite(vz)
    if phi is not None:
        mask |= ~(phi >= PHI_EMPTY)

    cyl = None
    in_cyl = np.zeros_like(mask)
    if summary is not None and all(k in summary for k in CYLINDER_KEYS):
        cx, cz, dia = (summary_number(summary, k) for k in CYLINDER_KEYS)
        if dia > 0:
            cyl = (cx, cz, dia)
            X, Z = np.meshgrid(x, z)
            in_cyl = (X - cx) ** 2 + (Z - cz) ** 2 < (0.5 * dia) ** 2
    elif summary is not None and any(k in summary for k in CYLINDER_KEYS):
        note("fields: summary.json has only some of %s; cylinder not drawn"
             % ", ".join(CYLINDER_KEYS))

    speed = np.sqrt(vx ** 2 + vy ** 2 + vz ** 2)
    p_m = np.ma.masked_array(pressure, mask)
    s_m = np.ma.masked_array(speed, mask)
    # Colour maps hide only cells without grains; streamlines also stay out of the cylinder.
    smask = mask | in_cyl
    u_m = np.ma.masked_array(np.where(smask, 0.0, vx), smask)
    w_m = np.ma.masked_array(np.where(smask, 0.0, vz), smask)

    xs, zs = x * MM, z * MM
    dx = (xs[1] - xs[0]) / 2.0
    dz = (zs[1] - zs[0]) / 2.0
    extent = (xs[0] - dx, xs[-1] + dx, zs[0] - dz, zs[-1] + dz)
    width = extent[1] - extent[0]
    height = extent[3] - extent[2]
    aspect = height / width if width > 0 else 1.0
    panel_w = 6.2
    fig, axes = plt.subplots(1, 2, figsize=(2 * panel_w + 1.0,
                                            min(max(panel_w * aspect + 1.3, 3.2), 11)),
                             constrained_layout=True)

    cmap_p = plt.get_cmap("viridis").copy()
    cmap_p.set_bad("0.88")
    im = axes[0].imshow(p_m, origin="lower", extent=extent, cmap=cmap_p,
                        interpolation="nearest", aspect="equal")
    cb = fig.colorbar(im, ax=axes[0], shrink=0.9)
    cb.set_label("pressure P = tr\u03c3/3 (Pa)")
    axes[0].set_title("Pressure (y-averaged)", fontsize=10)

    cmap_v = plt.get_cmap("magma").copy()
    cmap_v.set_bad("0.88")
    im2 = axes[1].imshow(s_m, origin="lower", extent=extent, cmap=cmap_v,
                         interpolation="nearest", aspect="equal")
    cb2 = fig.colorbar(im2, ax=axes[1], shrink=0.9)
    cb2.set_label("|v| in the far-field grain frame (m/s)")
    if np.ma.count(u_m) > 0 and np.any(np.abs(u_m) + np.abs(w_m) > 0):
        try:
            axes[1].streamplot(xs, zs, u_m, w_m, color="white", linewidth=0.6, density=1.3,
                               arrowsize=0.7)
        except ValueError as exc:
            note("fields: streamlines not drawn (%s)" % exc)
    axes[1].set_title("Velocity in the grain frame, with streamlines (x\u2013z)", fontsize=10)

    for ax in axes:
        if cyl is not None:
            cx, cz, dia = cyl
            ax.add_patch(Circle((cx * MM, cz * MM), 0.5 * dia * MM, fc="0.88", ec="k",
                                lw=1.0, zorder=5))
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_aspect("equal")
        ax.set_xlabel("x, flow direction (mm)")
        ax.set_ylabel("z, vertical (mm)")
    fig.suptitle("Coarse-grained fields \u2014 " + run_title(summary), fontsize=11)
    save_atomic(fig, path, dpi)


# --------------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------------

def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="plot_run.py",
        description="Draw forces.png, stress_angular.png and fields.png for a granlift run.")
    parser.add_argument("run_dir", metavar="RUN_DIR", help="output folder of `granlift run`")
    parser.add_argument("--figures-dir", metavar="DIR",
                        help="where to write the PNGs (default RUN_DIR/figures)")
    parser.add_argument("--dpi", type=int, default=130, help="PNG resolution (default 130)")
    args = parser.parse_args(argv)

    run_dir = args.run_dir
    if not os.path.isdir(run_dir):
        sys.stderr.write("%s: error: run folder %s does not exist or is not a folder\n"
                         % (PROG, run_dir))
        return 2
    fig_dir = args.figures_dir or os.path.join(run_dir, "figures")

    def have(name):
        return os.path.isfile(os.path.join(run_dir, name))

    # Read and check every input first, so that a malformed file writes nothing.
    errors = []
    summary = forces = stress = fields = None
    if have("summary.json"):
        try:
            summary = read_summary(os.path.join(run_dir, "summary.json"))
            for key in SUMMARY_FORCE_KEYS:
                summary_number(summary, key)
            missing = [k for k in SUMMARY_TITLE_KEYS if k not in summary]
            if missing:
                note("warning: summary.json lacks %s (shown as ? in titles)" % ", ".join(missing))
        except InputError as exc:
            errors.append(str(exc))
    if have("forces.csv"):
        try:
            forces = read_csv_columns(os.path.join(run_dir, "forces.csv"), FORCES_COLUMNS)
        except InputError as exc:
            errors.append(str(exc))
    if have("stress_angular.csv"):
        try:
            stress = read_csv_columns(os.path.join(run_dir, "stress_angular.csv"),
                                      STRESS_COLUMNS)
        except InputError as exc:
            errors.append(str(exc))
    skip_fields_reason = None
    if have("fields.h5"):
        try:
            import h5py  # noqa: F401
        except ImportError:
            skip_fields_reason = "h5py is not installed (Debian: python3-h5py)"
        else:
            try:
                fields = read_fields(os.path.join(run_dir, "fields.h5"))
            except InputError as exc:
                errors.append(str(exc))
    if summary is not None and fields is not None:
        try:
            if all(k in summary for k in CYLINDER_KEYS):
                for k in CYLINDER_KEYS:
                    summary_number(summary, k)
        except InputError as exc:
            errors.append(str(exc))
    if errors:
        for e in errors:
            sys.stderr.write("%s: error: %s\n" % (PROG, e))
        sys.stderr.write("%s: no figure written\n" % PROG)
        return 2

    jobs = []
    if forces is not None:
        if summary is None:
            note("summary.json not found: forces.png drawn without steady window and means")
        jobs.append(("forces.png", plot_forces, forces))
    else:
        note("skipping forces.png: forces.csv not found in %s" % run_dir)
    if stress is not None:
        jobs.append(("stress_angular.png", plot_stress, stress))
    else:
        note("skipping stress_angular.png: stress_angular.csv not found in %s" % run_dir)
    if fields is not None:
        if summary is None:
            note("summary.json not found: fields.png drawn without the cylinder")
        jobs.append(("fields.png", plot_fields, fields))
    elif skip_fields_reason:
        note("skipping fields.png: %s" % skip_fields_reason)
    else:
        note("skipping fields.png: fields.h5 not found in %s" % run_dir)

    if not jobs:
        note("nothing to draw")
        return 0
    try:
        os.makedirs(fig_dir, exist_ok=True)
    except OSError as exc:
        sys.stderr.write("%s: error: cannot create %s (%s)\n" % (PROG, fig_dir, exc))
        return 1
    status = 0
    for name, func, data in jobs:
        out = os.path.join(fig_dir, name)
        try:
            func(data, summary, out, args.dpi)
        except InputError as exc:
            sys.stderr.write("%s: error: %s\n" % (PROG, exc))
            status = 2
            continue
        except OSError as exc:
            sys.stderr.write("%s: error: cannot write %s (%s)\n" % (PROG, out, exc))
            status = max(status, 1)
            continue
        note("wrote %s" % out)
    return status


if __name__ == "__main__":
    sys.exit(main())
