"""Tests of analysis/compare_runs.py on synthetic run folders with known numbers.

Run with:  /usr/bin/python3 -m unittest discover -s tests/analysis
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

from png_util import png_size  # tests/analysis is on sys.path

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.normpath(os.path.join(HERE, "..", "..", "analysis", "compare_runs.py"))
N_COLUMNS = 15  # label + 14 quantities

# Three lid seeds, one lid_no_gravity run, one older run (few keys; the rest in its config).
RUNS = {
    "lid_s1": dict(mode="lid", seed=1, Cd=10.0, Cd_sem=0.3, lift_over_buoyancy=28.0,
                   lift_over_buoyancy_sem=3.0, U0=0.02),
    "lid_s2": dict(mode="lid", seed=2, Cd=11.0, Cd_sem=0.4, lift_over_buoyancy=34.0,
                   lift_over_buoyancy_sem=4.0, U0=0.02),
    # U0 off by round-off (e.g. from --set arithmetic): must still group with 0.02
    "lid_s3": dict(mode="lid", seed=3, Cd=12.0, Cd_sem=0.5, lift_over_buoyancy=31.0,
                   lift_over_buoyancy_sem=5.0, U0=0.020000000000000004),
    "nog_s1": dict(mode="lid_no_gravity", seed=1, Cd=9.0, Cd_sem=0.5, lift_over_buoyancy=2.0,
                   lift_over_buoyancy_sem=1.0, U0=0.01),
}
ORDER = ["lid_s1", "lid_s2", "lid_s3", "nog_s1"]


def full_summary(**over):
    s = {
        "mode": "lid", "D_over_d": 3.3, "h_over_D": 3.0, "h_tilde_over_D": 16.0,
        "phi_bulk": 0.6, "rho_bulk": 1500.0, "P0_Pa": 1165.0, "inertial_number": 0.0042,
        "U0": 0.02, "seed": 1, "box_d": [84.0, 6.0, 50.0], "particles": 23298,
        "drag_N": 0.5, "drag_sem_N": 0.01, "drag_std_N": 0.05, "Cd": 10.0, "Cd_std": 1.0,
        "Cd_sem": 0.3, "lift_N": 0.05, "lift_std_N": 0.04, "lift_over_buoyancy": 28.0,
        "lift_over_buoyancy_std": 10.0, "lift_over_buoyancy_sem": 3.0,
        "sigma_n_front_over_P0": 14.5, "sigma_n_rear_over_P0": 0.025,
        "eq4_lift_over_buoyancy": 3.6, "steady_window_D": 2.0, "steady_window_end_D": 10.0,
        "wall_s": 1234.5, "threads": 2,
    }
    s.update(over)
    return s


def write_run(folder, summary, config=None, forces=True):
    os.makedirs(folder, exist_ok=True)
    if summary is not None:
        with open(os.path.join(folder, "summary.json"), "w") as fh:
            if isinstance(summary, str):
                fh.write(summary)
            else:
                json.dump(summary, fh, indent=2)
    if forces:
        with open(os.path.join(folder, "forces.csv"), "w") as fh:
            fh.write("step,time_s,displacement_D,drag_N,lift_N,force_y_N,contacts\n")
            for i in range(5):
                fh.write("%d,%g,%g,0.5,0.05,0.0,40\n" % (100 * i, 1e-3 * i, 0.1 * i))
    if config is not None:
        with open(os.path.join(folder, "config.resolved.toml"), "w") as fh:
            fh.write(config)


OLD_CONFIG = """# Resolved study configuration
[study]
mode = "free_surface"
D_over_d = 3.3
box_d = [48.0, 6.0, 30.0]
depth_over_D = 5.0
U0 = 0.03
seed = 7

[material]
friction = 0.5
"""


def run_script(*args, env=None):
    return subprocess.run([sys.executable, SCRIPT] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=300,
                          env=env)



def markdown_tables(text):
    """Lists of rows (lists of cells) of the Markdown tables in text, separator rows dropped."""
    tables, current = [], None
    for line in text.splitlines():
        if line.startswith("|"):
            if current is None:
                current = []
                tables.append(current)
            cells = [c.strip() for c in line.strip()[1:-1].split(" | ")]
            if not re.fullmatch(r"\|(:?-{3,}:?\|)+", line.strip()):
                current.append(cells)
        else:
            current = None
    return tables


def text_rows(text):
    """Cells of the first text table (columns are separated by 2 or more spaces)."""
    lines = text.split("\n\n")[0].splitlines()
    return [re.split(r"\s{2,}", ln.strip()) for ln in lines]


def strict_json(path):
    def no_constants(name):
        raise ValueError("non-strict JSON constant %s" % name)
    with open(path) as fh:
        return json.load(fh, parse_constant=no_constants)


class CompareRunsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="compare_runs_test_")
        self.dirs = []
        for name in ORDER:
            folder = os.path.join(self.tmp, name)
            write_run(folder, full_summary(**RUNS[name]))
            self.dirs.append(folder)
        self.old = os.path.join(self.tmp, "old_run")
        write_run(self.old, {"mode": None, "Cd": 8.25, "lift_over_buoyancy": 12.0,
                             "particles": 6568.0, "phi_bulk": 0.59},
                  config=OLD_CONFIG)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    # ---------------------------------------------------------------- table

    def test_text_table_values(self):
        res = run_script(*self.dirs)
        self.assertEqual(res.returncode, 0, res.stderr)
        lines = res.stdout.splitlines()
        # aligned: header, rule and the 4 rows have the same length (last column right-aligned)
        self.assertEqual(len(lines), 2 + len(ORDER))
        self.assertEqual(len(set(len(ln) for ln in lines)), 1, res.stdout)
        rows = text_rows(res.stdout)
        self.assertEqual(rows[0], ["label", "mode", "D/d", "box_d", "seed", "U0 m/s", "h~/D",
                                   "phi", "I", "particles", "Cd \u00b1 sem",
                                   "lift/buoyancy \u00b1 sem", "sigma_n(0)/P0",
                                   "sigma_n(pi)/P0", "Eq.4"])
        self.assertEqual(rows[2], ["lid_s1", "lid", "3.3", "84x6x50", "1", "0.02", "16",
                                   "0.600", "0.0042", "23298", "10.00 \u00b1 0.30",
                                   "28.0 \u00b1 3.0", "14.5", "0.025", "3.6"])
        self.assertEqual(rows[5][0:2], ["nog_s1", "lid_no_gravity"])
        self.assertEqual(rows[5][10:12], ["9.00 \u00b1 0.50", "2.0 \u00b1 1.0"])

    def test_sem_sets_the_decimals(self):
        d = os.path.join(self.tmp, "precise")
        write_run(d, full_summary(Cd=6.474320647, Cd_sem=0.017248, lift_over_buoyancy=7.398227,
                                  lift_over_buoyancy_sem=15.6))
        res = run_script(d)
        self.assertEqual(res.returncode, 0, res.stderr)
        row = text_rows(res.stdout)[2]
        self.assertEqual(row[10:12], ["6.474 \u00b1 0.017", "7 \u00b1 16"])

    def test_missing_keys_print_dash_and_config_fills_inputs(self):
        res = run_script(self.dirs[0], self.old, "--markdown")
        self.assertEqual(res.returncode, 0, res.stderr)
        (table,) = markdown_tables(res.stdout)
        old = dict(zip(table[0], table[2]))
        # from config.resolved.toml [study]: mode (null in the summary), D/d, box, seed, U0
        self.assertEqual([old[k] for k in ("mode", "D/d", "box_d", "seed", "U0 m/s")],
                         ["free_surface", "3.3", "48x6x30", "7", "0.03"])
        self.assertEqual(old["particles"], "6568")
        self.assertEqual(old["phi"], "0.590")
        for key in ("h~/D", "I", "sigma_n(0)/P0", "sigma_n(pi)/P0", "Eq.4"):
            self.assertEqual(old[key], "-", key)
        self.assertEqual(old["Cd \u00b1 sem"], "8.25 \u00b1 -")
        self.assertEqual(old["lift/buoyancy \u00b1 sem"], "12 \u00b1 -")
        self.assertIn("taken from config.resolved.toml: old_run (mode, D_over_d, U0, seed, "
                      "box_d)", res.stderr)

    def test_markdown_shape(self):
        res = run_script(*self.dirs, "--markdown", "--group-by", "mode")
        self.assertEqual(res.returncode, 0, res.stderr)
        lines = res.stdout.splitlines()
        self.assertRegex(lines[1], r"^\|(:---|---:)(\|(:---|---:)){%d}\|$" % (N_COLUMNS - 1))
        self.assertTrue(lines[1].startswith("|:---|:---|---:|:---|"))
        for ln in lines[0:2 + len(ORDER)]:
            self.assertTrue(ln.startswith("|") and ln.endswith("|"), ln)
        runs_table, group_table = markdown_tables(res.stdout)
        self.assertEqual(len(runs_table), 1 + len(ORDER))
        for row in runs_table:
            self.assertEqual(len(row), N_COLUMNS, row)
        self.assertEqual([r[0] for r in runs_table[1:]], ORDER)
        self.assertEqual(len(group_table), 3)
        self.assertEqual(len(group_table[0]), 8)
        self.assertIn("**Groups by mode", res.stdout)

    # ---------------------------------------------------------------- groups

    def test_group_by_mode_numbers(self):
        out = os.path.join(self.tmp, "cmp.json")
        res = run_script(*self.dirs, "--group-by", "mode", "--json", out)
        self.assertEqual(res.returncode, 0, res.stderr)
        groups = strict_json(out)["groups"]
        self.assertEqual([g["value"] for g in groups], ["lid", "lid_no_gravity"])
        lid, nog = groups
        self.assertEqual(lid["n"], 3)
        self.assertEqual(lid["labels"], ["lid_s1", "lid_s2", "lid_s3"])
        # by hand: Cd 10, 11, 12 -> mean 11, sample std 1, s.e. 1/sqrt(3);
        # pooled sqrt(0.3^2 + 0.4^2 + 0.5^2)/3 = sqrt(0.5)/3
        self.assertAlmostEqual(lid["Cd"]["mean"], 11.0, places=12)
        self.assertAlmostEqual(lid["Cd"]["se_runs"], 1.0 / math.sqrt(3.0), places=12)
        self.assertAlmostEqual(lid["Cd"]["se_pooled"], math.sqrt(0.5) / 3.0, places=12)
        self.assertEqual(lid["Cd"]["n"], 3)
        # lift 28, 34, 31 -> mean 31, std 3, s.e. sqrt(3); pooled sqrt(9+16+25)/3 = sqrt(50)/3
        self.assertAlmostEqual(lid["lift_over_buoyancy"]["mean"], 31.0, places=12)
        self.assertAlmostEqual(lid["lift_over_buoyancy"]["se_runs"], math.sqrt(3.0), places=12)
        self.assertAlmostEqual(lid["lift_over_buoyancy"]["se_pooled"], math.sqrt(50.0) / 3.0,
                               places=12)
        # a single run: no spread over runs, its own sem is the pooled one
        self.assertEqual(nog["n"], 1)
        self.assertIsNone(nog["Cd"]["se_runs"])
        self.assertAlmostEqual(nog["Cd"]["se_pooled"], 0.5, places=12)
        # and the printed group table
        rows = text_rows(res.stdout.split("\n\n")[1].split("\n", 1)[1])
        self.assertEqual(rows[0], ["mode", "n", "Cd mean", "Cd s.e. runs", "Cd s.e. pooled",
                                   "lift/B mean", "lift/B s.e. runs", "lift/B s.e. pooled"])
        self.assertEqual(rows[2], ["lid", "3", "11", "0.58", "0.24", "31", "1.7", "2.4"])
        self.assertEqual(rows[3], ["lid_no_gravity", "1", "9", "-", "0.5", "2", "-", "1"])

    def test_group_by_number_tolerates_round_off(self):
        out = os.path.join(self.tmp, "cmp.json")
        res = run_script(*self.dirs, "--group-by", "U0", "--json", out)
        self.assertEqual(res.returncode, 0, res.stderr)
        groups = strict_json(out)["groups"]
        self.assertEqual([(g["value"], g["n"]) for g in groups], [(0.02, 3), (0.01, 1)])
        self.assertIn("\n0.02  3", res.stdout)

    def test_group_by_config_key_and_missing_values(self):
        # depth_over_D is only in old_run's config; the other runs form the "-" group, and
        # a run without Cd_sem leaves the pooled s.e. undefined
        out = os.path.join(self.tmp, "cmp.json")
        res = run_script(self.dirs[0], self.dirs[1], self.old, "--group-by", "depth_over_D",
                         "--json", out)
        self.assertEqual(res.returncode, 0, res.stderr)
        groups = strict_json(out)["groups"]
        self.assertEqual([(g["value"], g["n"]) for g in groups], [(None, 2), (5.0, 1)])
        self.assertIsNone(groups[1]["Cd"]["se_pooled"])
        self.assertAlmostEqual(groups[0]["Cd"]["se_runs"], 0.5, places=12)  # std(10, 11)/sqrt 2
        res = run_script(self.dirs[0], self.old, "--group-by", "material.friction")
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertRegex(res.stdout, r"\n0\.5 +1  ")

    def test_nan_is_printed_and_left_out_of_the_means(self):
        d = os.path.join(self.tmp, "lid_nan")
        write_run(d, '{"mode": "lid", "Cd": NaN, "Cd_sem": 0.1, "lift_over_buoyancy": 40.0,'
                     ' "lift_over_buoyancy_sem": 2.0}')
        out = os.path.join(self.tmp, "cmp.json")
        res = run_script(self.dirs[0], self.dirs[1], d, "--group-by", "mode", "--json", out)
        self.assertEqual(res.returncode, 0, res.stderr)
        row = text_rows(res.stdout)[4]
        self.assertEqual(row[10], "nan")
        # no config.resolved.toml here: every input it lacks is "-"
        self.assertEqual(row[:10], ["lid_nan", "lid"] + ["-"] * 8)
        self.assertEqual(row[11:], ["40.0 \u00b1 2.0", "-", "-", "-"])
        self.assertIn("note: mode = lid: Cd missing in 1 of 3 runs; its mean uses 2",
                      res.stdout)
        doc = strict_json(out)
        self.assertIsNone(doc["runs"][2]["Cd"])
        lid = doc["groups"][0]
        self.assertEqual((lid["n"], lid["Cd"]["n"], lid["lift_over_buoyancy"]["n"]), (3, 2, 3))
        self.assertAlmostEqual(lid["Cd"]["mean"], 10.5, places=12)
        self.assertAlmostEqual(lid["lift_over_buoyancy"]["mean"], 34.0, places=12)

    # ---------------------------------------------------------------- JSON, labels

    def test_json_content(self):
        out = os.path.join(self.tmp, "sub", "cmp.json")
        res = run_script(self.dirs[0], self.old, "--json", out, "--labels", "A,B")
        self.assertEqual(res.returncode, 0, res.stderr)
        doc = strict_json(out)
        self.assertEqual(sorted(doc), ["group_by", "groups", "paper", "runs"])
        self.assertIsNone(doc["group_by"])
        self.assertEqual(doc["groups"], [])
        self.assertEqual(doc["paper"]["Cd"], 10.0)
        self.assertEqual(doc["paper"]["lift_over_buoyancy"], 30.0)
        a, b = doc["runs"]
        self.assertEqual((a["label"], b["label"]), ("A", "B"))
        self.assertEqual(a["run_dir"], self.dirs[0])
        self.assertEqual((a["Cd"], a["Cd_sem"], a["box_d"], a["seed"]),
                         (10.0, 0.3, [84.0, 6.0, 50.0], 1))
        self.assertEqual(a["sigma_n_front_over_P0"], 14.5)
        self.assertEqual(a["from_config"], [])
        self.assertEqual((b["Cd"], b["seed"], b["mode"]), (8.25, 7, "free_surface"))
        self.assertIsNone(b["Cd_sem"])
        self.assertIsNone(b["eq4_lift_over_buoyancy"])
        self.assertEqual(b["from_config"], ["mode", "D_over_d", "U0", "seed", "box_d"])
        self.assertEqual(os.listdir(os.path.dirname(out)), ["cmp.json"])  # no temp file left

    def test_labels(self):
        res = run_script(self.dirs[0], self.dirs[1], "--labels", " first , second")
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual([r[0] for r in text_rows(res.stdout)[2:]], ["first", "second"])
        res = run_script(self.dirs[0], self.dirs[1], "--labels", "only_one")
        self.assertEqual(res.returncode, 2)
        self.assertIn("--labels gives 1 label for 2 run folders", res.stderr)
        self.assertEqual(res.stdout, "")

    def test_same_folder_names_get_their_paths(self):
        a = os.path.join(self.tmp, "a", "run")
        b = os.path.join(self.tmp, "b", "run")
        write_run(a, full_summary())
        write_run(b, full_summary(seed=2))
        res = run_script(a, b)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual([r[0] for r in text_rows(res.stdout)[2:]], [a, b])

    # ---------------------------------------------------------------- figure

    def test_figure(self):
        out = os.path.join(self.tmp, "figs", "compare.png")
        res = run_script(*self.dirs, self.old, "--figure", out, "--group-by", "mode")
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual(png_size(out), (960, 780))  # 8 x 6.5 in at 120 dpi for <= 13 runs
        self.assertGreater(os.path.getsize(out), 20000)
        self.assertEqual(os.listdir(os.path.dirname(out)), ["compare.png"])
        # many runs widen the figure: 2 + 0.45 * 20 = 11 in
        many = [self.dirs[i % 4] for i in range(20)]
        res = run_script(*many, "--figure", out, "--labels",
                         ",".join("r%d" % i for i in range(20)))
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual(png_size(out), (1320, 780))

    def test_figure_without_matplotlib_exits_3(self):
        fake = os.path.join(self.tmp, "fake_site")
        os.makedirs(os.path.join(fake, "matplotlib"))
        with open(os.path.join(fake, "matplotlib", "__init__.py"), "w") as fh:
            fh.write("raise ImportError('matplotlib hidden by the test')\n")
        env = dict(os.environ, PYTHONPATH=fake)
        out = os.path.join(self.tmp, "compare.png")
        res = run_script(self.dirs[0], "--figure", out, env=env)
        self.assertEqual(res.returncode, 3)
        self.assertIn("cannot import numpy/matplotlib", res.stderr)
        self.assertFalse(os.path.exists(out))
        # the table itself needs neither
        res = run_script(self.dirs[0], env=env)
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertIn("lid_s1", res.stdout)

    # ---------------------------------------------------------------- errors

    def assertError(self, res, *needles):
        self.assertEqual(res.returncode, 2, res.stdout + res.stderr)
        self.assertEqual(res.stdout, "")
        lines = res.stderr.strip().splitlines()
        for needle in needles:
            self.assertTrue(any(needle in ln for ln in lines), (needle, res.stderr))
        return lines

    def test_no_run_given(self):
        res = run_script()
        self.assertEqual(res.returncode, 2)
        self.assertIn("usage:", res.stderr)

    def test_folder_does_not_exist(self):
        missing = os.path.join(self.tmp, "no_such_run")
        res = run_script(self.dirs[0], missing)
        lines = self.assertError(res, missing + ": no such folder")
        self.assertEqual(len(lines), 1)

    def test_folder_without_summary(self):
        empty = os.path.join(self.tmp, "unfinished")
        write_run(empty, None)  # forces.csv only
        res = run_script(empty, self.dirs[0])
        self.assertError(res, empty + ": no summary.json (the run has not finished")

    def test_every_bad_folder_is_named(self):
        bad = os.path.join(self.tmp, "bad_json")
        write_run(bad, '{"Cd": 10.0,')
        listed = os.path.join(self.tmp, "list_json")
        write_run(listed, "[1, 2]")
        typed = os.path.join(self.tmp, "typed")
        write_run(typed, full_summary(Cd="ten"))
        res = run_script(bad, self.dirs[0], listed, typed)
        lines = self.assertError(res, bad + ": summary.json is not valid JSON",
                                 listed + ": summary.json must hold a JSON object",
                                 typed + ": summary.json: key Cd must be a number")
        self.assertEqual(len(lines), 3)

    def test_group_by_unknown_key(self):
        res = run_script(*self.dirs, "--group-by", "no_such_key")
        self.assertError(res, "--group-by no_such_key: no run has this key")


if __name__ == "__main__":
    unittest.main()
