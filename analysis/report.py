#!/usr/bin/python3
"""Draw a campaign's report: the paper's figures from its case folders, against the paper.

Usage:  /usr/bin/python3 analysis/report.py CAMPAIGN_DIR [--out DIR] [--dpi N]

CAMPAIGN_DIR is a folder written by `granlift campaign CAMPAIGN.toml --out CAMPAIGN_DIR` (or
`granlift campaign collect`): campaign.json (format "granlift-campaign", version 1) and the case
folders cases/NAME/ it names.  From each case folder it reads (see analysis/README.md):
  summary.json        the case's numbers (the index's copy when the folder has none)
  stress_angular.csv  theta_rad, sigma_n_Pa, sigma_t_Pa, sigma_n_over_P0   (Figs. 11, 12)
  fields.h5           x, y, z; solid_fraction, pressure, velocity, stress    (Figs. 9, 13)
Only cases whose status is "done" and that have a summary enter the figures; the others are
listed on the page with their status and last line.

Writes into CAMPAIGN_DIR/report (or --out DIR), every file atomically (a temporary file in the
same folder, then os.replace):
  fig5.png fig8.png fig9.png fig11.png fig12.png fig13.png   those the campaign has cases for
  index.html   the figures, the numbers against the paper, the Eq. (4) table, the cases and how
               each differs from the paper; a small inline script checks on load that every
               <img> loaded and sets <body data-images="ok"> (or "missing: fig8.png, ...")
  index.md     the same content in Markdown
  numbers.csv  one row per case, the summary.json numbers written with repr() (full precision)
Figures of an earlier report that this campaign no longer supports are removed.

Exit status: 0 report written (whatever the cases' state); 2 CAMPAIGN_DIR is not a campaign
folder (one line on stderr); 1 a file could not be written or a figure failed to draw (the page
says which); 3 numpy or matplotlib cannot be imported.

Conventions (docs/physics.md): theta = 0 faces upstream (-x), pi/2 points down; the figures use
the paper's range -pi..pi (granlift's 3pi/2..2pi is -pi/2..0, the top front quarter).  The bed
moves at +U0 along x and the cylinder is fixed: fields.h5's `velocity` is the cylinder's frame.
"""

import argparse
import csv
import html
import io
import json
import math
import os
import sys
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from compare_runs import atomic_write  # noqa: E402  (standard library only)

PROG = "report"
G = 9.81                     # the study's gravity (physics.md section 2.1)
INDEX_FORMAT = "granlift-campaign"
INDEX_VERSION = 1
FIGURE_NAMES = ("fig5.png", "fig8.png", "fig9.png", "fig11.png", "fig12.png", "fig13.png")
SEED_KEYS = ("study.seed", "campaign.seed", "seed")
MODES = ("free_surface", "lid", "lid_no_gravity")

# --------------------------------------------------------------------------------------------
# The paper's values (Guillard, Forterre, Pouliquen 2014; docs/physics.md section 5)
# --------------------------------------------------------------------------------------------
PAPER_CD = 10.0                # simulations, with and without gradient (Fig. 8a)
PAPER_CD_EXPERIMENTS = 13.0    # experiments (Eq. 2, Fig. 3c)
PAPER_D_OVER_D = 3.3           # the simulations' cylinder
PAPER_H = 16.0                 # h~/D of the lid runs and of Figs. 9, 11
PAPER_LIFT_16 = 30.0           # lift/buoyancy at D/d = 3.3, h~/D = 16, gravity
PAPER_LIFT_NO_GRADIENT = 0.0   # lid_no_gravity
PAPER_SN_FRONT = 15.0          # sigma_n(0)/P0 without gravity
PAPER_SN_REAR = 0.0            # sigma_n(pi)/P0 without gravity
PAPER_EQ4 = 3.6                # Eq. (4) from the g = 0 profile at h~/D = 16
PAPER_CL_LARGE = 20.0          # experimental saturated lift, D/d > 15
PAPER_CL_SMALL = 60.0          # experimental saturated lift, D/d < 5
PAPER_HSAT_LARGE = 10.0        # saturation depth / D, D/d > 15
PAPER_HSAT_SMALL = 40.0        # saturation depth / D, D/d ~ 5
PAPER_SIM_BELOW = (0.2, 0.5)   # the simulations' saturated lift: 20-50 % below the experiments
PAPER_H_FIG13 = 5.0            # h/D of the shallow free-surface cylinder (Fig. 13)
PAPER_BOX_D = (140.0, 10.0, 120.0)
PAPER_DRIVE_D = 40.0
PAPER_STEADY_D = 2.0
PAPER_RUNS = 4
PAPER_GRAINS = 190000

MODE_LABEL = {"free_surface": "free surface",
              "lid": "lid, with gravity",
              "lid_no_gravity": "lid, no gravity in the bed (g = 0)"}
MODE_STYLE = {"free_surface": dict(marker="o", color="C0", mfc="white"),
              "lid": dict(marker="s", color="C3", mfc="C3"),
              "lid_no_gravity": dict(marker="^", color="C2", mfc="white")}

NUMBERS_COLUMNS = ["name", "status", "mode", "D_over_d", "h_tilde_over_D", "seed", "Cd",
                   "Cd_sem", "lift_over_buoyancy", "lift_over_buoyancy_sem",
                   "sigma_n_front_over_P0", "sigma_n_rear_over_P0", "eq4_lift_over_buoyancy",
                   "phi_bulk", "P0_Pa", "inertial_number", "particles", "wall_s",
                   "summary_from"]
ID_FALLBACK = {"mode": "study.mode", "D_over_d": "study.D_over_d", "seed": "study.seed"}

PHI_EMPTY = 0.05   # field cells below this solid fraction are left blank
CMAP_LEVELS = 16   # discrete colour levels of the field maps (readable, and small PNGs)


class NotCampaign(Exception):
    """CAMPAIGN_DIR is not a campaign folder (one line)."""


class Unavailable(Exception):
    """A figure has no cases to draw: the message says what it would need."""


def note(msg):
    print("%s: %s" % (PROG, msg))


def warn(msg):
    sys.stderr.write("%s: %s\n" % (PROG, msg))


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def finite(v):
    return is_number(v) and math.isfinite(v)


def fmt(v, spec="%.3g"):
    if v is None:
        return "-"
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if not is_number(v):
        return str(v)
    return spec % v


def pm(mean, err, spec="%.3g"):
    if mean is None:
        return "-"
    if err is None:
        return fmt(mean, spec)
    return "%s ± %s" % (fmt(mean, spec), fmt(err, "%.2g"))


def to_float(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


# --------------------------------------------------------------------------------------------
# The campaign and its cases
# --------------------------------------------------------------------------------------------

class Case:
    def __init__(self, record, campaign_dir):
        self.name = str(record.get("name", "?"))
        folder = record.get("folder") or os.path.join("cases", self.name)
        self.folder = os.path.normpath(os.path.join(campaign_dir, str(folder)))
        self.status = str(record.get("status", "?"))
        self.exit_status = record.get("exit_status")
        self.last_line = str(record.get("last_line") or "")
        values = record.get("values") or {}
        self.values = {str(k): str(v) for k, v in values.items()} if isinstance(values, dict) \
            else {}
        self.summary = None
        self.summary_from = "none"
        self.problems = []
        path = os.path.join(self.folder, "summary.json")
        if os.path.isfile(path):
            try:
                with open(path) as fh:
                    s = json.load(fh)
                if isinstance(s, dict):
                    self.summary, self.summary_from = s, "case"
                else:
                    self.problems.append("summary.json is not a JSON object")
            except (OSError, ValueError, UnicodeDecodeError) as exc:
                self.problems.append("summary.json unreadable (%s)" % exc)
        if self.summary is None and isinstance(record.get("summary"), dict):
            self.summary, self.summary_from = record["summary"], "index"

    # what the case is
    def get(self, key):
        return self.summary.get(key) if self.summary is not None else None

    def num(self, key):
        v = self.get(key)
        return float(v) if finite(v) else None

    @property
    def usable(self):
        return self.status == "done" and self.summary is not None

    @property
    def mode(self):
        m = self.get("mode")
        if isinstance(m, str):
            return m
        return self.values.get("study.mode", "?")

    @property
    def D_over_d(self):
        v = self.num("D_over_d")
        return v if v is not None else to_float(self.values.get("study.D_over_d"))

    @property
    def seed(self):
        v = self.get("seed")
        if is_number(v):
            return v
        for k in SEED_KEYS:
            if k in self.values:
                return self.values[k]
        return None

    @property
    def nominal_h(self):
        return to_float(self.values.get("study.h_tilde_over_D"))

    @property
    def extra(self):
        """The case's varied values other than seed, mode, D/d and h~/D (as text)."""
        skip = set(SEED_KEYS) | {"study.mode", "study.D_over_d", "study.h_tilde_over_D"}
        return tuple(sorted((k, v) for k, v in self.values.items() if k not in skip))

    def file(self, name):
        p = os.path.join(self.folder, name)
        return p if os.path.isfile(p) else None

    def box_text(self):
        b = self.get("box_d")
        if isinstance(b, list) and len(b) == 3 and all(is_number(x) for x in b):
            return "%s × %s × %s d" % tuple(fmt(float(x), "%g") for x in b)
        return "?"


class Group:
    """The cases of one point: same mode, D/d, h~/D and other values, any seed."""

    def __init__(self, key, cases):
        self.key = key
        self.cases = cases
        first = cases[0]
        self.mode = first.mode
        self.D_over_d = first.D_over_d
        self.extra = first.extra
        self.h_nominal = first.nominal_h
        self.h_mean = mean([c.num("h_tilde_over_D") for c in cases])
        self.h_plain_mean = mean([c.num("h_over_D") for c in cases])
        self.h = self.h_nominal if self.h_nominal is not None else self.h_mean

    @property
    def n(self):
        return len(self.cases)

    def values(self, key):
        return [c.num(key) for c in self.cases if c.num(key) is not None]

    def stat(self, key, sem_key=None):
        """(mean, error, n): error = std over seeds (ddof 1) for n >= 2, else the case's sem."""
        vals = self.values(key)
        if not vals:
            return None, None, 0
        m = sum(vals) / len(vals)
        if len(vals) >= 2:
            return m, std(vals), len(vals)
        err = None
        if sem_key is not None:
            for c in self.cases:
                if c.num(key) is not None:
                    err = c.num(sem_key)
        return m, err, 1

    def extra_text(self):
        return ", ".join("%s=%s" % (k.replace("study.", ""), v) for k, v in self.extra)

    def h_text(self):
        if self.h_nominal is not None:
            return "%s (measured %s)" % (fmt(self.h_nominal, "%g"), fmt(self.h_mean, "%.3g"))
        return fmt(self.h_mean, "%.3g")

    def label(self, with_Dd=True, with_extra=True):
        parts = [MODE_LABEL.get(self.mode, self.mode)]
        if with_Dd and self.D_over_d is not None:
            parts.append("D/d = %s" % fmt(self.D_over_d, "%g"))
        if with_extra and self.extra:
            parts.append(self.extra_text())
        return ", ".join(parts)


def mean(vals):
    vals = [v for v in vals if v is not None]
    return sum(vals) / len(vals) if vals else None


def std(vals):
    vals = [v for v in vals if v is not None]
    if len(vals) < 2:
        return None
    m = sum(vals) / len(vals)
    return math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))


def close(a, b, rtol=1e-6):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


class Campaign:
    def __init__(self, folder):
        self.folder = folder
        path = os.path.join(folder, "campaign.json")
        if not os.path.isdir(folder):
            raise NotCampaign("%s is not a folder" % folder)
        if not os.path.isfile(path):
            raise NotCampaign("%s is not a granlift campaign folder (no campaign.json)" % folder)
        try:
            with open(path) as fh:
                index = json.load(fh)
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            raise NotCampaign("%s: campaign.json cannot be read (%s)" % (folder, exc))
        if (not isinstance(index, dict) or index.get("format") != INDEX_FORMAT
                or index.get("version") != INDEX_VERSION or not isinstance(index.get("cases"),
                                                                           list)):
            raise NotCampaign("%s: campaign.json is not a %s index of version %d"
                              % (folder, INDEX_FORMAT, INDEX_VERSION))
        self.name = str(index.get("name") or os.path.basename(os.path.abspath(folder)))
        self.campaign_file = str(index.get("campaign_file") or "")
        self.base = str(index.get("base") or "")
        self.varied_keys = [str(k) for k in index.get("varied_keys") or []]
        self.cases = [Case(r, folder) for r in index["cases"] if isinstance(r, dict)]
        groups = {}
        for c in self.cases:
            if not c.usable:
                continue
            d = c.D_over_d
            key = (c.mode, None if d is None else float("%.9g" % d), c.nominal_h, c.extra)
            groups.setdefault(key, []).append(c)
        self.groups = [Group(k, v) for k, v in groups.items()]
        self.groups.sort(key=lambda g: (MODES.index(g.mode) if g.mode in MODES else 9,
                                        g.D_over_d or 0, g.h or 0, g.extra))

    @property
    def usable(self):
        return [c for c in self.cases if c.usable]

    def of_mode(self, mode):
        return [g for g in self.groups if g.mode == mode]

    def box_title(self, cases=None):
        cases = self.usable if cases is None else cases
        boxes = []
        for c in cases:
            b = c.get("box_d")
            if isinstance(b, list) and len(b) == 3 and all(is_number(x) for x in b):
                t = tuple(float(x) for x in b)
                if t not in boxes:
                    boxes.append(t)
        if not boxes:
            return "box ?"
        if len(boxes) == 1:
            b = boxes[0]
            return ("box %g×%g×%g d = %.2g×%.2g×%.2g of the paper's 140×10×120 d"
                    % (b + tuple(x / p for x, p in zip(b, PAPER_BOX_D))))
        return "boxes " + ", ".join("%g×%g×%g d" % b for b in boxes) + \
            " (the paper's: 140×10×120 d)"

    def title(self, what, cases=None):
        return "%s\ncampaign %s, %s" % (what, self.name, self.box_title(cases))

    def partner(self, g, mode):
        """The group of `mode` at g's D/d, other values and h~/D (nominal, else within 10 %)."""
        best = None
        for o in self.of_mode(mode):
            if not close(o.D_over_d, g.D_over_d) or o.extra != g.extra:
                continue
            if g.h_nominal is not None and o.h_nominal is not None:
                if close(o.h_nominal, g.h_nominal):
                    return o
                continue
            if g.h is not None and o.h is not None and abs(o.h - g.h) <= 0.1 * abs(g.h):
                if best is None or abs(o.h - g.h) < abs(best.h - g.h):
                    best = o
        return best


def nearest(groups, target, attr="h", Dd=PAPER_D_OVER_D):
    """The group with D/d nearest Dd, then h nearest target, then the most seeds."""
    def score(g):
        d = g.D_over_d if g.D_over_d and g.D_over_d > 0 else Dd
        h = getattr(g, attr)
        return (round(abs(math.log(d / Dd)), 9), abs(h - target) if h is not None else 1e300,
                -g.n, len(g.extra))
    groups = [g for g in groups if getattr(g, attr) is not None]
    return min(groups, key=score) if groups else None


def series_of(groups):
    """Groups of one mode joined into curves: same D/d and other values, over h~/D."""
    out = {}
    for g in groups:
        out.setdefault((g.mode, g.D_over_d, g.extra), []).append(g)
    for v in out.values():
        v.sort(key=lambda g: g.h if g.h is not None else 0.0)
    return out


# --------------------------------------------------------------------------------------------
# Reading a case's curves and fields
# --------------------------------------------------------------------------------------------

def read_profile(case):
    """The angular stress of a case: theta in [0, 2pi) sorted, sn/P0, st/P0, sn Pa."""
    path = case.file("stress_angular.csv")
    if path is None:
        raise plot_run.InputError("no stress_angular.csv")
    cols = plot_run.read_csv_columns(path, plot_run.STRESS_COLUMNS)
    theta = np.mod(cols["theta_rad"], 2 * np.pi)
    order = np.argsort(theta, kind="stable")
    p0 = case.num("P0_Pa")
    sn_pa = cols["sigma_n_Pa"][order]
    sn = cols["sigma_n_over_P0"][order]
    if p0 is None or not p0 > 0:
        ok = np.abs(sn) > 1e-12
        p0 = float(np.median(sn_pa[ok] / sn[ok])) if ok.any() else float("nan")
    return dict(theta=theta[order], sn=sn, st=cols["sigma_t_Pa"][order] / p0, sn_pa=sn_pa,
                p0=p0)


def group_profile(group, notes):
    """Seed-averaged angular stress of a group: mean, min, max of each curve on one theta grid."""
    profs = []
    for c in group.cases:
        try:
            profs.append(read_profile(c))
        except plot_run.InputError as exc:
            notes.append("%s: angular stress not used (%s)" % (c.name, exc))
    if not profs:
        return None
    theta = profs[0]["theta"]
    out = {"theta": theta, "n": len(profs), "p0": mean([p["p0"] for p in profs])}
    for key in ("sn", "st", "sn_pa"):
        rows = []
        for p in profs:
            if p["theta"].shape == theta.shape and np.allclose(p["theta"], theta, atol=1e-9):
                rows.append(p[key])
            else:  # another binning: periodic interpolation onto the first grid
                t = np.concatenate([p["theta"] - 2 * np.pi, p["theta"], p["theta"] + 2 * np.pi])
                rows.append(np.interp(theta, t, np.tile(p[key], 3)))
        a = np.vstack(rows)
        out[key] = a.mean(axis=0)
        out[key + "_min"] = a.min(axis=0)
        out[key + "_max"] = a.max(axis=0)
    return out


def paper_theta(theta, *curves):
    """theta in [0, 2pi) to the paper's (-pi, pi], sorted and closed periodically."""
    tp = np.where(theta > np.pi, theta - 2 * np.pi, theta)
    order = np.argsort(tp, kind="stable")
    tp = tp[order]
    out = [np.concatenate([[tp[-1] - 2 * np.pi], tp, [tp[0] + 2 * np.pi]])]
    for c in curves:
        c = c[order]
        out.append(np.concatenate([[c[-1]], c, [c[0]]]))
    return out


def read_case_fields(case):
    """y-averaged maps [iz, ix] of a case: phi, P, v (cylinder frame), stress; coordinates."""
    path = case.file("fields.h5")
    if path is None:
        raise plot_run.InputError("no fields.h5")
    base = plot_run.read_fields(path)   # checks coordinates, shapes and layout
    vel, stress, far = base["velocity"], base["stress"], base["far_field_vx"]
    if vel is None:   # the cylinder frame from the grain frame: v = v_grain + (U0, 0, 0)
        u0 = float(np.ravel(far)[0]) if far is not None else (case.num("U0") or 0.0)
        vel = base["velocity_grain_frame"].copy()
        vel[..., 0] += u0
    out = dict(x=base["x"], z=base["z"], pressure=base["pressure"], vx=vel[..., 0],
               vz=vel[..., 2], phi=base["solid_fraction"])
    if stress is not None:   # components xx, yy, zz, xy, xz, yz (fields.xdmf)
        out["shear"] = np.sqrt((0.5 * (stress[..., 0] - stress[..., 2])) ** 2
                               + stress[..., 4] ** 2)
    else:
        out["shear"] = None
    return out


def group_fields(group, notes):
    """Seed-averaged fields of a group, in units of D about the cylinder axis, normalised."""
    maps, used = [], []
    for c in group.cases:
        try:
            f = read_case_fields(c)
        except (plot_run.InputError, OSError, KeyError) as exc:
            notes.append("%s: fields not used (%s)" % (c.name, exc))
            continue
        D = c.num("cylinder_diameter_m")
        cx, cz = c.num("cylinder_center_x_m"), c.num("cylinder_center_z_m")
        p0, u0 = c.num("P0_Pa"), c.num("U0")
        if None in (D, cx, cz) or not D > 0:
            notes.append("%s: fields not used (summary.json lacks the cylinder's position)"
                         % c.name)
            continue
        f["X"], f["Z"] = (f["x"] - cx) / D, (f["z"] - cz) / D
        f["p0"], f["u0"] = p0, u0
        if maps and (f["X"].shape != maps[0]["X"].shape or f["Z"].shape != maps[0]["Z"].shape
                     or not np.allclose(f["X"], maps[0]["X"]) or
                     not np.allclose(f["Z"], maps[0]["Z"])):
            notes.append("%s: fields not averaged in (another grid than %s)"
                         % (c.name, used[0].name))
            continue
        maps.append(f)
        used.append(c)
    if not maps:
        return None
    out = {"X": maps[0]["X"], "Z": maps[0]["Z"], "cases": used}

    def avg(key, scale_key=None):
        arrs = []
        for f in maps:
            a = f[key]
            if a is None:
                return None
            if scale_key is not None:
                s = f[scale_key]
                if s is None or not s > 0:
                    return None
                a = a / s
            arrs.append(a)
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(np.stack(arrs), axis=0)

    out["phi"] = avg("phi")
    out["P"] = avg("pressure", "p0")
    out["vx"] = avg("vx", "u0")
    out["vz"] = avg("vz", "u0")
    out["shear"] = avg("shear", "p0")
    out["p0"] = mean([f["p0"] for f in maps])
    out["u0"] = mean([f["u0"] for f in maps])
    return out


# --------------------------------------------------------------------------------------------
# Drawing
# --------------------------------------------------------------------------------------------

def theta_axis(ax):
    ax.set_xlim(-np.pi, np.pi)
    ax.set_xticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi])
    ax.set_xticklabels(["−π\nrear", "−π/2\ntop", "0\nfront", "π/2\nbottom", "π\nrear"])
    ax.set_xlabel("θ (rad; paper's range −π..π, θ = 0 upstream, π/2 below the axis)")
    ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
    ax.grid(True, lw=0.3, alpha=0.6)


def draw_profile(ax, prof, key, color, label, lw=1.8, ls="-", band=True):
    t, m, lo, hi = paper_theta(prof["theta"], prof[key], prof[key + "_min"], prof[key + "_max"])
    ax.plot(t, m, color=color, lw=lw, ls=ls, label=label)
    if band and prof["n"] > 1:
        ax.fill_between(t, lo, hi, color=color, alpha=0.18, lw=0)


def crop(F, xlim, zlim):
    """The part of the maps within xlim, zlim (in D about the axis), and at most half a D
    above the highest cell holding grains."""
    X, Z = F["X"], F["Z"]
    if F.get("phi") is not None:
        rows = np.where(np.any(F["phi"] >= PHI_EMPTY, axis=1))[0]
        if rows.size:
            zlim = (zlim[0], min(zlim[1], float(Z[rows[-1]]) + 0.5))
    ix = np.where((X >= xlim[0]) & (X <= xlim[1]))[0]
    iz = np.where((Z >= zlim[0]) & (Z <= zlim[1]))[0]
    if ix.size < 2:
        ix = np.arange(X.size)
    if iz.size < 2:
        iz = np.arange(Z.size)
    sl = (slice(iz[0], iz[-1] + 1), slice(ix[0], ix[-1] + 1))
    out = {"X": X[sl[1]], "Z": Z[sl[0]]}
    for k in ("phi", "P", "vx", "vz", "shear"):
        out[k] = F[k][sl] if F.get(k) is not None else None
    return out


FIELD_ROWS = [
    ("phi", "solid fraction φ", "cividis"),
    ("speed", "|v|/U0, cylinder frame (bed at +U0), streamlines", "magma"),
    ("P", "pressure P/P0 (P = tr σ/3)", "viridis"),
    ("shear", "shear stress τ/P0, τ = √(((σxx−σzz)/2)² + σxz²)", "plasma"),
]


def field_map(F, key):
    """A masked map of one quantity: cells without grains (phi < PHI_EMPTY) and non-finite
    values are masked (phi itself only where non-finite: it shows the free surface)."""
    phi = F["phi"]
    if key == "speed":
        if F["vx"] is None or F["vz"] is None:
            return None
        a = np.sqrt(F["vx"] ** 2 + F["vz"] ** 2)
    else:
        a = F.get(key)
        if a is None:
            return None
    mask = ~np.isfinite(a)
    if key != "phi" and phi is not None:
        mask |= ~(phi >= PHI_EMPTY)
    return np.ma.masked_array(a, mask)


def panel_size(F, area=8.0, wmax=4.2, hmax=4.2):
    """(width, height) in inches of one equal-aspect field panel of about `area` in²."""
    X, Z = F["X"], F["Z"]
    aspect = (float(Z[-1] - Z[0]) or 1.0) / (float(X[-1] - X[0]) or 1.0)   # height / width
    w = math.sqrt(area / aspect)
    h = w * aspect
    scale = min(1.0, wmax / w, hmax / h)
    return max(w * scale, 1.4), max(h * scale, 1.4)


def draw_field(ax, F, key, cmap, vmin, vmax):
    from matplotlib.patches import Circle
    a = field_map(F, key)
    X, Z = F["X"], F["Z"]
    dx = (X[1] - X[0]) / 2 if X.size > 1 else 0.5
    dz = (Z[1] - Z[0]) / 2 if Z.size > 1 else 0.5
    extent = (X[0] - dx, X[-1] + dx, Z[0] - dz, Z[-1] + dz)
    cm = plt.get_cmap(cmap, CMAP_LEVELS).copy()
    cm.set_bad("0.9")
    im = None
    if a is not None:
        im = ax.imshow(a, origin="lower", extent=extent, cmap=cm, vmin=vmin, vmax=vmax,
                       interpolation="nearest", aspect="equal")
    else:
        ax.text(0.5, 0.5, "not in fields.h5", transform=ax.transAxes, ha="center")
    if key == "speed" and a is not None:
        XX, ZZ = np.meshgrid(X, Z)
        m = np.ma.getmaskarray(a) | (XX ** 2 + ZZ ** 2 < 0.25)
        u = np.ma.masked_array(np.where(m, 0.0, F["vx"]), m)
        w = np.ma.masked_array(np.where(m, 0.0, F["vz"]), m)
        steps_x, steps_z = np.diff(X), np.diff(Z)
        uniform = (X.size > 1 and Z.size > 1 and np.allclose(steps_x, steps_x.mean(), rtol=1e-4)
                   and np.allclose(steps_z, steps_z.mean(), rtol=1e-4))
        if uniform and np.ma.count(u) > 0 and np.any(np.abs(u) + np.abs(w) > 0):
            try:
                ax.streamplot(X, Z, u, w, color="white", linewidth=0.6, density=1.0,
                              arrowsize=0.6)
            except ValueError:
                pass
    if key == "phi" and a is not None and F.get("phi_surface") is not None:
        above = Z > 0.75   # the free surface lies above the cylinder (h/D >= 0.5)
        if above.sum() >= 2:
            try:
                ax.contour(X, Z[above], np.where(np.isfinite(F["phi"][above]),
                                                 F["phi"][above], 0.0),
                           levels=[F["phi_surface"]], colors="w", linewidths=1.2)
            except ValueError:
                pass
    ax.add_patch(Circle((0, 0), 0.5, fc="0.75", ec="k", lw=0.8, zorder=5))
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    return im


def label_panels(axes):
    """Axis labels on the outer panels of a grid of field maps."""
    nr, nc = axes.shape
    for r in range(nr):
        for c in range(nc):
            if r == nr - 1:
                axes[r, c].set_xlabel("(x − x_c)/D   (bed moving to +x)", fontsize=8.5)
            if c == 0:
                axes[r, c].set_ylabel("(z − z_c)/D", fontsize=8.5)


def limits(maps, key):
    vals = []
    for F in maps:
        a = field_map(F, key)
        if a is not None and np.ma.count(a) > 0:
            vals.append(np.ma.compressed(a))
    if not vals:
        return None, None
    v = np.concatenate(vals)
    if key == "phi":
        return 0.0, max(0.65, float(np.nanmax(v)))
    lo = 0.0 if np.nanmin(v) >= 0 else float(np.nanpercentile(v, 1))
    hi = float(np.nanpercentile(v, 99))
    return lo, hi if hi > lo else lo + 1.0


MAX_PNG_BYTES = 195000   # figures stay small enough for git (< 200 kB)
MIN_DPI = 72             # ... but not at the cost of legibility


def save(fig, path, dpi):
    """Write fig as PNG atomically, lowering the resolution until it is under MAX_PNG_BYTES."""
    first = dpi
    try:
        while True:
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi, pil_kwargs={"optimize": True})
            data = buf.getvalue()
            if len(data) <= MAX_PNG_BYTES or dpi <= MIN_DPI:
                break
            dpi = max(MIN_DPI, int(dpi * 0.9))
        if dpi != first:
            note("%s: drawn at %d dpi to stay near %d kB (%d kB)"
                 % (os.path.basename(path), dpi, MAX_PNG_BYTES // 1000, len(data) // 1000))
        atomic_write(path, lambda fh: fh.write(data))
    finally:
        plt.close(fig)


# --------------------------------------------------------------------------------------------
# The figures: each returns (caption, notes) or raises Unavailable(what it needs)
# --------------------------------------------------------------------------------------------

def paper_cl(dd):
    """The paper's experimental saturated lift against D/d, as a sketch of Eq. (3) / Fig. 5."""
    if dd <= 5.0:
        return PAPER_CL_SMALL
    if dd >= 15.0:
        return PAPER_CL_LARGE
    return PAPER_CL_SMALL * (PAPER_CL_LARGE / PAPER_CL_SMALL) ** (math.log(dd / 5) / math.log(3))


def paper_hsat(dd):
    """The paper's experimental saturation depth / D: ~40 at D/d ~ 5, ~10 for D/d > 15."""
    if dd <= 5.0:
        return PAPER_HSAT_SMALL
    if dd >= 15.0:
        return PAPER_HSAT_LARGE
    return PAPER_HSAT_SMALL * (PAPER_HSAT_LARGE / PAPER_HSAT_SMALL) ** (math.log(dd / 5)
                                                                      / math.log(3))


def fig5(cp, path, dpi, ctx):
    groups = [g for g in cp.groups if g.mode in ("lid", "free_surface") and g.D_over_d]
    if not groups:
        raise Unavailable("cases with gravity (mode lid or free_surface) at one or more D/d, "
                          "each at a depth where the lift has saturated (h̃/D ≳ 10-40)")
    notes, rows = [], []
    fig, ax = plt.subplots(figsize=(8, 5.6), constrained_layout=True)
    dd = np.geomspace(1.5, 150, 200)
    cl = np.array([paper_cl(x) for x in dd])
    ax.plot(dd, cl, "k--", lw=1.4, label="paper, experiments: lift → 20 B for D/d > 15, "
                                        "≈ 60 B below 5 (trend of Eq. 3, sketched)")
    ax.fill_between(dd, (1 - PAPER_SIM_BELOW[1]) * cl, (1 - PAPER_SIM_BELOW[0]) * cl,
                    color="0.5", alpha=0.15, lw=0,
                    label="paper, simulations: 20-50 % below the experiments")
    ax.plot([PAPER_D_OVER_D], [PAPER_LIFT_16], "*", color="k", ms=13,
            label="paper, simulation: ≈ 30 B at D/d = 3.3, h̃/D = 16")
    for mode in ("lid", "free_surface"):
        by_dd = {}
        for g in groups:
            if g.mode == mode:
                by_dd.setdefault(float("%.9g" % g.D_over_d), []).append(g)
        xs, ys, first = [], [], True
        for d in sorted(by_dd):
            gs = [g for g in by_dd[d] if g.h is not None]
            if not gs:
                continue
            hmax = max(g.h for g in gs)
            top = max((g for g in gs if close(g.h, hmax)), key=lambda g: (g.n, -len(g.extra)))
            vals = top.values("lift_over_buoyancy")
            if not vals:
                continue
            m = sum(vals) / len(vals)
            if len(vals) >= 2:
                lo, hi, bar = min(vals), max(vals), "min..max over %d seeds" % len(vals)
            else:
                s = top.cases[0].num("lift_over_buoyancy_sem") or 0.0
                lo, hi, bar = m - s, m + s, "± s.e.m. (one seed)"
            hsat = paper_hsat(d)
            saturated = top.h >= hsat
            st = MODE_STYLE[mode]
            ax.errorbar([d], [m], yerr=[[m - lo], [hi - m]], fmt=st["marker"], color=st["color"],
                        mfc=st["mfc"] if saturated else "white", ms=8, capsize=4, lw=1.2,
                        label=("ours, %s (largest h̃/D per D/d; open: below the paper's "
                               "saturation depth)" % MODE_LABEL[mode]) if first else None)
            first = False
            ax.annotate("h̃/D = %s" % fmt(top.h_mean, "%.3g"), (d, m), textcoords="offset points",
                        xytext=(7, 4), fontsize=7, color=st["color"])
            xs.append(d)
            ys.append(m)
            # the saturated window: the depths at this D/d beyond the paper's saturation depth
            deep = [g for g in gs if g.h >= hsat and g.values("lift_over_buoyancy")]
            window = ""
            if len(deep) >= 2:
                ms = [mean(g.values("lift_over_buoyancy")) for g in deep]
                ax.add_patch(plt.Rectangle((d / 1.08, min(ms)), d * (1.08 - 1 / 1.08),
                                           max(ms) - min(ms), color=st["color"], alpha=0.2,
                                           lw=0))
                window = "saturated window h̃/D %s-%s: %s-%s B" % (
                    fmt(min(g.h for g in deep), "%g"), fmt(max(g.h for g in deep), "%g"),
                    fmt(min(ms)), fmt(max(ms)))
            rows.append(dict(mode=mode, D_over_d=d, h=top.h_mean, n=len(vals), mean=m, lo=lo,
                             hi=hi, bar=bar, hsat=hsat, saturated=saturated, window=window))
        if len(xs) > 1:
            ax.plot(xs, ys, color=MODE_STYLE[mode]["color"], lw=0.8, alpha=0.6)
    ax.set_xscale("log")
    ax.set_xlim(1.5, 150)
    ax.set_xlabel("D/d (cylinder diameter / grain diameter)")
    ax.set_ylabel("saturated lift / buoyancy  F_lift / (ρ g π D² L / 4)")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.grid(True, which="both", lw=0.3, alpha=0.6)
    ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)
    ax.set_title(cp.title("Fig. 5: saturated lift against D/d"), fontsize=9)
    save(fig, path, dpi)
    ctx["fig5_rows"] = rows
    for r in rows:
        notes.append("%s, D/d = %s: %s B at h̃/D = %s (%s); the paper's saturation depth there "
                     "is ≈ %s D%s%s" % (MODE_LABEL[r["mode"]], fmt(r["D_over_d"], "%g"),
                                        fmt(r["mean"]), fmt(r["h"]), r["bar"],
                                        fmt(r["hsat"], "%.2g"),
                                        "" if r["saturated"] else ": not saturated by that measure",
                                        "; " + r["window"] if r["window"] else ""))
    caption = ("Saturated lift over buoyancy B = ρ g π D² L/4 against D/d: for each D/d the "
               "cases at the largest h̃/D of the campaign (mean over seeds; bars min..max over "
               "seeds, or ± the case's s.e.m. for one seed). A shaded box is the range over the "
               "depths beyond the paper's saturation depth (≈ 40 D at D/d ≈ 5, ≈ 10 D above 15), "
               "where the campaign has two or more. Dashed: the paper's experimental trend "
               "(a sketch of Eq. 3, not its data).")
    return caption, notes


def fig8(cp, path, dpi, ctx):
    if not cp.groups:
        raise Unavailable("done cases of any mode (free_surface, lid, lid_no_gravity) at "
                          "several h̃/D")
    notes = []
    fits = {}
    series = series_of(cp.groups)
    # Fig. 8 is the paper's D/d = 3.3: the series at the D/d nearest it, and any other series
    # with two or more depths; single points at other D/d are in Fig. 5.
    ref = nearest(cp.groups, PAPER_H)
    keep = {k: v for k, v in series.items()
            if len(v) >= 2 or ref is None or close(k[1], ref.D_over_d)}
    left = [v[0] for k, v in series.items() if k not in keep]
    if left:
        notes.append("left out (one depth each, at another D/d: see Fig. 5): "
                     + "; ".join("%s at h̃/D = %s" % (g.label(), fmt(g.h_mean)) for g in left))
    multi_dd = len({k[1] for k in keep}) > 1
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.4), constrained_layout=True)
    xmax = 0.0
    for (mode, dd, extra), gs in keep.items():
        st = MODE_STYLE.get(mode, dict(marker="x", color="k", mfc="k"))
        label = gs[0].label(with_Dd=multi_dd)
        X, Y, XE, YE, H, L, LE = [], [], [], [], [], [], []
        px, py = [], []
        for g in gs:
            xs, ys, ses = [], [], []
            for c in g.cases:
                D, Lc = c.num("cylinder_diameter_m"), c.num("cylinder_length_m")
                drag = c.num("drag_N")
                rho, ht = c.num("rho_bulk"), c.num("h_tilde_m")
                x = rho * G * ht if rho is not None and ht is not None else c.num("P0_Pa")
                if None in (D, Lc, drag, x) or not D * Lc > 0:
                    continue
                xs.append(x)
                ys.append(drag / (D * Lc))
                s = c.num("drag_sem_N")
                ses.append(s / (D * Lc) if s is not None else None)
            px += xs
            py += ys
            if xs:
                X.append(mean(xs))
                Y.append(mean(ys))
                XE.append(std(xs) or 0.0)
                YE.append(std(ys) if len(ys) >= 2 else (ses[0] or 0.0))
            lm, le, n = g.stat("lift_over_buoyancy", "lift_over_buoyancy_sem")
            if lm is not None and g.h_mean is not None:
                H.append(g.h_mean)
                L.append(lm)
                LE.append(le or 0.0)
        if X:
            sxx = sum(x * x for x in px)
            fit_label = label
            if sxx > 0:
                slope = sum(x * y for x, y in zip(px, py)) / sxx
                se = None
                if len(px) >= 2:
                    res = sum((y - slope * x) ** 2 for x, y in zip(px, py))
                    se = math.sqrt(res / ((len(px) - 1) * sxx))
                xx = np.array([0.0, max(px) * 1.05])
                ax.plot(xx, slope * xx, color=st["color"], lw=1.0)
                fits[(mode, dd, extra)] = (slope, se, len(px), label)
                fit_label = "%s; line through 0: Cd = %s" % (label, pm(slope, se))
            ax.errorbar(X, Y, xerr=XE, yerr=YE, fmt=st["marker"], color=st["color"],
                        mfc=st["mfc"], ms=7, capsize=3, lw=1.0, ls="none", label=fit_label)
            xmax = max(xmax, max(px))
        if H:
            bx.errorbar(H, L, yerr=LE, fmt=st["marker"] + "-", color=st["color"],
                        mfc=st["mfc"], ms=7, capsize=3, lw=1.0, label=label)
    xx = np.array([0.0, xmax * 1.05 if xmax > 0 else 1.0])
    ax.plot(xx, PAPER_CD * xx, "k--", lw=1.2, label="paper: Cd ≈ 10 (with and without gradient)")
    ax.set_xlim(0, xx[-1])
    ax.set_ylim(bottom=0)
    ax.set_xlabel("ρ g h̃ (Pa)")
    ax.set_ylabel("F_drag / (D L) (Pa)")
    ax.set_title("(a) drag per projected area against ρ g h̃", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=7.5, loc="upper left", framealpha=0.9)
    bx.plot([PAPER_H], [PAPER_LIFT_16], "*", color="k", ms=13,
            label="paper: ≈ 30 B at h̃/D = 16, D/d = 3.3 (gravity)")
    bx.axhline(PAPER_LIFT_NO_GRADIENT, color="k", ls=":", lw=1.0,
               label="paper: ≈ 0 without gradient")
    bx.set_xlim(left=0)
    bx.set_xlabel("h̃/D")
    bx.set_ylabel("lift / buoyancy  F_lift / (ρ g π D² L / 4)")
    bx.set_title("(b) lift over buoyancy against depth", fontsize=10)
    bx.grid(True, lw=0.3, alpha=0.6)
    bx.legend(fontsize=7.5, loc="best", framealpha=0.9)
    fig.suptitle(cp.title("Fig. 8: drag and lift against depth"), fontsize=10)
    save(fig, path, dpi)
    ctx["fits"] = fits
    for (mode, dd, extra), (slope, se, n, label) in fits.items():
        notes.append("%s: Cd from the fit through the origin = %s over %d case%s (paper ≈ 10)"
                     % (label, pm(slope, se), n, "" if n == 1 else "s"))
    caption = ("(a) Drag per unit projected area F_drag/(D L) against ρ g h̃ (ρ the bulk "
               "density, h̃ the effective depth of the mode; = P0), one line per mode fitted "
               "through the origin: its slope is Cd. (b) Lift over buoyancy against h̃/D. "
               "Points are means over seeds; error bars the standard deviation over seeds, or "
               "the case's own s.e.m. (10 block averages) for a single seed.")
    return caption, notes


def pick_pair(cp, target=PAPER_H):
    """The lid_no_gravity and the lid point nearest h~/D = target (D/d nearest 3.3 first),
    each on its own: their depths may differ (the titles say which were used)."""
    return nearest(cp.of_mode("lid_no_gravity"), target), nearest(cp.of_mode("lid"), target)


def fig9(cp, path, dpi, ctx):
    g0, g1 = pick_pair(cp)
    cols = [(g, t) for g, t in ((g0, "without gravity (lid_no_gravity)"),
                                (g1, "with gravity (lid)")) if g is not None]
    if not cols:
        fs = nearest(cp.of_mode("free_surface"), PAPER_H)
        if fs is not None:
            cols = [(fs, "free surface (no lid case in the campaign)")]
    if not cols:
        raise Unavailable("a lid and a lid_no_gravity case near h̃/D = 16 (the paper's Fig. 9), "
                          "with fields.h5")
    notes = []
    maps = []
    for g, title in cols:
        F = group_fields(g, notes)
        if F is not None:
            maps.append((g, title, crop(F, (-5, 5), (-5, 5))))
    if not maps:
        raise Unavailable("fields.h5 in the lid / lid_no_gravity cases near h̃/D = 16 "
                          "(fields.enabled = true)")
    nc = len(maps)
    pw, ph = panel_size(maps[0][2], 6.5, 4.2, 3.0)
    fig, axes = plt.subplots(len(FIELD_ROWS), nc,
                             figsize=(max(nc * (pw + 0.7) + 1.6, 7.5), 4 * (ph + 0.45) + 1.0),
                             constrained_layout=True, squeeze=False)
    for r, (key, label, cmap) in enumerate(FIELD_ROWS):
        vmin, vmax = limits([F for _, _, F in maps], key)
        im = None
        for c, (g, title, F) in enumerate(maps):
            ax = axes[r, c]
            im = draw_field(ax, F, key, cmap, vmin, vmax) or im
            if r == 0:
                ax.set_title("%s\nD/d = %s, h̃/D = %s\n%d seed%s, P0 = %s Pa"
                             % (title, fmt(g.D_over_d, "%g"), g.h_text(), g.n,
                                "" if g.n == 1 else "s", fmt(mean(g.values("P0_Pa")), "%.3g")),
                             fontsize=8.5)
        if im is not None:
            cb = fig.colorbar(im, ax=list(axes[r, :]), shrink=0.9)
            cb.set_label(label, fontsize=7.5)
    label_panels(axes)
    fig.suptitle(cp.title("Fig. 9: fields around the cylinder near h̃/D = 16",
                          [c for g, _, _ in maps for c in g.cases]), fontsize=10)
    save(fig, path, dpi)
    used = "; ".join("%s: h̃/D = %s over %d seed(s)" % (t, g.h_text(), g.n) for g, t, _ in maps)
    ctx["fig9_used"] = used
    caption = ("Coarse-grained fields averaged over y and over seeds, around the cylinder "
               "(within 5 D): solid fraction, speed |v|/U0 in the cylinder's frame (the bed "
               "moves at +U0 along x, the cylinder is fixed) with streamlines, pressure P/P0 and "
               "the in-plane shear stress τ/P0. Cases used: %s. The paper's Fig. 9 is at "
               "h̃/D = 16, D/d = 3.3." % used)
    return caption, notes


def fig11(cp, path, dpi, ctx):
    g0, g1 = pick_pair(cp)
    if g0 is None and g1 is None:
        raise Unavailable("lid and lid_no_gravity cases with stress_angular.csv, one of each near "
                          "h̃/D = 16, and several h̃/D for panels (c, d)")
    notes = []
    p0 = group_profile(g0, notes) if g0 is not None else None
    p1 = group_profile(g1, notes) if g1 is not None else None
    if p0 is None and p1 is None:
        raise Unavailable("stress_angular.csv in the lid / lid_no_gravity cases")
    fig, axes = plt.subplots(2, 2, figsize=(10.5, 7.8), constrained_layout=True)
    (a, b), (c, d) = axes
    for ax, prof, g, title in ((a, p0, g0, "(a) without gravity (lid_no_gravity)"),
                               (b, p1, g1, "(b) with gravity (lid)")):
        theta_axis(ax)
        if prof is None:
            ax.text(0.5, 0.5, "no case of this mode", transform=ax.transAxes, ha="center")
            ax.set_title(title, fontsize=10)
            continue
        draw_profile(ax, prof, "sn", "k", "σn/P0")
        draw_profile(ax, prof, "st", "0.5", "σt/P0", lw=1.2)
        if ax is b and p0 is not None:
            draw_profile(ax, p0, "sn", "C2", "σn/P0 without gravity (a)", lw=1.0, ls="--",
                         band=False)
        if ax is a:
            ax.plot([0], [PAPER_SN_FRONT], "*", color="C1", ms=12,
                    label="paper: σn(0)/P0 ≈ 15")
            ax.plot([np.pi, -np.pi], [PAPER_SN_REAR] * 2, "*", color="C1", ms=12,
                    label="paper: σn(π)/P0 ≈ 0", mfc="white")
        if ax is b:
            ax.axvspan(0, np.pi / 2, color="C0", alpha=0.06, lw=0,
                       label="bottom front quarter (paper: σn higher)")
            ax.axvspan(-np.pi / 2, 0, color="C1", alpha=0.06, lw=0,
                       label="top front quarter (paper: lower)")
        ax.set_ylabel("σn/P0, σt/P0")
        ax.set_title("%s\nD/d = %s, h̃/D = %s, %d seed%s%s"
                     % (title, fmt(g.D_over_d, "%g"), g.h_text(), prof["n"],
                        "" if prof["n"] == 1 else "s",
                        " (band: min..max)" if prof["n"] > 1 else ""), fontsize=9)
        ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)
    cmap = plt.get_cmap("viridis")
    for ax, mode, ref, title in ((c, "lid_no_gravity", g0, "(c) σn/P0 at several h̃, "
                                  "without gravity"),
                                 (d, "lid", g1, "(d) σn/P0 at several h̃, with gravity")):
        theta_axis(ax)
        ax.set_ylabel("σn/P0")
        ax.set_title(title, fontsize=10)
        if ref is None:
            ax.text(0.5, 0.5, "no case of this mode", transform=ax.transAxes, ha="center")
            continue
        gs = [g for g in cp.of_mode(mode) if close(g.D_over_d, ref.D_over_d)
              and g.extra == ref.extra]
        gs.sort(key=lambda g: g.h or 0)
        for k, g in enumerate(gs):
            prof = group_profile(g, notes) if g is not ref else (p0 if mode == "lid_no_gravity"
                                                                  else p1)
            if prof is None:
                continue
            col = cmap(0.85 * k / max(1, len(gs) - 1))
            draw_profile(ax, prof, "sn", col, "h̃/D = %s (%d seed%s)"
                         % (fmt(g.h_mean, "%.3g"), prof["n"], "" if prof["n"] == 1 else "s"),
                         lw=1.4)
        if len(gs) < 2:
            ax.text(0.02, 0.95, "one depth only: add h̃/D values of this mode",
                    transform=ax.transAxes, fontsize=8, va="top")
        ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)
    used = [x for x in (g0, g1) if x is not None]
    fig.suptitle(cp.title("Fig. 11: stress on the cylinder against θ",
                          [cc for g in used for cc in g.cases]), fontsize=10)
    save(fig, path, dpi)
    if p0 is not None:
        ctx["st_over_sn"] = float(np.mean(np.abs(p0["st"])) / np.mean(np.abs(p0["sn"])))
    caption = ("Normal and tangential stress on the cylinder over P0 against θ (Eq. A4, 64 bins, "
               "8° Gaussian), at the h̃/D nearest 16: (a) without gravity in the bed, (b) with "
               "gravity; (c, d) σn/P0 at every h̃/D of the campaign. Curves are means over seeds; "
               "bands min..max over seeds. Used: %s."
               % "; ".join("%s h̃/D = %s" % (g.mode, g.h_text()) for g in used))
    return caption, notes


def fig12(cp, path, dpi, ctx):
    pairs = [(g1, cp.partner(g1, "lid_no_gravity")) for g1 in cp.of_mode("lid")]
    pairs = [(a, b) for a, b in pairs if b is not None]
    if not pairs:
        raise Unavailable("lid and lid_no_gravity cases at the same h̃/D (and D/d), with "
                          "stress_angular.csv; the paper shows three depths")
    notes = []
    fig, ax = plt.subplots(figsize=(9, 5.6), constrained_layout=True)
    cmap = plt.get_cmap("viridis")
    pairs.sort(key=lambda p: (p[0].D_over_d or 0, p[0].h or 0))
    multi_dd = len({p[0].D_over_d for p in pairs}) > 1
    drawn = []
    for k, (g1, g0) in enumerate(pairs):
        p1, p0 = group_profile(g1, notes), group_profile(g0, notes)
        rho, D = mean(g1.values("rho_bulk")), mean(g1.values("cylinder_diameter_m"))
        if p1 is None or p0 is None or rho is None or D is None:
            continue
        if not (p1["theta"].shape == p0["theta"].shape and np.allclose(p1["theta"],
                                                                       p0["theta"])):
            notes.append("h̃/D = %s: the two modes' angular bins differ; not drawn" % g1.h_text())
            continue
        # sigma_n(g = 0) rescaled to the gravity case's P0 (their P0 differ a little)
        delta = (p1["sn_pa"] - p0["sn"] * p1["p0"]) / (rho * G * D)
        model = 0.5 * p0["sn"] * np.sin(p0["theta"])     # Eq. (4)'s asymmetric part
        col = cmap(0.85 * k / max(1, len(pairs) - 1))
        t, dl, ml = paper_theta(p1["theta"], delta, model)
        lab = "h̃/D = %s%s" % (fmt(g1.h_mean, "%.3g"),
                               ", D/d = %s" % fmt(g1.D_over_d, "%g") if multi_dd else "")
        ax.plot(t, dl, color=col, lw=1.8, label=lab + " (%d + %d seeds)" % (p1["n"], p0["n"]))
        ax.plot(t, ml, color=col, lw=1.0, ls="--",
                label="Eq. (4)'s asymmetric part σ̃n sin θ / 2" if k == 0 else None)
        drawn.append((g1, g0, 100 * abs(p1["p0"] - p0["p0"]) / p1["p0"]))
    if not drawn:
        plt.close(fig)
        raise Unavailable("stress_angular.csv in both modes at a common h̃/D")
    theta_axis(ax)
    ax.set_ylabel("(σn − σn(g = 0)) / (ρ g D)")
    ax.legend(fontsize=8, loc="best", framealpha=0.9)
    ax.set_title(cp.title("Fig. 12: the part of σn due to gravity",
                          [c for a, b, _ in drawn for c in a.cases + b.cases]), fontsize=9)
    save(fig, path, dpi)
    caption = ("(σn − σn(g = 0))/(ρ g D) against θ for each depth with both modes (means over "
               "seeds; ρ the gravity case's bulk density). σn(g = 0) is the no-gravity profile "
               "σ̃n = σn/P0 times the gravity case's P0 (the two P0 differ by %s %%). Dashed: "
               "the asymmetric part of Eq. (4), σ̃n sin θ/2; the paper finds the measured "
               "difference about the same at three depths and ten times Eq. (4)'s."
               % ", ".join(fmt(x, "%.2g") for _, _, x in drawn))
    return caption, notes


def fig13(cp, path, dpi, ctx):
    g = nearest(cp.of_mode("free_surface"), PAPER_H_FIG13, attr="h_plain_mean")
    if g is None:
        raise Unavailable("a free_surface case near h/D = 5 with fields.h5 (the paper's Fig. 13)")
    notes = []
    F = group_fields(g, notes)
    if F is None:
        raise Unavailable("fields.h5 in the free_surface case near h/D = 5")
    phis = g.values("phi_bulk")
    F = crop(F, (-5, 5), (-4, 1e9))
    F["phi_surface"] = 0.5 * mean(phis) if phis else None
    pw, ph = panel_size(F, 12.0, 4.6, 4.6)
    fig, axes = plt.subplots(2, 2, figsize=(max(2 * (pw + 1.5) + 0.6, 7.5), 2 * (ph + 0.6) + 0.8),
                             constrained_layout=True)
    label_panels(axes)
    for ax, (key, label, cmap) in zip(axes.ravel(), FIELD_ROWS):
        vmin, vmax = limits([F], key)
        im = draw_field(ax, F, key, cmap, vmin, vmax)
        if im is not None:
            fig.colorbar(im, ax=ax, shrink=0.85).set_label(label, fontsize=7.5)
        ax.set_title(label.split(",")[0] + (" (white: φ = φ_bulk/2, the free surface)"
                                            if key == "phi" else ""), fontsize=8.5)
    fig.suptitle(cp.title("Fig. 13: free surface, h/D = %s, D/d = %s, %d seed%s"
                          % (fmt(g.h_plain_mean, "%.3g"), fmt(g.D_over_d, "%g"), g.n,
                             "" if g.n == 1 else "s"), g.cases), fontsize=10)
    save(fig, path, dpi)
    ctx["fig13_used"] = "h/D = %s, D/d = %s, %d seed(s)" % (fmt(g.h_plain_mean, "%.3g"),
                                                             fmt(g.D_over_d, "%g"), g.n)
    lm, le, _ = g.stat("lift_over_buoyancy", "lift_over_buoyancy_sem")
    caption = ("The free-surface case nearest h/D = 5 (%s; lift/buoyancy %s): solid fraction "
               "with the free surface, speed in the cylinder's frame with streamlines, P/P0 and "
               "τ/P0, averaged over y and seeds. In the paper (h/D = 5) the perturbed zone "
               "reaches the surface and deforms it." % (ctx["fig13_used"], pm(lm, le)))
    return caption, notes


FIGURES = [
    ("fig5.png", "Fig. 5 — saturated lift against D/d", fig5),
    ("fig8.png", "Fig. 8 — drag and lift against depth, three modes", fig8),
    ("fig9.png", "Fig. 9 — fields around the cylinder near h̃/D = 16", fig9),
    ("fig11.png", "Fig. 11 — stress on the cylinder against θ", fig11),
    ("fig12.png", "Fig. 12 — the part of σn due to gravity", fig12),
    ("fig13.png", "Fig. 13 — a shallow cylinder under a free surface", fig13),
]


# --------------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------------

def eq4_table(cp):
    rows = []
    for g0 in cp.of_mode("lid_no_gravity"):
        e, ee, n0 = g0.stat("eq4_lift_over_buoyancy")
        l0, l0e, _ = g0.stat("lift_over_buoyancy", "lift_over_buoyancy_sem")
        g1 = cp.partner(g0, "lid")
        l1, l1e, n1 = (g1.stat("lift_over_buoyancy", "lift_over_buoyancy_sem") if g1
                       else (None, None, 0))
        ratio = l1 / e if l1 is not None and e else None
        rows.append([g0.h_text(), fmt(g0.D_over_d, "%g"), g0.extra_text() or "-", str(n0),
                     pm(e, ee), pm(l1, l1e) if g1 else "no lid case", str(n1) if g1 else "-",
                     fmt(ratio), pm(l0, l0e)])
    rows.append(["16 (paper)", "3.3", "-", "4", "≈ 3.6", "≈ 30", "4", "≈ 8", "≈ 0"])
    return (["h̃/D", "D/d", "other values", "seeds (g = 0)",
             "Eq. (4) lift/B from the g = 0 profile", "measured lift/B with gravity (lid)",
             "seeds (lid)", "measured / Eq. (4)", "measured lift/B without gravity"], rows)


def paper_table(cp, ctx):
    g0, g1 = pick_pair(cp)

    def at(g, key, sem=None):
        if g is None:
            return "no case"
        m, e, n = g.stat(key, sem)
        return "%s (h̃/D = %s, D/d = %s, %d seed%s)" % (pm(m, e), fmt(g.h_mean), fmt(g.D_over_d,
                                                                                   "%g"),
                                                       n, "" if n == 1 else "s")
    fits = ctx.get("fits", {})

    def fit_text(modes):
        parts = ["%s: %s" % (v[3], pm(v[0], v[1])) for k, v in fits.items() if k[0] in modes]
        return "; ".join(parts) if parts else "no case"

    rows = [
        ["Cd, simulations (Fig. 8a)", "≈ 10, with and without gradient",
         "fit through 0 — " + fit_text(("lid", "lid_no_gravity"))],
        ["Cd, experiments (free surface, Eq. 2)", "≈ 13", "fit through 0 — "
         + fit_text(("free_surface",))],
        ["Cd near h̃/D = 16 (per case mean)", "≈ 10", "lid: %s; lid_no_gravity: %s"
         % (at(g1, "Cd", "Cd_sem"), at(g0, "Cd", "Cd_sem"))],
        ["lift/buoyancy, D/d = 3.3, h̃/D = 16, gravity", "≈ 30",
         at(g1, "lift_over_buoyancy", "lift_over_buoyancy_sem")],
        ["lift/buoyancy without gradient (lid_no_gravity)", "≈ 0",
         at(g0, "lift_over_buoyancy", "lift_over_buoyancy_sem")],
        ["σn(0)/P0 without gravity", "≈ 15", at(g0, "sigma_n_front_over_P0")],
        ["σn(π)/P0 without gravity", "≈ 0", at(g0, "sigma_n_rear_over_P0")],
        ["σt against σn", "about 10 times smaller",
         "mean |σt| / mean σn = %s (g = 0)" % fmt(ctx["st_over_sn"]) if "st_over_sn" in ctx
         else "no profile"],
        ["Eq. (4) lift/buoyancy from the g = 0 profile, h̃/D = 16", "≈ 3.6 (against ≈ 30 "
         "measured)", at(g0, "eq4_lift_over_buoyancy")],
    ]
    f5 = ctx.get("fig5_rows", [])
    big = [r for r in f5 if r["D_over_d"] > 15]
    small = [r for r in f5 if r["D_over_d"] < 5]

    def f5_text(rs):
        if not rs:
            return None
        return "; ".join("%s, D/d = %s: %s (h̃/D = %s)" % (r["mode"], fmt(r["D_over_d"], "%g"),
                                                          fmt(r["mean"]), fmt(r["h"]))
                         for r in rs)
    rows.append(["saturated lift/buoyancy, experiments, D/d > 15", "→ 20 (simulations 20-50 % "
                 "lower)", f5_text(big) or "no case at D/d > 15"])
    rows.append(["saturated lift/buoyancy, experiments, D/d < 5", "≈ 60 (simulations 20-50 % "
                 "lower)", f5_text(small) or "no case at D/d < 5"])
    depths = {}
    for g in cp.groups:
        if g.mode in ("lid", "free_surface") and g.D_over_d and g.h_mean is not None:
            depths.setdefault(g.D_over_d, set()).add(round(g.h_mean, 2))
    rows.append(["saturation depth h_crit", "≈ 10 D for D/d > 15, ≈ 40 D for D/d ≈ 5",
                 ("depths with gravity per D/d — " + "; ".join(
                     "D/d = %s: h̃/D %s" % (fmt(d, "%g"), ", ".join("%g" % h for h in sorted(v)))
                     for d, v in sorted(depths.items()))
                  + " (a saturation depth needs several depths beyond it at one D/d)")
                 if depths else "no case with gravity"])
    boxes = sorted({c.box_text() for c in cp.usable})
    fracs = sorted({" × ".join(fmt(float(x), "%.2g") for x in c.get("box_over_paper"))
                    for c in cp.usable if isinstance(c.get("box_over_paper"), list)})
    drives = sorted({c.num("displacement_D") for c in cp.usable
                     if c.num("displacement_D") is not None})
    Is = [c.num("inertial_number") for c in cp.usable if c.num("inertial_number") is not None]
    U0s = sorted({c.num("U0") for c in cp.usable if c.num("U0") is not None})
    seeds = sorted({g.n for g in cp.groups})
    parts = [c.num("particles") for c in cp.usable if c.num("particles") is not None]
    rows += [
        ["box", "140 × 10 × 120 d", "%s (%s of the paper's)" % (", ".join(boxes) or "-",
                                                                ", ".join(fracs) or "-")],
        ["drive length", "40 D (steady after 2 D)",
         ", ".join("%g D" % x for x in drives) or "-"],
        ["drive speed", "quasi-static (no U0 given)",
         "U0 = %s m/s, I = %s-%s%s" % (", ".join("%g" % u for u in U0s) or "-",
                                       fmt(min(Is) if Is else None, "%.2g"),
                                       fmt(max(Is) if Is else None, "%.2g"),
                                       " (above 1e-2: maybe not quasi-static)"
                                       if Is and max(Is) > 1e-2 else "")],
        ["runs per point", "4 (error bars: their standard deviation)",
         ", ".join(str(s) for s in seeds) or "-"],
        ["grains", "≈ 190,000", "%s-%s" % (fmt(min(parts) if parts else None, "%d"),
                                           fmt(max(parts) if parts else None, "%d"))],
    ]
    return ["quantity", "the paper", "this campaign"], rows


def case_table(cp):
    rows = []
    for c in cp.cases:
        def v(key, spec="%.3g", sem=None):
            return pm(c.num(key), c.num(sem) if sem else None, spec) if c.summary else "-"
        rows.append([c.name, c.status + ("" if c.exit_status in (None, 0, -1)
                                         else " (exit %s)" % c.exit_status),
                     c.mode, fmt(c.D_over_d, "%g"), v("h_tilde_over_D"),
                     "-" if c.seed is None else str(c.seed),
                     v("Cd", sem="Cd_sem"), v("lift_over_buoyancy", sem="lift_over_buoyancy_sem"),
                     v("sigma_n_front_over_P0"), v("sigma_n_rear_over_P0"),
                     v("eq4_lift_over_buoyancy"), v("phi_bulk"), v("P0_Pa"),
                     v("inertial_number", "%.2g"), v("particles", "%d"), v("wall_s", "%.3g")])
    return (["case", "status", "mode", "D/d", "h̃/D", "seed", "Cd ± sem", "lift/B ± sem",
             "σn(0)/P0", "σn(π)/P0", "Eq. (4)", "φ", "P0 (Pa)", "I", "particles", "wall s"],
            rows)


def difference_table(cp):
    n_at = {}
    for g in cp.groups:
        for c in g.cases:
            n_at[c.name] = g.n
    rows = []
    for c in cp.cases:
        if c.summary is None:
            rows.append([c.name, "-", "-", "-", "-", "-", "-", "-", "-", "-"])
            continue
        b = c.get("box_d")
        D = c.num("D_over_d")
        frac = c.get("box_over_paper")
        lx_D = float(b[0]) / D if isinstance(b, list) and b and is_number(b[0]) and D else None
        I = c.num("inertial_number")
        diffs = []
        if isinstance(frac, list) and frac and all(is_number(x) for x in frac):
            if any(float(x) < 0.999 for x in frac):
                diffs.append("smaller box")
        disp = c.num("displacement_D")
        if disp is not None and disp < PAPER_DRIVE_D:
            diffs.append("shorter drive")
        if I is not None and I > 1e-2:
            diffs.append("I > 1e-2")
        if n_at.get(c.name, 0) < PAPER_RUNS:
            diffs.append("%d seed%s" % (n_at.get(c.name, 0), "" if n_at.get(c.name) == 1 else "s"))
        if D is not None and not close(D, PAPER_D_OVER_D, 1e-3):
            diffs.append("D/d ≠ 3.3")
        rows.append([c.name, c.box_text(),
                     " × ".join(fmt(float(x), "%.2g") for x in frac)
                     if isinstance(frac, list) else "-",
                     fmt(lx_D, "%.3g"), "%s D" % fmt(disp, "%g"),
                     "%s D" % fmt(c.num("steady_window_D"), "%g"),
                     "%s m/s, I = %s" % (fmt(c.num("U0"), "%g"), fmt(I, "%.2g")),
                     str(n_at.get(c.name, "-")), fmt(c.num("particles"), "%d"),
                     ", ".join(diffs) or "as the paper"])
    return (["case", "box (paper 140 × 10 × 120 d)", "box / paper's", "Lx / D (paper 42)",
             "drive (paper 40 D)", "steady from (paper 2 D)", "U0, inertial number",
             "seeds at its point (paper 4)", "grains (paper ≈ 190,000)", "differs by"], rows)


def numbers_csv(cp):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(NUMBERS_COLUMNS)
    for c in cp.cases:
        row = []
        for col in NUMBERS_COLUMNS:
            if col == "name":
                row.append(c.name)
            elif col == "status":
                row.append(c.status)
            elif col == "summary_from":
                row.append(c.summary_from)
            else:
                v = c.get(col)
                if v is None and c.summary is None and col in ID_FALLBACK:
                    v = c.values.get(ID_FALLBACK[col])
                if v is None:
                    row.append("")
                elif isinstance(v, str):
                    row.append(v)
                elif isinstance(v, bool):
                    row.append("true" if v else "false")
                elif is_number(v):
                    row.append(repr(v))
                else:
                    row.append(json.dumps(v))
        w.writerow(row)
    return buf.getvalue()


# --------------------------------------------------------------------------------------------
# The page: one list of blocks, rendered to HTML and to Markdown
# --------------------------------------------------------------------------------------------

CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  var bad = [], imgs = document.getElementsByTagName('img');
  for (var i = 0; i < imgs.length; i++) {
    var im = imgs[i];
    if (!(im.complete && im.naturalWidth > 0)) bad.push(im.getAttribute('src'));
  }
  var v = bad.length ? 'missing: ' + bad.join(', ') : 'ok';
  document.body.setAttribute('data-images', v);
  var s = document.getElementById('image-check');
  if (s) s.textContent = bad.length ? 'Figures that did not load: ' + bad.join(', ')
                                    : 'All ' + imgs.length + ' figures loaded.';
});
</script>"""

STYLE = """<style>
body { font-family: sans-serif; max-width: 1400px; margin: 1em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 0.5em 0 1.2em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 2px 6px; text-align: left; vertical-align: top; }
th { background: #eee; }
img { max-width: 100%; border: 1px solid #ddd; }
figure { margin: 1em 0 2em; }
figcaption { font-size: 0.9em; max-width: 1100px; }
.note { color: #555; font-size: 0.9em; }
code { background: #f4f4f4; padding: 0 3px; }
</style>"""


def render_html(title, blocks):
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           "<title>%s</title>" % e(title), STYLE, CHECK_SCRIPT, "</head>",
           '<body data-images="pending">', "<h1>%s</h1>" % e(title),
           '<p id="image-check" class="note">Figures not checked yet (the check runs in the '
           'browser once the page has loaded).</p>']
    for b in blocks:
        kind = b[0]
        if kind == "h2":
            out.append("<h2>%s</h2>" % e(b[1]))
        elif kind == "h3":
            out.append("<h3>%s</h3>" % e(b[1]))
        elif kind == "p":
            out.append("<p>%s</p>" % e(b[1]))
        elif kind == "ul":
            out.append("<ul>%s</ul>" % "".join("<li>%s</li>" % e(i) for i in b[1]))
        elif kind == "img":
            _, src, alt, caption = b
            out.append('<figure><img src="%s" alt="%s"><figcaption>%s</figcaption></figure>'
                       % (e(src), e(alt), e(caption)))
        elif kind == "table":
            _, head, rows = b
            out.append("<table><thead><tr>%s</tr></thead><tbody>" % "".join(
                "<th>%s</th>" % e(h) for h in head))
            for r in rows:
                out.append("<tr>%s</tr>" % "".join("<td>%s</td>" % e(str(x)) for x in r))
            out.append("</tbody></table>")
    out += ["</body>", "</html>", ""]
    return "\n".join(out)


def render_md(title, blocks):
    def cell(x):
        return str(x).replace("|", "\\|").replace("\n", " ")
    out = ["# " + title, ""]
    for b in blocks:
        kind = b[0]
        if kind == "h2":
            out += ["## " + b[1], ""]
        elif kind == "h3":
            out += ["### " + b[1], ""]
        elif kind == "p":
            out += [b[1], ""]
        elif kind == "ul":
            out += ["- " + i for i in b[1]] + [""]
        elif kind == "img":
            _, src, alt, caption = b
            out += ["![%s](%s)" % (alt, src), "", caption, ""]
        elif kind == "table":
            _, head, rows = b
            out.append("| " + " | ".join(cell(h) for h in head) + " |")
            out.append("|" + "---|" * len(head))
            for r in rows:
                out.append("| " + " | ".join(cell(x) for x in r) + " |")
            out.append("")
    return "\n".join(out)


# --------------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------------

def build(cp, out_dir, dpi):
    """Draw the figures and write the pages; returns the exit status."""
    status = 0
    ctx = {}
    figure_blocks, missing = [], []
    written = set()
    for name, title, func in FIGURES:
        path = os.path.join(out_dir, name)
        try:
            caption, notes = func(cp, path, dpi, ctx)
        except Unavailable as exc:
            missing.append("%s: not drawn; needs %s." % (title, exc))
            note("%s not drawn: needs %s" % (name, exc))
            continue
        except OSError as exc:
            warn("error: cannot write %s (%s)" % (path, exc))
            missing.append("%s: could not be written (%s)." % (title, exc))
            status = 1
            continue
        except Exception as exc:  # a bug or an unforeseen input: the rest is still written
            traceback.print_exc()
            plt.close("all")
            warn("error: %s failed (%s: %s)" % (name, type(exc).__name__, exc))
            missing.append("%s: failed to draw (%s: %s)." % (title, type(exc).__name__, exc))
            status = 1
            continue
        written.add(name)
        note("wrote %s" % path)
        figure_blocks.append(("h3", title))
        figure_blocks.append(("img", name, title, caption))
        if notes:
            figure_blocks.append(("ul", notes))
    for name in FIGURE_NAMES:   # figures of an earlier report this campaign no longer has
        if name not in written and os.path.isfile(os.path.join(out_dir, name)):
            try:
                os.remove(os.path.join(out_dir, name))
            except OSError:
                pass

    counts = {}
    for c in cp.cases:
        counts[c.status] = counts.get(c.status, 0) + 1
    title = "granlift campaign report: %s" % cp.name
    blocks = [
        ("p", "Campaign %s: %d cases (%s); %d usable in the figures (status done, with a "
              "summary). Campaign file %s; base study %s; varied keys: %s."
         % (cp.name, len(cp.cases), ", ".join("%d %s" % (v, k) for k, v in sorted(counts.items()))
            or "none", len(cp.usable), cp.campaign_file or "-", cp.base or "-",
            ", ".join(cp.varied_keys) or "none")),
        ("p", "Reference: F. Guillard, Y. Forterre, O. Pouliquen, Lift forces in granular media, "
              "Phys. Fluids 26, 043301 (2014), \"the paper\"; conventions and the paper's values "
              "in docs/physics.md. Lift and drag are the forces of the grains on the fixed "
              "cylinder; B = ρ g π D² L/4 is the buoyancy; θ = 0 faces upstream, θ = π/2 points "
              "down. The cases' %s." % cp.box_title()),
    ]
    not_used = [c for c in cp.cases if not c.usable]
    if not_used:
        blocks.append(("h2", "Cases left out of the figures"))
        blocks.append(("ul", ["%s: %s%s%s" % (c.name, c.status,
                                              " (exit %s)" % c.exit_status
                                              if c.exit_status not in (None, -1, 0) else "",
                                              (": " + c.last_line) if c.last_line else
                                              ("" if c.summary else ": no summary.json"))
                              for c in not_used]))
    problems = ["%s: %s" % (c.name, p) for c in cp.cases for p in c.problems]
    if problems:
        blocks.append(("ul", problems))
    blocks.append(("h2", "The numbers against the paper"))
    blocks.append(("p", "The paper's values are those of docs/physics.md section 5 (simulations at "
                        "D/d = 3.3 unless said). Ours: the mean over seeds at the point named, "
                        "± the standard deviation over seeds, or ± the case's own s.e.m. (10 "
                        "block averages) when it has one seed. \"Near h̃/D = 16\": the "
                        "campaign's point with D/d nearest 3.3, then h̃/D nearest 16."))
    head, rows = paper_table(cp, ctx)
    blocks.append(("table", head, rows))
    blocks.append(("h2", "Eq. (4): the lift predicted from the no-gravity stress profile"))
    blocks.append(("p", "Eq. (4): lift/B = (1/π) ∫ σ̃n(θ) sin²θ dθ with σ̃n = σn(g = 0)/P0 "
                        "(eq4_lift_over_buoyancy of the lid_no_gravity case), against the lift "
                        "measured with gravity (lid) at the same h̃/D. Errors: standard "
                        "deviation over seeds, or the case's s.e.m. for one seed."))
    if cp.of_mode("lid_no_gravity"):
        head, rows = eq4_table(cp)
        blocks.append(("table", head, rows))
    else:
        blocks.append(("p", "No lid_no_gravity case: the table needs one per h̃/D (and a lid "
                            "case at the same h̃/D for the measured lift). The paper: ≈ 3.6 "
                            "against ≈ 30 measured at h̃/D = 16."))
    blocks.append(("h2", "Figures"))
    blocks += figure_blocks
    if missing:
        blocks.append(("h3", "Figures not drawn"))
        blocks.append(("ul", missing))
    blocks.append(("h2", "Cases"))
    blocks.append(("p", "Every case of the campaign, from its summary.json (the numbers with full "
                        "precision are in numbers.csv)."))
    head, rows = case_table(cp)
    blocks.append(("table", head, rows))
    blocks.append(("h2", "How each case differs from the paper"))
    blocks.append(("p", "The paper's runs: box 140 × 10 × 120 d (about 190,000 grains), 40 D of "
                        "drive in a 42 D box, steady after 2 D, quasi-static, 4 runs per point, "
                        "D/d = 3.3. A box only a few D long lets the cylinder hold the whole bed "
                        "back: the drag drops below the paper's and the lift can vanish "
                        "(docs/physics.md section 5)."))
    head, rows = difference_table(cp)
    blocks.append(("table", head, rows))

    files = [("index.html", render_html(title, blocks)), ("index.md", render_md(title, blocks)),
             ("numbers.csv", numbers_csv(cp))]
    for name, text in files:
        path = os.path.join(out_dir, name)
        try:
            atomic_write(path, lambda fh, t=text: fh.write(t.encode("utf-8")))
            note("wrote %s" % path)
        except OSError as exc:
            warn("error: cannot write %s (%s)" % (path, exc))
            status = 1
    return status


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="report.py",
        description="Draw a granlift campaign's report (the paper's figures, index.html, "
                    "index.md, numbers.csv) into CAMPAIGN_DIR/report.")
    parser.add_argument("campaign_dir", metavar="CAMPAIGN_DIR",
                        help="a folder written by `granlift campaign ... --out DIR`")
    parser.add_argument("--out", metavar="DIR", help="where to write (default CAMPAIGN_DIR/report)")
    parser.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    args = parser.parse_args(argv)
    try:
        cp = Campaign(args.campaign_dir)
    except NotCampaign as exc:
        warn("error: %s" % exc)
        return 2
    global plot_run, np, plt
    import plot_run as _pr   # exits 3 when numpy/matplotlib are missing
    plot_run = _pr
    np = _pr.np
    plt = _pr.plt
    out_dir = args.out or os.path.join(args.campaign_dir, "report")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        warn("error: cannot create %s (%s)" % (out_dir, exc))
        return 1
    return build(cp, out_dir, args.dpi)


plot_run = np = plt = None

if __name__ == "__main__":
    sys.exit(main())
