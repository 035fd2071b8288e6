#!/usr/bin/python3
"""The gap study's table (docs/gap.md): each ingredient against the baseline, per mode.

Reads a campaign folder's cases.csv (granlift campaign configs/campaigns/gap.toml), whose case
names are INGREDIENT-MODE-sSEED, and prints a Markdown table: per ingredient and mode the done
cases' mean Cd, lift/buoyancy, sigma_n(0)/P0, Eq. (4) lift/buoyancy, phi_bulk, the friction
the flow mobilises and the bed's lateral stress coefficient (mu flow, K far: bed_stress.py,
from each case's fields.h5) over the seeds,
with standard errors (Cd and lift: the cases' own standard errors combined, sqrt(sum s.e.^2) / n;
the others: the spread over the seeds, s / sqrt(n), when there are two or more), and against the
baseline's in the same mode: the lift's difference (in buoyancies) and its ratio, the drag's
ratio (errors propagated from both). A lift ratio is given only where the baseline's lift is
resolved (more than twice its error from zero: without bulk gravity it is about zero).

    gap_table.py out/gap                        # the table on stdout
    gap_table.py out/gap --json                 # the same numbers as JSON
    gap_table.py out/gap --figure gap_lift.png  # also the figure: each ingredient's lift,
                                                # drag and mu flow, the baseline's band, per mode
    gap_table.py out/gap --stress-figure s.png    # also Cd and the lift against mu flow, K far

Exit status: 0, or 2 when the folder has no cases.csv or no done case.
"""

import argparse
import csv
import json
import math
import os
import re
import sys

NAME = re.compile(r"^(?P<ingredient>.+)-(?P<mode>lid_no_gravity|lid|free_surface)-s(?P<seed>\d+)$")
QUANTITIES = [  # (cases.csv column, its s.e. column or None, table heading)
    ("Cd", "Cd_sem", "Cd"),
    ("lift_over_buoyancy", "lift_over_buoyancy_sem", "lift / buoyancy"),
    ("sigma_n_front_over_P0", None, "σn(0)/P0"),
    ("eq4_lift_over_buoyancy", None, "Eq. (4)"),
    ("phi_bulk", None, "φ"),
    ("mu_flow", None, "μ flow"),   # from the case's fields (bed_stress.py), not cases.csv
    ("K_far", None, "K far"),      # likewise
]


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def mean_and_error(values, errors):
    """Mean of `values`; its error from the cases' own `errors` if given, else the spread."""
    n = len(values)
    mean = sum(values) / n
    if errors is not None and all(e is not None for e in errors):
        return mean, math.sqrt(sum(e * e for e in errors)) / n
    if n < 2:
        return mean, None
    spread = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, spread / math.sqrt(n)


def with_bed_stress(case, folder):
    """The case's row with mu_flow and K_far, the friction its flow mobilises and its bed's
    lateral stress coefficient (bed_stress.py), from its folder's fields; without them (or
    numpy and h5py) the row is left without them."""
    try:
        import bed_stress
        case["mu_flow"], case["K_far"] = bed_stress.bed_stress(
            os.path.join(folder, "cases", case["name"]))
    except (ImportError, SystemExit) as exc:
        print("gap_table: no μ flow or K far (%s)" % exc, file=sys.stderr)
    except bed_stress.NoBedStress as exc:
        print("gap_table: %s: no μ flow or K far (%s)" % (case["name"], exc), file=sys.stderr)
    return case


def rows_of(folder):
    """[{ingredient, mode, seeds, quantity: (mean, error), ...}] of the done cases."""
    path = os.path.join(folder, "cases.csv")
    with open(path, encoding="utf-8", newline="") as fh:
        cases = [with_bed_stress(c, folder) for c in csv.DictReader(fh)
                 if c.get("status") == "done"]
    groups = {}
    for c in cases:
        m = NAME.match(c["name"])
        if m:
            groups.setdefault((m["ingredient"], m["mode"]), []).append(c)
    rows = []
    for (ingredient, mode), members in groups.items():
        row = {"ingredient": ingredient, "mode": mode, "seeds": len(members)}
        for column, sem, _ in QUANTITIES:
            values = [number(c.get(column)) for c in members]
            if any(v is None for v in values):
                row[column] = (None, None)
                continue
            errors = [number(c.get(sem)) for c in members] if sem else None
            row[column] = mean_and_error(values, errors)
        rows.append(row)
    order = {"baseline": 0}
    rows.sort(key=lambda r: (r["mode"], order.get(r["ingredient"], 1), r["ingredient"]))
    for r in rows:
        base = next((b for b in rows if b["mode"] == r["mode"] and b["ingredient"] == "baseline"),
                    None)
        for quantity, key in (("lift_over_buoyancy", "lift_over_baseline"),
                              ("Cd", "Cd_over_baseline")):
            if r is base:  # exactly 1: the error of a ratio holds for independent quantities
                r[key] = (1.0, None)
            else:
                r[key] = relative(r[quantity], base[quantity] if base else (None, None))
        lift_base = base["lift_over_buoyancy"] if base else (None, None)
        if not resolved(lift_base):
            r["lift_over_baseline"] = (None, None)
        r["lift_minus_baseline"] = ((0.0, None) if r is base
                                    else difference(r["lift_over_buoyancy"], lift_base))
    return rows


def resolved(pair):
    """Whether a mean is more than twice its error from zero (a mean without error is)."""
    mean, error = pair
    return mean is not None and (error is None or abs(mean) > 2.0 * error)


def difference(value, base):
    """value - base with the errors added in quadrature, (None, None) without a base."""
    (v, ve), (b, be) = value, base
    if v is None or b is None:
        return None, None
    return v - b, (math.hypot(ve, be) if ve is not None and be is not None else None)


def relative(value, base):
    """value / base with the error of a ratio, (None, None) without a base."""
    (v, ve), (b, be) = value, base
    if v is None or b is None or b == 0:
        return None, None
    ratio = v / b
    if ve is None or be is None:
        return ratio, None
    return ratio, abs(ratio) * math.sqrt((ve / v) ** 2 + (be / b) ** 2) if v else abs(ve / b)


def text(pair, digits=3):
    mean, error = pair
    if mean is None:
        return "–"
    return ("%.*g ± %.2g" % (digits, mean, error)) if error is not None else "%.*g" % (digits, mean)


def markdown(rows):
    head = (["ingredient", "mode", "seeds"] + [h for _, _, h in QUANTITIES] +
            ["lift − baseline's", "lift / baseline's", "Cd / baseline's"])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["ingredient"], r["mode"], str(r["seeds"])]
        cells += [text(r[c], 4 if c == "phi_bulk" else 3) for c, _, _ in QUANTITIES]
        cells += [text(r["lift_minus_baseline"]), text(r["lift_over_baseline"]),
                  text(r["Cd_over_baseline"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_run():
    """analysis/plot_run.py: matplotlib (Agg) and its atomic figure writer, imported for the
    figures only (the table needs the standard library alone)."""
    import plot_run as module
    return module


def save(fig, path):
    """The figure into `path`, atomically, then closed."""
    plot_run().save_atomic(fig, path, 120)


def draw(rows, path):
    """Per mode (a column), the lift/buoyancy, Cd and mu flow (rows) of the baseline and each
    ingredient with their errors, the baseline's value and error as a band across; the lift
    also read against the baseline's (the right axis) where the baseline's is resolved."""
    plt = plot_run().plt
    modes = sorted({r["mode"] for r in rows})
    quantities = (("lift_over_buoyancy", "lift / buoyancy", "tab:blue"),
                  ("Cd", "Cd", "tab:orange"),
                  ("mu_flow", "μ flow (|τ|/P where it shears)", "tab:green"))
    fig, axes = plt.subplots(len(quantities), len(modes), figsize=(6.0 * len(modes), 10.0),
                             squeeze=False)
    for col, mode in enumerate(modes):
        mine = [r for r in rows if r["mode"] == mode]
        base = next((r for r in mine if r["ingredient"] == "baseline"), None)
        names = ["%s (%d)" % (r["ingredient"], r["seeds"]) for r in mine]
        for row, (key, label, colour) in enumerate(quantities):
            ax = axes[row][col]
            values = [r.get(key, (None, None)) for r in mine]
            ax.bar(range(len(mine)), [v if v is not None else 0.0 for v, _ in values],
                   yerr=[e if e is not None else 0.0 for _, e in values], capsize=3,
                   color=[("0.6" if r is base else colour) for r in mine])
            if base and base.get(key, (None, None))[0] is not None:
                mean, error = base[key]
                ax.axhline(mean, color="black", linewidth=1)
                if error:
                    ax.axhspan(mean - error, mean + error, color="0.85", zorder=0)
            ax.axhline(0.0, color="0.3", linewidth=0.6)
            ax.set_xticks(range(len(mine)))
            ax.set_xticklabels(names, rotation=30, ha="right")
            ax.set_ylabel(label)
            if row == 0:
                ax.set_title("%s: each ingredient against the paper's model (grey)" % mode)
                if base and resolved(base[key]):
                    scale = base[key][0]
                    right = ax.secondary_yaxis("right", functions=(lambda v: v / scale,
                                                                   lambda v: v * scale))
                    right.set_ylabel("lift / baseline's")
    fig.tight_layout()
    save(fig, path)


def ingredient_colours(names, palette):
    """{ingredient: colour}: the baseline grey, the others (sorted) the 20-colour palette's dark
    shades first, then its light ones; distinct for up to 20 ingredients, then repeating."""
    others = sorted(set(names) - {"baseline"})
    colour = {name: palette[(2 * k + (k // 10) % 2) % 20] for k, name in enumerate(others)}
    colour["baseline"] = "0.35"
    return colour


def draw_against_bed_stress(rows, path):
    """Cd and lift/buoyancy (rows) against mu flow and K far (columns), a point per ingredient
    and mode that has them: whether the ingredients move the forces through the friction they
    give the flow or through the stress the bed carries. Each ingredient has its colour (the
    baseline grey), each mode its marker, named once in a legend beside the panels."""
    plt = plot_run().plt
    fig, axes = plt.subplots(2, 2, figsize=(12.5, 8.5), squeeze=False)
    marker = {"lid": "o", "lid_no_gravity": "s", "free_surface": "^"}
    colour = ingredient_colours({r["ingredient"] for r in rows}, plt.get_cmap("tab20").colors)
    causes = (("mu_flow", "μ flow: |τ|/P where the grains shear about the cylinder"),
              ("K_far", "K far: σxx/σzz of the bed away from the cylinder"))
    forces = (("Cd", "Cd"), ("lift_over_buoyancy", "lift / buoyancy"))
    for row, (key, label) in enumerate(forces):
        for col, (cause, cause_label) in enumerate(causes):
            ax = axes[row][col]
            for r in rows:
                (x, xe), (y, ye) = r.get(cause, (None, None)), r.get(key, (None, None))
                if x is None or y is None:
                    continue
                ax.errorbar([x], [y], xerr=[xe or 0.0], yerr=[ye or 0.0], capsize=3,
                            fmt=marker[r["mode"]], color=colour[r["ingredient"]],
                            label="%s (%s)" % (r["ingredient"], r["mode"]))
            ax.set_xlabel(cause_label)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    axes[0][0].set_title("each ingredient's forces against the flow's friction")
    axes[0][1].set_title("against the bed's lateral stress")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.tight_layout(rect=(0.0, 0.0, 0.8, 1.0))
    if handles:
        fig.legend(handles, labels, loc="center left", bbox_to_anchor=(0.8, 0.5), fontsize=8,
                   frameon=False)
    save(fig, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder", help="the campaign folder (holds cases.csv)")
    parser.add_argument("--json", action="store_true", help="JSON instead of Markdown")
    parser.add_argument("--figure", help="also draw the lift and drag per ingredient into this PNG")
    parser.add_argument("--stress-figure",
                        help="also draw Cd and the lift against mu flow and K far into this PNG")
    args = parser.parse_args()
    try:
        rows = rows_of(args.folder)
    except FileNotFoundError:
        print("gap_table: no cases.csv in %s" % args.folder, file=sys.stderr)
        return 2
    if not rows:
        print("gap_table: no done case in %s" % args.folder, file=sys.stderr)
        return 2
    sys.stdout.write(json.dumps(rows, indent=1) + "\n" if args.json else markdown(rows))
    if args.figure:
        draw(rows, args.figure)
    if args.stress_figure:
        draw_against_bed_stress(rows, args.stress_figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
