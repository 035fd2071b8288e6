#!/usr/bin/python3
"""Compare several granlift lift-study run folders side by side.

Usage:  /usr/bin/python3 analysis/compare_runs.py RUN_DIR [RUN_DIR ...] [--markdown]
            [--json OUT.json] [--figure OUT.png] [--labels a,b,c] [--group-by KEY]

Reads, from each RUN_DIR (written by `granlift run STUDY.toml --out RUN_DIR`):
  summary.json          required: mode, D_over_d, box_d, seed, U0, h_tilde_over_D, phi_bulk,
                        inertial_number, particles, Cd, Cd_sem, lift_over_buoyancy,
                        lift_over_buoyancy_sem, sigma_n_front_over_P0, sigma_n_rear_over_P0,
                        eq4_lift_over_buoyancy, ... (any of them may be missing: shown as "-")
  config.resolved.toml  optional: the [study] inputs (mode, D_over_d, box_d, seed, U0) when
                        summary.json lacks them (older runs), and the keys --group-by may name
                        that only the config holds (depth_over_D, material.friction, ...)

Prints one row per run (aligned text, or a Markdown table with --markdown).  With --group-by KEY
it also prints, per value of KEY, the mean over runs of Cd and lift/buoyancy, the standard error
over runs std/sqrt(n) (sample std, ddof = 1; n >= 2) and the pooled within-run standard error
sqrt(sum sem_i^2)/n: the two ways of combining seeds.  --json writes the table and the groups,
--figure a two-panel PNG (Cd and lift/buoyancy per run with sem error bars, the paper's values as
dashed lines), both atomically (temporary file in the same folder, then os.replace).

Exit status: 0 done; 2 no run given, a bad option, a folder that does not exist or has no
readable summary.json (one line per folder on stderr, nothing printed); 1 an output file cannot
be written; 3 --figure given and numpy or matplotlib cannot be imported.
"""

import argparse
import json
import math
import os
import sys
import tempfile

try:
    import tomllib
except ImportError:  # pragma: no cover - Python < 3.11: no config fallback
    tomllib = None

PROG = "compare_runs"

# The summary.json keys carried into --json (null when missing).
SUMMARY_KEYS = [
    "mode", "D_over_d", "h_over_D", "h_tilde_over_D", "phi_bulk", "P0_Pa", "inertial_number",
    "U0", "seed", "box_d", "particles", "drag_N", "drag_sem_N", "Cd", "Cd_std", "Cd_sem",
    "lift_N", "lift_over_buoyancy", "lift_over_buoyancy_std", "lift_over_buoyancy_sem",
    "sigma_n_front_over_P0", "sigma_n_rear_over_P0", "eq4_lift_over_buoyancy",
    "steady_window_D", "steady_window_end_D", "wall_s", "threads", "ranks",
]
TEXT_KEYS = {"mode"}
# Inputs that config.resolved.toml's [study] section gives when summary.json lacks them.
CONFIG_FALLBACK_KEYS = ["mode", "D_over_d", "box_d", "seed", "U0"]

# The paper's values (Guillard et al. 2014; physics.md section 5) at D/d = 3.3, h~/D = 16.
PAPER_CD = 10.0
PAPER_LIFT_OVER_BUOYANCY = 30.0
PAPER_CONDITIONS = "D/d = 3.3, h\u0303/D = 16"

# Quantities combined per group: (key, its standard-error key, short name).
GROUP_QUANTITIES = [("Cd", "Cd_sem", "Cd"), ("lift_over_buoyancy", "lift_over_buoyancy_sem",
                                             "lift/B")]

FIGURE_DPI = 120
FIGURE_HEIGHT_IN = 6.5


def figure_width_in(n_runs):
    """Figure width in inches: wide enough for the run labels (8 in up to 13 runs)."""
    return max(8.0, 2.0 + 0.45 * n_runs)


class InputError(Exception):
    """A run folder cannot be used (one line, naming the folder)."""


def warn(msg):
    sys.stderr.write("%s: %s\n" % (PROG, msg))


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------

def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def finite(value):
    return is_number(value) and math.isfinite(value)


def read_config(run_dir):
    """config.resolved.toml as a dict, or {} when absent or unreadable (it is only a fallback)."""
    path = os.path.join(run_dir, "config.resolved.toml")
    if tomllib is None or not os.path.isfile(path):
        return {}
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except (OSError, ValueError) as exc:
        warn("warning: %s: cannot read config.resolved.toml (%s); not used" % (run_dir, exc))
        return {}


def check_value(run_dir, key, value, source):
    """Return value, or raise when it has the wrong type for key (None stays None)."""
    if value is None:
        return None
    where = "%s: %s" % (run_dir, source)
    if key in TEXT_KEYS:
        if not isinstance(value, str):
            raise InputError("%s: key %s must be a string, got %r" % (where, key, value))
        return value
    if key == "box_d":
        if (not isinstance(value, list) or len(value) != 3
                or not all(is_number(v) for v in value)):
            raise InputError("%s: key box_d must be a list of 3 numbers, got %r"
                             % (where, value))
        return [float(v) for v in value]
    if key in SUMMARY_KEYS and not is_number(value):
        raise InputError("%s: key %s must be a number, got %r" % (where, key, value))
    return value


def read_run(run_dir):
    """Read one run folder: {'summary': dict, 'config': dict, 'values': {key: value}, ...}."""
    if not os.path.isdir(run_dir):
        raise InputError("%s: no such folder" % run_dir)
    path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(path):
        hint = ""
        if any(os.path.exists(os.path.join(run_dir, f))
               for f in ("forces.csv", "checkpoint.h5", "log.txt")):
            hint = " (the run has not finished, or it stopped early: see its log.txt)"
        raise InputError("%s: no summary.json%s" % (run_dir, hint))
    try:
        with open(path) as fh:
            summary = json.load(fh)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("%s: cannot read summary.json (%s)" % (run_dir, exc))
    except ValueError as exc:
        raise InputError("%s: summary.json is not valid JSON (%s)" % (run_dir, exc))
    if not isinstance(summary, dict):
        raise InputError("%s: summary.json must hold a JSON object, not %s"
                         % (run_dir, type(summary).__name__))
    config = read_config(run_dir)
    study = config.get("study") if isinstance(config.get("study"), dict) else {}
    values = {}
    from_config = []
    for key in SUMMARY_KEYS:
        value = check_value(run_dir, key, summary.get(key), "summary.json")
        if value is None and key in CONFIG_FALLBACK_KEYS and study.get(key) is not None:
            value = check_value(run_dir, key, study[key], "config.resolved.toml [study]")
            from_config.append(key)
        values[key] = value
    return {"run_dir": run_dir, "summary": summary, "config": config, "values": values,
            "from_config": from_config}


def lookup(run, key):
    """Value of KEY for --group-by: summary.json, else config [study], else 'section.key'."""
    if key in run["values"] and run["values"][key] is not None:
        return run["values"][key]
    if run["summary"].get(key) is not None:
        return run["summary"][key]
    study = run["config"].get("study")
    if isinstance(study, dict) and study.get(key) is not None:
        return study[key]
    if "." in key:
        section, sub = key.split(".", 1)
        table = run["config"].get(section)
        if isinstance(table, dict) and table.get(sub) is not None:
            return table[sub]
    return None


def default_labels(run_dirs):
    """Folder names; the paths as given when two folders share a name."""
    names = [os.path.basename(os.path.normpath(os.path.abspath(d))) for d in run_dirs]
    if len(set(names)) == len(names):
        return names
    return [os.path.normpath(d) for d in run_dirs]


# --------------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------------

def fmt_num(value, fmt):
    if value is None:
        return "-"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return fmt % value


def fmt_int(value):
    if value is None:
        return "-"
    if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
        return fmt_num(value, "%g")
    return "%d" % int(value)


def fmt_pm(value, sem, pm):
    """'value ± sem', the sem to 2 significant digits and the value to the same decimal."""
    if value is None or not math.isfinite(value):
        return fmt_num(value, "%.4g")
    if sem is None or not math.isfinite(sem) or sem < 0:
        return "%.4g %s %s" % (value, pm, fmt_num(sem, "%.2g") if sem is not None else "-")
    if sem == 0:
        return "%.4g %s 0" % (value, pm)
    decimals = min(8, max(0, 1 - int(math.floor(math.log10(sem)))))
    return "%.*f %s %.*f" % (decimals, value, pm, decimals, sem)


def fmt_group_value(value):
    if value is None:
        return "-"
    if isinstance(value, (list, tuple)):
        return "x".join(fmt_group_value(v) for v in value)
    if isinstance(value, bool):
        return str(value).lower()
    if is_number(value):
        return fmt_num(value, "%.6g")
    return str(value)


def group_token(value):
    """Hashable grouping token; numbers equal to 12 significant digits fall together."""
    if value is None:
        return ("missing",)
    if isinstance(value, (list, tuple)):
        return ("list",) + tuple(group_token(v) for v in value)
    if isinstance(value, bool):
        return ("bool", value)
    if is_number(value):
        if not math.isfinite(value):
            return ("num", repr(float(value)))
        return ("num", float("%.12g" % value))
    if isinstance(value, dict):
        return ("text", json.dumps(value, sort_keys=True))
    return ("text", str(value))


def table_columns(pm):
    """(header, right-aligned?, cell function of a run's values)."""
    def num(key, fmt):
        return lambda v: fmt_num(v[key], fmt)
    return [
        ("mode", False, lambda v: v["mode"] if v["mode"] is not None else "-"),
        ("D/d", True, num("D_over_d", "%.3g")),
        ("box_d", False, lambda v: "-" if v["box_d"] is None
         else "x".join(fmt_num(c, "%g") for c in v["box_d"])),
        ("seed", True, lambda v: fmt_int(v["seed"])),
        ("U0 m/s", True, num("U0", "%.3g")),
        ("h~/D", True, num("h_tilde_over_D", "%.3g")),
        ("phi", True, num("phi_bulk", "%.3f")),
        ("I", True, num("inertial_number", "%.3g")),
        ("particles", True, lambda v: fmt_int(v["particles"])),
        ("Cd %s sem" % pm, True, lambda v: fmt_pm(v["Cd"], v["Cd_sem"], pm)),
        ("lift/buoyancy %s sem" % pm, True,
         lambda v: fmt_pm(v["lift_over_buoyancy"], v["lift_over_buoyancy_sem"], pm)),
        ("sigma_n(0)/P0", True, num("sigma_n_front_over_P0", "%.3g")),
        ("sigma_n(pi)/P0", True, num("sigma_n_rear_over_P0", "%.3g")),
        ("Eq.4", True, num("eq4_lift_over_buoyancy", "%.3g")),
    ]


def render(headers, right, rows, markdown):
    """Aligned text (two spaces between columns) or a Markdown table."""
    if markdown:
        def esc(cell):
            return cell.replace("|", "\\|")
        lines = ["| " + " | ".join(esc(h) for h in headers) + " |",
                 "|" + "|".join("---:" if r else ":---" for r in right) + "|"]
        lines += ["| " + " | ".join(esc(c) for c in row) + " |" for row in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(row[i]) for row in rows)) if rows else len(h)
              for i, h in enumerate(headers)]

    def line(cells):
        out = [c.rjust(w) if r else c.ljust(w) for c, w, r in zip(cells, widths, right)]
        return "  ".join(out).rstrip()
    return "\n".join([line(headers), line(["-" * w for w in widths])] + [line(r) for r in rows])


# --------------------------------------------------------------------------------------------
# Groups
# --------------------------------------------------------------------------------------------

def combine(values, sems):
    """Mean over runs, s.e. over runs std/sqrt(n) (ddof 1, n >= 2), pooled sqrt(sum sem^2)/n.

    Runs whose value is missing or not finite are left out (n counts the others); the pooled
    s.e. needs a finite sem for each of them."""
    pairs = [(v, s) for v, s in zip(values, sems) if finite(v)]
    n = len(pairs)
    out = {"n": n, "mean": None, "se_runs": None, "se_pooled": None, "std_runs": None}
    if n == 0:
        return out
    mean = sum(v for v, _ in pairs) / n
    out["mean"] = mean
    if n >= 2:
        std = math.sqrt(sum((v - mean) ** 2 for v, _ in pairs) / (n - 1))
        out["std_runs"] = std
        out["se_runs"] = std / math.sqrt(n)
    if all(finite(s) and s >= 0 for _, s in pairs):
        out["se_pooled"] = math.sqrt(sum(s * s for _, s in pairs)) / n
    return out


def make_groups(runs, labels, key):
    order = []
    members = {}
    for i, run in enumerate(runs):
        value = lookup(run, key)
        token = group_token(value)
        if token not in members:
            members[token] = []
            order.append((token, value))
        members[token].append(i)
    groups = []
    for token, value in order:
        idx = members[token]
        group = {"key": key, "value": value, "value_text": fmt_group_value(value),
                 "n_runs": len(idx), "labels": [labels[i] for i in idx], "runs": idx}
        for qkey, skey, _ in GROUP_QUANTITIES:
            group[qkey] = combine([runs[i]["values"][qkey] for i in idx],
                                  [runs[i]["values"][skey] for i in idx])
        groups.append(group)
    return groups


def render_groups(groups, key, markdown):
    headers = [key, "n"]
    right = [False, True]
    for _, _, name in GROUP_QUANTITIES:
        headers += ["%s mean" % name, "%s s.e. runs" % name, "%s s.e. pooled" % name]
        right += [True, True, True]
    rows = []
    notes = []
    for g in groups:
        row = [g["value_text"], "%d" % g["n_runs"]]
        for qkey, _, name in GROUP_QUANTITIES:
            st = g[qkey]
            row += [fmt_num(st["mean"], "%.4g"), fmt_num(st["se_runs"], "%.2g"),
                    fmt_num(st["se_pooled"], "%.2g")]
            if st["n"] != g["n_runs"]:
                notes.append("%s = %s: %s missing in %d of %d runs; its mean uses %d"
                             % (key, g["value_text"], name, g["n_runs"] - st["n"], g["n_runs"],
                                st["n"]))
        rows.append(row)
    title = ("Groups by %s: mean over runs; s.e. runs = std/sqrt(n) (ddof 1, n >= 2); "
             "s.e. pooled = sqrt(sum sem^2)/n" % key)
    text = render(headers, right, rows, markdown)
    if markdown:
        out = "**%s**\n\n%s" % (title, text)
        if notes:
            out += "\n\n" + "\n".join("- " + n for n in notes)
        return out
    out = title + "\n" + text
    if notes:
        out += "\n" + "\n".join("note: " + n for n in notes)
    return out


# --------------------------------------------------------------------------------------------
# Output files
# --------------------------------------------------------------------------------------------

def json_clean(value):
    """NaN and infinities become null, so that the file is strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_clean(v) for v in value]
    return value


def atomic_write(path, write):
    """Call write(binary file handle) on a temporary file next to path, then os.replace."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def json_document(runs, labels, groups, group_key):
    rows = []
    for label, run in zip(labels, runs):
        row = {"label": label, "run_dir": run["run_dir"]}
        row.update(run["values"])
        row["from_config"] = list(run["from_config"])
        rows.append(row)
    out_groups = []
    for g in groups:
        entry = {"key": g["key"], "value": g["value"], "n": g["n_runs"], "labels": g["labels"]}
        for qkey, _, _ in GROUP_QUANTITIES:
            entry[qkey] = g[qkey]
        out_groups.append(entry)
    return json_clean({"runs": rows, "group_by": group_key, "groups": out_groups,
                       "paper": {"Cd": PAPER_CD,
                                 "lift_over_buoyancy": PAPER_LIFT_OVER_BUOYANCY,
                                 "D_over_d": 3.3, "h_tilde_over_D": 16.0}})


def import_plotting():
    """(numpy, pyplot), or None after a message on stderr."""
    try:
        import numpy as np
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        warn("cannot import numpy/matplotlib for --figure (%s); install Debian's "
             "python3-numpy and python3-matplotlib" % exc)
        return None
    return np, plt


def draw_figure(plotting, runs, labels, groups, group_key, path):
    np, plt = plotting
    n = len(runs)
    x = np.arange(n, dtype=float)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(figure_width_in(n), FIGURE_HEIGHT_IN),
                             dpi=FIGURE_DPI, constrained_layout=True)
    colour_of = ["C0"] * n
    if groups:
        for gi, g in enumerate(groups):
            for i in g["runs"]:
                colour_of[i] = "C%d" % (gi % 10)
    panels = [
        (axes[0], "Cd", "Cd_sem", "Cd = drag / (\u03c1 g h\u0303 D L)", PAPER_CD,
         "paper: Cd \u2248 %g (%s)" % (PAPER_CD, PAPER_CONDITIONS)),
        (axes[1], "lift_over_buoyancy", "lift_over_buoyancy_sem", "lift / buoyancy",
         PAPER_LIFT_OVER_BUOYANCY,
         "paper: lift \u2248 %g \u00d7 buoyancy (%s)" % (PAPER_LIFT_OVER_BUOYANCY,
                                                          PAPER_CONDITIONS)),
    ]
    for ax, key, skey, ylabel, ref, ref_label in panels:
        ax.axhline(ref, color="k", ls="--", lw=1.2, zorder=1, label=ref_label)
        if key == "lift_over_buoyancy":
            ax.axhline(0.0, color="0.5", lw=0.6, zorder=1)
        for i, run in enumerate(runs):
            v = run["values"][key]
            s = run["values"][skey]
            if not finite(v):
                continue
            yerr = [[s], [s]] if finite(s) and s >= 0 else None
            ax.errorbar([x[i]], [v], yerr=yerr, fmt="o", color=colour_of[i], ms=6, capsize=4,
                        lw=1.3, zorder=3)
        for gi, g in enumerate(groups or []):
            st = g[key]
            if st["mean"] is None:
                continue
            xs = [x[i] for i in g["runs"]]
            lo, hi = min(xs) - 0.35, max(xs) + 0.35
            colour = "C%d" % (gi % 10)
            se = st["se_runs"] if st["se_runs"] is not None else st["se_pooled"]
            if se is not None:
                ax.fill_between([lo, hi], st["mean"] - se, st["mean"] + se, color=colour,
                                alpha=0.15, lw=0, zorder=0)
            ax.hlines(st["mean"], lo, hi, colors=colour, lw=2.0, zorder=2,
                      label="%s = %s: mean %s (n = %d)"
                      % (group_key, g["value_text"],
                         fmt_pm(st["mean"], se, "\u00b1") if se is not None
                         else fmt_num(st["mean"], "%.4g"), st["n"]))
        ax.set_ylabel(ylabel)
        ax.grid(True, axis="y", lw=0.3, alpha=0.6)
        ax.legend(loc="best", fontsize=8, framealpha=0.85)
    axes[-1].set_xticks(x)
    axes[-1].set_xticklabels(labels, rotation=30, ha="right", fontsize=9)
    axes[-1].set_xlim(-0.6, n - 0.4)
    axes[0].set_title("granlift runs compared (error bars: standard error of each run's mean"
                      "%s)" % ("; bands: s.e. over runs per group" if groups else ""),
                      fontsize=10)

    def write(fh):
        fig.savefig(fh, format="png", dpi=FIGURE_DPI)
    try:
        atomic_write(path, write)
    finally:
        plt.close(fig)


# --------------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------------

def plus_minus():
    """'±' when stdout can print it, else '+-'."""
    encoding = getattr(sys.stdout, "encoding", None) or "ascii"
    try:
        "\u00b1".encode(encoding)
        return "\u00b1"
    except (UnicodeEncodeError, LookupError):
        return "+-"


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="compare_runs.py",
        description="Compare granlift lift-study run folders: one row per run, optional "
                    "per-group means (seeds combined), JSON and a figure.")
    parser.add_argument("run_dirs", metavar="RUN_DIR", nargs="+",
                        help="output folder of `granlift run STUDY.toml --out RUN_DIR`")
    parser.add_argument("--markdown", action="store_true", help="print Markdown tables")
    parser.add_argument("--json", metavar="OUT.json", help="write the table and groups as JSON")
    parser.add_argument("--figure", metavar="OUT.png",
                        help="write a PNG: Cd and lift/buoyancy per run with sem error bars")
    parser.add_argument("--labels", metavar="a,b,c",
                        help="comma-separated run labels, one per RUN_DIR (default: folder "
                             "names)")
    parser.add_argument("--group-by", metavar="KEY",
                        help="summary.json key (or config [study] key, or section.key of "
                             "config.resolved.toml) whose values group the runs, e.g. mode, U0")
    args = parser.parse_args(argv)

    # Everything is read and checked before anything is printed or written.
    runs = []
    errors = []
    for run_dir in args.run_dirs:
        try:
            runs.append(read_run(run_dir))
        except InputError as exc:
            errors.append(str(exc))
    if errors:
        for e in errors:
            sys.stderr.write("%s: error: %s\n" % (PROG, e))
        return 2

    if args.labels is not None:
        labels = [s.strip() for s in args.labels.split(",")]
        if len(labels) != len(runs):
            sys.stderr.write("%s: error: --labels gives %d label%s for %d run folder%s\n"
                             % (PROG, len(labels), "" if len(labels) == 1 else "s", len(runs),
                                "" if len(runs) == 1 else "s"))
            return 2
        if any(not s for s in labels):
            sys.stderr.write("%s: error: --labels has an empty label\n" % PROG)
            return 2
    else:
        labels = default_labels(args.run_dirs)

    groups = []
    if args.group_by:
        if all(lookup(run, args.group_by) is None for run in runs):
            sys.stderr.write("%s: error: --group-by %s: no run has this key in summary.json or "
                             "config.resolved.toml\n" % (PROG, args.group_by))
            return 2
        groups = make_groups(runs, labels, args.group_by)

    plotting = None
    if args.figure:
        plotting = import_plotting()
        if plotting is None:
            return 3

    pm = plus_minus()
    columns = table_columns(pm)
    headers = ["label"] + [c[0] for c in columns]
    right = [False] + [c[1] for c in columns]
    rows = [[label] + [c[2](run["values"]) for c in columns] for label, run in zip(labels, runs)]
    text = render(headers, right, rows, args.markdown)
    if groups:
        text += "\n\n" + render_groups(groups, args.group_by, args.markdown)
    fallback = ["%s (%s)" % (label, ", ".join(run["from_config"]))
                for label, run in zip(labels, runs) if run["from_config"]]
    sys.stdout.write(text + "\n")
    sys.stdout.flush()
    if fallback:
        warn("taken from config.resolved.toml: " + "; ".join(fallback))

    status = 0
    if args.json:
        doc = json_document(runs, labels, groups, args.group_by)
        try:
            atomic_write(args.json, lambda fh: fh.write(
                (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode("utf-8")))
            warn("wrote %s" % args.json)
        except OSError as exc:
            sys.stderr.write("%s: error: cannot write %s (%s)\n" % (PROG, args.json, exc))
            status = 1
    if args.figure:
        try:
            draw_figure(plotting, runs, labels, groups, args.group_by, args.figure)
            warn("wrote %s" % args.figure)
        except OSError as exc:
            sys.stderr.write("%s: error: cannot write %s (%s)\n" % (PROG, args.figure, exc))
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
