"""Tests of analysis/gap_table.py on a synthetic campaign index with known numbers.

Run with:  /usr/bin/python3 -m unittest discover -s tests/analysis -p test_gap_table.py
"""

import csv
import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

from png_util import png_size  # tests/analysis is on sys.path

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.normpath(os.path.join(HERE, "..", "..", "analysis", "gap_table.py"))
COLUMNS = ["name", "status", "Cd", "Cd_sem", "lift_over_buoyancy", "lift_over_buoyancy_sem",
           "sigma_n_front_over_P0", "eq4_lift_over_buoyancy", "phi_bulk"]
CASES = [
    ["baseline-lid-s1", "done", 6.0, 0.3, 20.0, 3.0, 9.0, 25.0, 0.60],
    ["baseline-lid-s2", "done", 7.0, 0.4, 30.0, 4.0, 10.0, 27.0, 0.61],
    ["sizes-lid-s1", "done", 8.0, 0.3, 40.0, 5.0, 11.0, 30.0, 0.62],
    ["sizes-lid-s2", "running", "", "", "", "", "", "", ""],
    ["baseline-lid_no_gravity-s1", "done", 5.0, 0.2, 2.0, 1.0, 8.0, 3.0, 0.59],
]


class GapTable(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="gap_table_")
        with open(os.path.join(self.tmp, "cases.csv"), "w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            w.writerows(CASES)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_script(self, *extra):
        return subprocess.run(["/usr/bin/python3", SCRIPT, self.tmp, *extra],
                              capture_output=True, text=True)

    def test_means_errors_and_the_lift_relative_to_the_baseline(self):
        done = self.run_script("--json")
        self.assertEqual(done.returncode, 0, done.stderr)
        rows = {(r["ingredient"], r["mode"]): r for r in json.loads(done.stdout)}
        self.assertEqual(sorted(rows), [("baseline", "lid"), ("baseline", "lid_no_gravity"),
                                        ("sizes", "lid")])
        base = rows[("baseline", "lid")]
        self.assertEqual(base["seeds"], 2)
        self.assertAlmostEqual(base["Cd"][0], 6.5)
        self.assertAlmostEqual(base["Cd"][1], math.sqrt(0.09 + 0.16) / 2)  # the cases' own s.e.
        self.assertAlmostEqual(base["lift_over_buoyancy"][0], 25.0)
        self.assertAlmostEqual(base["sigma_n_front_over_P0"][1], 0.5)  # spread over the seeds
        sizes = rows[("sizes", "lid")]
        self.assertEqual(sizes["seeds"], 1, "the running case is left out")
        self.assertIsNone(sizes["phi_bulk"][1], "one seed: no spread")
        ratio, error = sizes["lift_over_baseline"]
        self.assertAlmostEqual(ratio, 40.0 / 25.0)
        self.assertAlmostEqual(error, 1.6 * math.sqrt((5.0 / 40.0) ** 2 + (2.5 / 25.0) ** 2))
        self.assertAlmostEqual(base["lift_over_baseline"][0], 1.0)
        cd_ratio, cd_error = sizes["Cd_over_baseline"]
        self.assertAlmostEqual(cd_ratio, 8.0 / 6.5)
        self.assertAlmostEqual(cd_error, cd_ratio * math.sqrt((0.3 / 8.0) ** 2 +
                                                              (base["Cd"][1] / 6.5) ** 2))
        delta, delta_error = sizes["lift_minus_baseline"]
        self.assertAlmostEqual(delta, 40.0 - 25.0)
        self.assertAlmostEqual(delta_error, math.hypot(5.0, 2.5))
        # Each mode against its own baseline; without gravity the baseline's lift (2 +- 1) is not
        # resolved (within twice its error of zero): no ratio there, the difference only.
        self.assertEqual(rows[("baseline", "lid_no_gravity")]["lift_over_baseline"], [None, None])
        self.assertEqual(rows[("baseline", "lid_no_gravity")]["lift_minus_baseline"][0], 0.0)

    def test_mu_flow_comes_from_each_cases_fields(self):
        from test_bed_stress import simple_shear, write_case  # tests/analysis is on sys.path
        for seed, mu in ((1, 0.4), (2, 0.5)):
            write_case(os.path.join(self.tmp, "cases", "baseline-lid-s%d" % seed),
                       lambda X, Z, mu=mu: mu, simple_shear)
        done = self.run_script("--json")
        self.assertEqual(done.returncode, 0, done.stderr)
        rows = {(r["ingredient"], r["mode"]): r for r in json.loads(done.stdout)}
        mean, error = rows[("baseline", "lid")]["mu_flow"]
        self.assertAlmostEqual(mean, 0.45)
        self.assertAlmostEqual(error, 0.05)   # the spread over the seeds, s / sqrt(2)
        self.assertEqual(rows[("sizes", "lid")]["mu_flow"], [None, None])
        self.assertIsNotNone(rows[("baseline", "lid")]["K_far"][0])
        self.assertIn("sizes-lid-s1: no μ flow or K far", done.stderr)   # its folder has no fields

    def test_markdown_has_a_row_per_ingredient_and_mode(self):
        done = self.run_script()
        self.assertEqual(done.returncode, 0, done.stderr)
        lines = done.stdout.strip().splitlines()
        self.assertEqual(len(lines), 2 + 3)
        self.assertTrue(lines[0].startswith("| ingredient | mode | seeds | Cd |"))
        self.assertIn("| sizes | lid | 1 | 8 ± 0.3 | 40 ± 5 |", lines[3])
        self.assertIn("| μ flow | K far |", lines[0])

    def test_the_figure_is_a_png_of_readable_size(self):
        figure = os.path.join(self.tmp, "gap.png")
        done = self.run_script("--figure", figure)
        self.assertEqual(done.returncode, 0, done.stderr)
        width, height = png_size(figure)
        self.assertGreater(width, 1000)  # two panels (lid, lid_no_gravity)
        self.assertGreater(height, 400)

    def test_the_stress_figure_is_a_png_of_readable_size(self):
        from test_bed_stress import simple_shear, write_case
        for name, mu in (("baseline-lid-s1", 0.4), ("sizes-lid-s1", 0.45)):
            write_case(os.path.join(self.tmp, "cases", name), lambda X, Z, mu=mu: mu,
                       simple_shear)
        figure = os.path.join(self.tmp, "stress.png")
        done = self.run_script("--stress-figure", figure)
        self.assertEqual(done.returncode, 0, done.stderr)
        width, height = png_size(figure)
        self.assertGreater(width, 1000)  # 2 x 2 panels: Cd and the lift, mu flow and K far
        self.assertGreater(height, 800)

    def test_each_ingredient_has_its_own_colour_and_the_baseline_grey(self):
        import importlib.util
        spec = importlib.util.spec_from_file_location("gap_table", SCRIPT)
        gap_table = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(gap_table)
        palette = [(k / 20.0, 0.0, 0.0) for k in range(20)]  # 20 distinct colours
        names = ["baseline"] + ["ingredient%02d" % k for k in range(20)]
        colour = gap_table.ingredient_colours(names, palette)
        self.assertEqual(colour["baseline"], "0.35")
        others = [colour[n] for n in names[1:]]
        self.assertEqual(len(set(others)), 20, "20 ingredients, 20 colours")
        self.assertEqual(others[:3], [palette[0], palette[2], palette[4]], "dark shades first")
        self.assertEqual(others[10], palette[1], "then the light ones")

    def test_a_folder_without_an_index_or_done_cases_is_refused(self):
        os.remove(os.path.join(self.tmp, "cases.csv"))
        self.assertEqual(self.run_script().returncode, 2)
        with open(os.path.join(self.tmp, "cases.csv"), "w", encoding="utf-8") as fh:
            fh.write(",".join(COLUMNS) + "\nbaseline-lid-s1,running,,,,,,,\n")
        done = self.run_script()
        self.assertEqual(done.returncode, 2)
        self.assertIn("no done case", done.stderr)


if __name__ == "__main__":
    unittest.main()
