#!/usr/bin/python3
"""The gap study's table (docs/gap.md): each ingredient against the baseline, per mode.

Reads a campaign folder's cases.csv (granlift campaign configs/campaigns/gap.toml), whose case
names are INGREDIENT-MODE-sSEED, and prints a Markdown table: per ingredient and mode the done
cases' mean Cd, lift/buoyancy, sigma_n(0)/P0, Eq. (4) lift/buoyancy and phi_bulk over the seeds,
with standard errors (Cd and lift: the cases' own standard errors combined, sqrt(sum s.e.^2) / n;
the others: the spread over the seeds, s / sqrt(n), when there are two or more), and the lift
relative to the baseline's in the same mode (its error propagated from both).

    gap_table.py out/gap                        # the table on stdout
    gap_table.py out/gap --json                 # the same numbers as JSON
    gap_table.py out/gap --figure gap_lift.png  # also the figure: each ingredient's lift and
                                                # drag over the baseline's, per mode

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


def rows_of(folder):
    """[{ingredient, mode, seeds, quantity: (mean, error), ...}] of the done cases."""
    path = os.path.join(folder, "cases.csv")
    with open(path, encoding="utf-8", newline="") as fh:
        cases = [c for c in csv.DictReader(fh) if c.get("status") == "done"]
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
    return rows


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
            ["lift / baseline's", "Cd / baseline's"])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["ingredient"], r["mode"], str(r["seeds"])]
        cells += [text(r[c], 4 if c == "phi_bulk" else 3) for c, _, _ in QUANTITIES]
        cells += [text(r["lift_over_baseline"]), text(r["Cd_over_baseline"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def draw(rows, path):
    """Bars of each ingredient's lift and Cd over the baseline's, one panel per mode (with the
    errors of the ratios); the baseline's line at 1."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    modes = sorted({r["mode"] for r in rows})
    fig, axes = plt.subplots(1, len(modes), figsize=(5.5 * len(modes), 4.2), squeeze=False)
    for ax, mode in zip(axes[0], modes):
        mine = [r for r in rows if r["mode"] == mode and r["ingredient"] != "baseline"]
        base = next((r for r in rows if r["mode"] == mode and r["ingredient"] == "baseline"), None)
        names = [r["ingredient"] for r in mine]
        for k, (key, label, colour) in enumerate((("lift_over_buoyancy", "lift", "tab:blue"),
                                                  ("Cd", "drag (Cd)", "tab:orange"))):
            ratios = [relative(r[key], base[key]) if base else (None, None) for r in mine]
            xs = [i + (k - 0.5) * 0.38 for i in range(len(mine))]
            ax.bar(xs, [v if v is not None else 0.0 for v, _ in ratios], width=0.36,
                   yerr=[e if e is not None else 0.0 for _, e in ratios], capsize=3,
                   color=colour, label=label)
        ax.axhline(1.0, color="black", linewidth=1)
        ax.set_xticks(range(len(mine)))
        ax.set_xticklabels(names)
        ax.set_ylabel("over the baseline's")
        ax.set_title("%s: each ingredient against the paper's model" % mode)
        ax.legend(loc="best")
        if not mine:
            ax.text(0.5, 0.5, "no ingredient case done yet", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.replace(tmp, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder", help="the campaign folder (holds cases.csv)")
    parser.add_argument("--json", action="store_true", help="JSON instead of Markdown")
    parser.add_argument("--figure", help="also draw the ratios to the baseline into this PNG")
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
