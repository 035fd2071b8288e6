"""Tests of analysis/report.py on a real campaign: the smoke campaign, run by the granlift binary.

Run from the repository root with:
    GRANLIFT_BINARY=$PWD/build/granlift \
        /usr/bin/python3 -m unittest discover -s tests/analysis -p 'test_report.py'

GRANLIFT_BINARY names the built granlift. Without it the campaign tests are skipped, unless
CI=true (then they fail). The page is loaded in Debian's headless chromium when it is installed
(skipped without it, unless CI=true). The non-campaign tests need neither.
"""

import csv
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

from png_util import PNG_MAGIC, png_size  # tests/analysis is on sys.path

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPT = os.path.join(REPO, "analysis", "report.py")
SMOKE = os.path.join(REPO, "configs", "campaigns", "smoke.toml")
IN_CI = os.environ.get("CI", "").strip().lower() == "true"

ALL_FIGURES = {"fig5.png", "fig8.png", "fig9.png", "fig11.png", "fig12.png", "fig13.png"}
MAX_PNG_BYTES = 200 * 1000
# numbers.csv columns taken from summary.json (repr of the JSON value)
SUMMARY_COLUMNS = ["mode", "D_over_d", "h_tilde_over_D", "seed", "Cd", "Cd_sem",
                   "lift_over_buoyancy", "lift_over_buoyancy_sem", "sigma_n_front_over_P0",
                   "sigma_n_rear_over_P0", "eq4_lift_over_buoyancy", "phi_bulk", "P0_Pa",
                   "inertial_number", "particles", "wall_s"]
# The paper's values, as the page quotes them (docs/physics.md section 5)
PAPER_TEXTS = ["≈ 10, with and without gradient",            # Cd, simulations
               "≈ 30",                                         # lift at D/d = 3.3, h~/D = 16
               "≈ 0",                                          # lift without gradient
               "≈ 15",                                         # sigma_n(0)/P0, g = 0
               "≈ 3.6",                                        # Eq. (4)
               "→ 20",                                         # experiments, D/d > 15
               "≈ 60",                                         # experiments, D/d < 5
               "≈ 10 D for D/d > 15, ≈ 40 D for D/d ≈ 5",      # saturation depth
               "140 × 10 × 120 d",                             # the paper's box
               "40 D"]                                         # the paper's drive


def run_report(*args, timeout=300):
    return subprocess.run([sys.executable, SCRIPT] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=timeout)


def read(path):
    with open(path, encoding="utf-8") as fh:
        return fh.read()


def image_sources(page_html):
    return re.findall(r'<img\s[^>]*src="([^"]+)"', page_html)


def markdown_images(page_md):
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page_md)


def chromium_binary():
    for name in ("chromium", "/usr/bin/chromium"):
        path = shutil.which(name)
        if path:
            return path
    return None


def binary_or_skip():
    binary = os.environ.get("GRANLIFT_BINARY", "")
    if binary and os.access(binary, os.X_OK):
        return binary
    why = ("GRANLIFT_BINARY is not set" if not binary
           else "GRANLIFT_BINARY=%s is not an executable" % binary)
    if IN_CI:
        raise AssertionError(why + " (required when CI=true)")
    raise unittest.SkipTest(why)


class ReportOfTheSmokeCampaign(unittest.TestCase):
    """The three modes at h~/D = 3 on a tiny box: every figure of the report can be drawn."""

    @classmethod
    def setUpClass(cls):
        cls.binary = binary_or_skip()
        cls.tmp = tempfile.mkdtemp(prefix="granlift_report_")
        cls.campaign = os.path.join(cls.tmp, "smoke")
        done = subprocess.run([cls.binary, "campaign", SMOKE, "--out", cls.campaign, "--jobs", "1",
                               "--threads", "1"], cwd=REPO, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, universal_newlines=True, timeout=900)
        if done.returncode != 0:
            raise RuntimeError("granlift campaign failed (%d):\n%s%s"
                               % (done.returncode, done.stdout[-2000:], done.stderr[-2000:]))
        with open(os.path.join(cls.campaign, "campaign.json")) as fh:
            cls.index = json.load(fh)
        cls.result = run_report(cls.campaign)
        cls.report = os.path.join(cls.campaign, "report")
        cls.html = read(os.path.join(cls.report, "index.html")) \
            if os.path.isfile(os.path.join(cls.report, "index.html")) else ""
        cls.md = read(os.path.join(cls.report, "index.md")) \
            if os.path.isfile(os.path.join(cls.report, "index.md")) else ""

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(getattr(cls, "tmp", ""), ignore_errors=True)

    def test_report_succeeds_and_writes_its_files(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        for name in ("index.html", "index.md", "numbers.csv"):
            self.assertTrue(os.path.isfile(os.path.join(self.report, name)), name)
        leftovers = [f for f in os.listdir(self.report) if f.startswith(".") or "tmp" in f]
        self.assertEqual(leftovers, [], "temporary files left behind")

    def test_every_figure_the_page_shows_is_a_png(self):
        sources = image_sources(self.html)
        self.assertEqual(set(sources), ALL_FIGURES, "the smoke campaign has all three modes")
        self.assertEqual(len(sources), len(set(sources)))
        self.assertEqual(set(markdown_images(self.md)), set(sources))
        for src in sources:
            self.assertNotIn("/", src, "figure paths are relative, beside the page")
            path = os.path.join(self.report, src)
            self.assertTrue(os.path.isfile(path), src)
            with open(path, "rb") as fh:
                self.assertEqual(fh.read(8), PNG_MAGIC, src)
            size = png_size(path)
            self.assertIsNotNone(size, src)
            self.assertGreaterEqual(min(size), 300, "%s is %s px" % (src, size))
            nbytes = os.path.getsize(path)
            self.assertGreater(nbytes, 10000, src)
            self.assertLess(nbytes, MAX_PNG_BYTES, "%s: %d bytes" % (src, nbytes))

    def test_numbers_csv_has_each_case_with_its_summary_values(self):
        with open(os.path.join(self.report, "numbers.csv"), newline="") as fh:
            rows = list(csv.DictReader(fh))
        cases = self.index["cases"]
        self.assertEqual([r["name"] for r in rows], [c["name"] for c in cases])
        for row, case in zip(rows, cases):
            self.assertEqual(row["status"], case["status"])
            with open(os.path.join(self.campaign, case["folder"], "summary.json")) as fh:
                summary = json.load(fh)
            self.assertEqual(row["summary_from"], "case")
            for col in SUMMARY_COLUMNS:
                value = summary[col]
                if isinstance(value, str):
                    self.assertEqual(row[col], value, (case["name"], col))
                elif isinstance(value, int):
                    self.assertEqual(int(row[col]), value, (case["name"], col))
                else:  # full precision: the very same double
                    self.assertEqual(float(row[col]), value, (case["name"], col))

    def test_page_quotes_the_papers_values(self):
        text = html.unescape(self.html)
        for quote in PAPER_TEXTS:
            self.assertIn(quote, text, quote)
            self.assertIn(quote, self.md, quote)
        for case in self.index["cases"]:
            self.assertIn(case["name"], text)
            self.assertIn(case["name"], self.md)
        self.assertIn("Eq. (4)", self.md)
        self.assertIn('data-images="pending"', self.html)   # set by the inline check on load

    def test_page_loads_in_a_browser_with_every_image(self):
        chromium = chromium_binary()
        if chromium is None:
            if IN_CI:
                self.fail("chromium is not installed (required when CI=true)")
            self.skipTest("chromium is not installed")
        url = "file://" + os.path.abspath(os.path.join(self.report, "index.html"))
        home = tempfile.mkdtemp(prefix="chromium_home_", dir=self.tmp)
        env = dict(os.environ, HOME=home)
        done = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                               "--virtual-time-budget=10000", "--user-data-dir=" + home,
                               "--dump-dom", url], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, universal_newlines=True, env=env,
                              timeout=180)
        self.assertEqual(done.returncode, 0, done.stderr[-2000:])
        marker = re.search(r'<body[^>]*data-images="([^"]*)"', done.stdout)
        self.assertIsNotNone(marker, "no <body data-images> in the DOM:\n" + done.stdout[:2000])
        self.assertEqual(marker.group(1), "ok")

    def test_failed_and_missing_cases_are_listed_not_fatal(self):
        copy = os.path.join(self.tmp, "damaged")
        shutil.copytree(self.campaign, copy)      # report/ included: its fig13.png is stale
        with open(os.path.join(copy, "campaign.json")) as fh:
            index = json.load(fh)
        failed = index["cases"][0]                # the free_surface case
        self.assertEqual(failed["summary"]["mode"], "free_surface")
        failed.update(status="failed", exit_status=3, summary=None,
                      last_line="blow-up: a grain faster than 21 m/s")
        shutil.rmtree(os.path.join(copy, failed["folder"]))
        pending = json.loads(json.dumps(index["cases"][1]))
        pending.update(name="lid-Dd3.3-h16-s3", folder="cases/lid-Dd3.3-h16-s3",
                       status="pending", exit_status=-1, summary=None, last_line="")
        index["cases"].append(pending)
        with open(os.path.join(copy, "campaign.json"), "w") as fh:
            json.dump(index, fh)
        result = run_report(copy)
        self.assertEqual(result.returncode, 0, result.stderr)
        report = os.path.join(copy, "report")
        page = html.unescape(read(os.path.join(report, "index.html")))
        self.assertIn("blow-up: a grain faster than 21 m/s", page)
        self.assertIn("lid-Dd3.3-h16-s3: pending", page)
        sources = set(image_sources(read(os.path.join(report, "index.html"))))
        self.assertNotIn("fig13.png", sources)    # no free-surface case left
        self.assertFalse(os.path.exists(os.path.join(report, "fig13.png")), "stale figure kept")
        self.assertIn("free_surface case near h/D = 5", page)   # what Fig. 13 would need
        for src in sources:
            self.assertEqual(png_size(os.path.join(report, src)) is not None, True, src)
        with open(os.path.join(report, "numbers.csv"), newline="") as fh:
            rows = {r["name"]: r for r in csv.DictReader(fh)}
        self.assertEqual(len(rows), len(index["cases"]))
        self.assertEqual(rows[failed["name"]]["status"], "failed")
        self.assertEqual(rows[failed["name"]]["Cd"], "")
        self.assertEqual(rows["lid-Dd3.3-h16-s3"]["summary_from"], "none")


class NotACampaign(unittest.TestCase):
    """A folder that is not a campaign: exit status 2, one line, nothing written."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="granlift_report_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def check_refused(self, folder):
        result = run_report(folder)
        self.assertEqual(result.returncode, 2, result.stdout + result.stderr)
        lines = result.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, result.stderr)
        self.assertIn("campaign" if os.path.isdir(folder) else "not a folder", lines[0])
        self.assertFalse(os.path.exists(os.path.join(folder, "report")))

    def test_empty_folder(self):
        self.check_refused(self.tmp)

    def test_missing_folder(self):
        self.check_refused(os.path.join(self.tmp, "nowhere"))

    def test_a_run_folder_is_not_a_campaign(self):
        with open(os.path.join(self.tmp, "summary.json"), "w") as fh:
            json.dump({"mode": "lid", "Cd": 8.0}, fh)
        self.check_refused(self.tmp)

    def test_wrong_index_format(self):
        with open(os.path.join(self.tmp, "campaign.json"), "w") as fh:
            json.dump({"format": "something-else", "version": 1, "cases": []}, fh)
        self.check_refused(self.tmp)

    def test_unreadable_index(self):
        with open(os.path.join(self.tmp, "campaign.json"), "w") as fh:
            fh.write("{not json")
        self.check_refused(self.tmp)


if __name__ == "__main__":
    unittest.main()
